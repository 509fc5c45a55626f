"""Camera colour calibration against an X-Rite ColorChecker Classic (paper II §3.G).

Camera RGB (linear) → CIE XYZ under D50 by Finlayson, Mackiewicz & Hurlbert's (2015)
root-polynomial colour correction of degree 1–3 (colour-science's
``matrix_colour_correction_Finlayson2015``), then refined by minimising the mean CIEDE2000
difference over the chart with BFGS (the refinement is kept only where it helps), and mapped to
ScatterLab's working RGB with Bradford adaptation from D50 to the working white. The reference
is colour-science's ``ColorChecker24 - After November 2014`` (X-Rite's published L*a*b* under
D50, as xyY) unless a user gives their own measured XYZ (D50). The paper reports
ΔE00 = 1.97 ± 1.21 on its chart.

Patches are in the chart's reading order (dark skin first, black last). From an image, the
chart's four outer corners (clockwise from dark skin's corner) define a homography to the
6 × 4 grid; each patch is the per-channel median of the central half of its cell.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from scatterlab.errors import ScatterLabError

REFERENCE_CHART = "ColorChecker24 - After November 2014"
PATCHES = 24
GRID = (6, 4)  # columns, rows
DEGREES = (1, 2, 3)


def reference_xyz(chart: str = REFERENCE_CHART) -> tuple[np.ndarray, np.ndarray]:
    """(24 × 3 XYZ of the chart's patches, Y of white ≈ 0.9; the illuminant's xy) from colour-science.

    Parameters
    ----------
    chart : str
        A colour-science ColorChecker name.

    Returns
    -------
    tuple of ndarray
        The patches' XYZ (24, 3) and the illuminant's xy (2,).
    """
    import colour

    data = colour.CCS_COLOURCHECKERS[chart]
    xyY = np.array(list(data.data.values()), dtype=float)
    return colour.xyY_to_XYZ(xyY), np.asarray(data.illuminant, dtype=float)


def delta_e00(xyz_a: np.ndarray, xyz_b: np.ndarray, white_xy: np.ndarray) -> np.ndarray:
    """CIEDE2000 between two sets of XYZ under one white.

    Parameters
    ----------
    xyz_a, xyz_b : array_like
        CIE XYZ, (..., 3).
    white_xy : array_like
        The white's xy chromaticity.

    Returns
    -------
    ndarray
        ΔE₀₀, (...,).

    References
    ----------
    G. Sharma, W. Wu and E. N. Dalal, "The CIEDE2000 color-difference formula", Color Research &
    Application 30(1), 2005 (through colour-science).
    """
    import colour

    lab = [colour.XYZ_to_Lab(x, white_xy) for x in (xyz_a, xyz_b)]
    return np.asarray(colour.delta_E(lab[0], lab[1], method="CIE 2000"), dtype=float)


def _expand(rgb: np.ndarray, degree: int) -> np.ndarray:
    from colour.characterisation import polynomial_expansion_Finlayson2015

    return polynomial_expansion_Finlayson2015(np.asarray(rgb, float), degree, root_polynomial_expansion=True)


@dataclass(frozen=True)
class Calibration:
    """Camera RGB → XYZ (D50 white ``white_xy``) by the root-polynomial ``matrix`` of ``degree``, and its
    fit: per-patch ΔE00 after refinement and before it (the root-polynomial least-squares fit alone)."""

    degree: int
    matrix: np.ndarray
    white_xy: np.ndarray
    per_patch: np.ndarray
    per_patch_before_refinement: np.ndarray
    reference: str = REFERENCE_CHART

    def to_xyz(self, rgb: np.ndarray) -> np.ndarray:
        rgb = np.asarray(rgb, dtype=float)
        return (_expand(rgb.reshape(-1, 3), self.degree) @ self.matrix.T).reshape(rgb.shape)

    def to_working(self, rgb: np.ndarray) -> np.ndarray:
        """Camera RGB → ScatterLab's linear working RGB (Bradford from the chart's white)."""
        from scatterlab.color.display import xyz_to_working

        return xyz_to_working(self.to_xyz(rgb), white_xy=self.white_xy)

    def summary(self) -> dict:
        after, before = self.per_patch, self.per_patch_before_refinement
        return {"method": "root-polynomial (Finlayson 2015) + BFGS on mean ΔE00", "degree": self.degree,
                "reference": self.reference, "illuminant_xy": self.white_xy.tolist(),
                "delta_e00_mean": float(after.mean()), "delta_e00_sd": float(after.std(ddof=1)),
                "delta_e00_max": float(after.max()), "delta_e00_mean_before_refinement": float(before.mean()),
                "delta_e00_max_before_refinement": float(before.max()), "per_patch": after.tolist(),
                "per_patch_before_refinement": before.tolist(),
                "matrix": self.matrix.tolist()}

    def save(self, path: str | os.PathLike, *, overwrite: bool = False) -> Path:
        from scatterlab.files import write_json

        return write_json(path, self.summary(), overwrite=overwrite)


def _check_patches(rgb: np.ndarray, what: str) -> np.ndarray:
    rgb = np.asarray(rgb, dtype=float)
    if rgb.shape != (PATCHES, 3):
        raise ScatterLabError(f"{what} must be {PATCHES} rows of three values (dark skin first), got shape {rgb.shape}")
    if not np.all(np.isfinite(rgb)) or np.any(rgb < 0):
        raise ScatterLabError(f"{what} must be finite values ≥ 0 (linear camera RGB)")
    return rgb


def calibrate(camera_rgb: np.ndarray, *, degree: int = 2, reference: np.ndarray | None = None,
              white_xy: np.ndarray | None = None) -> Calibration:
    """Fit camera RGB → XYZ (D50) on the 24 patches; ``reference`` (24 × 3 XYZ, with ``white_xy``) overrides
    colour-science's chart data.

    Parameters
    ----------
    camera_rgb : array_like
        Linear camera RGB of the 24 patches, (24, 3).
    degree : int
        Polynomial degree of the root-polynomial fit (1: a 3 × 3 matrix).
    reference : array_like, optional
        The patches' XYZ, (24, 3).
    white_xy : array_like, optional
        The reference's white (required with ``reference``).

    Returns
    -------
    Calibration
        The fit and its ΔE00 per patch (with leave-one-out residuals).

    References
    ----------
    G. D. Finlayson, M. Mackiewicz and A. Hurlbert, "Color correction using root-polynomial
    regression", IEEE TIP 24(5), 2015.
    """
    from scipy.optimize import minimize

    from colour.characterisation import matrix_colour_correction_Finlayson2015

    if degree not in DEGREES:
        raise ScatterLabError(f"degree must be one of {', '.join(map(str, DEGREES))}, got {degree!r}")
    rgb = _check_patches(camera_rgb, "the patches")
    if reference is None:
        target, white = reference_xyz()
        name = REFERENCE_CHART
    else:
        target, name = _check_patches(reference, "the reference"), "user-supplied"
        white = np.asarray(white_xy if white_xy is not None else reference_xyz()[1], dtype=float)
    if np.linalg.matrix_rank(rgb - rgb.mean(axis=0)) < 3:
        raise ScatterLabError("the patches do not span three colour dimensions: is the chart in the image?")
    matrix = np.asarray(matrix_colour_correction_Finlayson2015(rgb, target, degree, root_polynomial_expansion=True))
    expanded = _expand(rgb, degree)
    before = delta_e00(expanded @ matrix.T, target, white)

    def mean_delta_e(flat: np.ndarray) -> float:
        return float(delta_e00(expanded @ flat.reshape(matrix.shape).T, target, white).mean())

    refined = minimize(mean_delta_e, matrix.ravel(), method="BFGS", options={"maxiter": 2000})
    best = refined.x.reshape(matrix.shape) if refined.fun < before.mean() else matrix
    after = delta_e00(expanded @ best.T, target, white)
    return Calibration(degree, best, white, after, before, name)


def load_calibration(path: str | os.PathLike) -> Calibration:
    """Read a calibration written by :meth:`Calibration.save`.

    Parameters
    ----------
    path : str or PathLike
        A calibration JSON file.

    Returns
    -------
    Calibration
        The calibration.
    """
    from scatterlab.files import read_json

    data = read_json(path, "calibration")
    try:
        degree = int(data["degree"])
        matrix = np.asarray(data["matrix"], dtype=float)
        white = np.asarray(data["illuminant_xy"], dtype=float)
        per_patch = np.asarray(data["per_patch"], dtype=float)
        before = np.asarray(data["per_patch_before_refinement"], dtype=float)
    except (KeyError, TypeError, ValueError) as exc:
        raise ScatterLabError(f"{Path(path).name} is not a ScatterLab calibration ({exc})") from None
    if degree not in DEGREES or matrix.shape != (3, _expand(np.ones((1, 3)), degree).shape[1]) or white.shape != (2,):
        raise ScatterLabError(f"{Path(path).name}: the matrix does not fit degree {degree}")
    return Calibration(degree, matrix, white, per_patch, before, str(data.get("reference", "")))


def load_patches(path: str | os.PathLike) -> np.ndarray:
    """24 × 3 linear camera RGB from ``{"rgb": [[r, g, b], …]}`` JSON or a CSV of 24 rows (r, g, b).

    Parameters
    ----------
    path : str or PathLike
        A JSON or CSV file.

    Returns
    -------
    ndarray
        (24, 3) linear camera RGB.
    """
    source = Path(path)
    if source.suffix.lower() == ".csv":
        try:
            rows = np.loadtxt(source, delimiter=",", ndmin=2, comments="#")
        except (OSError, ValueError) as exc:
            raise ScatterLabError(f"cannot read patches {source}: {exc}") from None
        return _check_patches(rows[:, -3:] if rows.shape[1] > 3 else rows, source.name)
    from scatterlab.files import read_json

    data = read_json(source, "patches")
    if not isinstance(data, dict) or "rgb" not in data:
        raise ScatterLabError(f'{source.name} must hold {{"rgb": [[r, g, b], … 24 rows]}}')
    try:
        return _check_patches(np.asarray(data["rgb"], dtype=float), f"{source.name}: rgb")
    except (TypeError, ValueError):
        raise ScatterLabError(f"{source.name}: rgb must be 24 rows of three numbers") from None


def sample_patches(image: np.ndarray, corners: np.ndarray) -> np.ndarray:
    """Per-patch medians (24 × 3) from an image of the chart and its four outer corners in pixels
    (x right, y down; clockwise from dark skin's corner): a homography maps the 6 × 4 grid onto them.

    Parameters
    ----------
    image : array_like
        A linear image of the chart, (H, W, 3).
    corners : array_like
        Its four outer corners, pixels, (4, 2).

    Returns
    -------
    ndarray
        (24, 3) medians.
    """
    image = np.asarray(image, dtype=float)
    corners = np.asarray(corners, dtype=float)
    if corners.shape != (4, 2):
        raise ScatterLabError(f"give the chart's four corners as x,y pairs, got {corners.size} numbers")
    height, width = image.shape[:2]
    if np.any(corners < 0) or np.any(corners[:, 0] > width - 1) or np.any(corners[:, 1] > height - 1):
        raise ScatterLabError(f"a chart corner lies outside the {width}×{height} image")
    columns, rows = GRID
    transform = chart_transform(corners)
    offsets = np.linspace(0.25, 0.75, 9)
    u, v = np.meshgrid(offsets, offsets)
    patches = []
    for row in range(rows):
        for column in range(columns):
            points = transform(np.stack([column + u.ravel(), row + v.ravel()], axis=-1))
            x = np.clip(np.round(points[:, 0]).astype(int), 0, width - 1)
            y = np.clip(np.round(points[:, 1]).astype(int), 0, height - 1)
            patches.append(np.median(image[y, x, :3], axis=0))
    return np.array(patches)


def chart_transform(corners: np.ndarray):
    """The projective map from chart coordinates (columns 0–6 across, rows 0–4 down) to image pixels,
    scikit-image's ``ProjectiveTransform`` through the four corners; degenerate corners are an error.

    Parameters
    ----------
    corners : array_like
        The chart's four outer corners, pixels, (4, 2).

    Returns
    -------
    skimage.transform.ProjectiveTransform
        Chart coordinates → image pixels.
    """
    from skimage.transform import ProjectiveTransform

    source = np.array([[0, 0], [GRID[0], 0], [GRID[0], GRID[1]], [0, GRID[1]]], dtype=float)
    target = np.asarray(corners, dtype=float)
    if hasattr(ProjectiveTransform, "from_estimate"):  # scikit-image ≥ 0.26
        transform = ProjectiveTransform.from_estimate(source, target)
        ok = bool(transform)
    else:
        transform = ProjectiveTransform()
        ok = transform.estimate(source, target)
    if not ok or abs(np.linalg.det(transform.params)) < 1e-12 or _collinear(target):
        raise ScatterLabError("the four corners are degenerate (collinear or repeated)")
    return transform


def _collinear(points: np.ndarray) -> bool:
    for skip in range(4):
        a, b, c = np.delete(points, skip, axis=0)
        (ux, uy), (vx, vy) = b - a, c - a
        if abs(ux * vy - uy * vx) < 1e-6 * max(np.ptp(points), 1.0) ** 2:
            return True
    return False


def plot_calibration(calibration: Calibration, camera_rgb: np.ndarray, path: str | os.PathLike, *,
                     reference: np.ndarray | None = None, overwrite: bool = False) -> Path:
    """Chart swatches, each split: reference (left) | calibrated camera colour (right), with its ΔE00.

    Parameters
    ----------
    calibration : Calibration
        The fit.
    camera_rgb : array_like
        The patches' camera RGB, (24, 3).
    path : str or PathLike
        The PNG to write.
    reference : array_like, optional
        The patches' XYZ (colour-science's chart by default).
    overwrite : bool
        Replace an existing file.

    Returns
    -------
    Path
        The file written.
    """
    from scatterlab.color.display import working_to_srgb, xyz_to_working
    from scatterlab.plotting import pyplot, save_figure

    target = reference if reference is not None else reference_xyz()[0]
    left = working_to_srgb(xyz_to_working(target, white_xy=calibration.white_xy))
    right = working_to_srgb(calibration.to_working(camera_rgb))
    plt = pyplot()
    fig, axes = plt.subplots(GRID[1], GRID[0], figsize=(9, 6.2))
    for index, ax in enumerate(axes.ravel()):
        swatch = np.zeros((20, 40, 3))
        swatch[:, :20], swatch[:, 20:] = left[index], right[index]
        ax.imshow(swatch)
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_title(f"ΔE00 {calibration.per_patch[index]:.2f}", fontsize=8)
    summary = calibration.summary()
    fig.suptitle(f"reference | calibrated (degree {calibration.degree}): ΔE00 {summary['delta_e00_mean']:.2f} ± "
                 f"{summary['delta_e00_sd']:.2f}, max {summary['delta_e00_max']:.2f} (before BFGS "
                 f"{summary['delta_e00_mean_before_refinement']:.2f})", fontsize=10)
    fig.tight_layout()
    return save_figure(fig, path, overwrite=overwrite)
