"""Linear working-space RGB → CIE XYZ → display sRGB."""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from scatterlab.color.bands import _cmfs


@lru_cache(maxsize=1)
def _working_to_xyz_matrix() -> np.ndarray:
    """3×3 matrix taking working-space RGB to CIE 1964 10° XYZ, white (1,1,1) → Y = 1.

    The CIE 1964 transformation XYZ₁₀ = M · (r̄₁₀, ḡ₁₀, b̄₁₀) (CIE 15:2004) is taken
    from colour-science's ``RGB_10_degree_cmfs_to_XYZ_10_degree_cmfs`` by a least-squares
    fit over the dataset (exact, it is linear). Our channels are normalised by ∫c̄ dλ,
    so the columns are scaled by those integrals.
    """
    from colour.colorimetry import RGB_10_degree_cmfs_to_XYZ_10_degree_cmfs

    cmfs = _cmfs()
    rgb_bar = np.asarray(cmfs.values, dtype=float)
    xyz_bar = np.asarray(RGB_10_degree_cmfs_to_XYZ_10_degree_cmfs(cmfs.wavelengths), dtype=float)
    cie_matrix = np.linalg.lstsq(rgb_bar, xyz_bar, rcond=None)[0].T
    matrix = cie_matrix * rgb_bar.sum(axis=0)[None, :]
    return matrix / matrix[1].sum()


def working_white_xy() -> np.ndarray:
    """Chromaticity of the working white (1, 1, 1): the equal-energy spectrum under these CMFs.

    Returns
    -------
    ndarray
        The xy chromaticity, (2,).
    """
    import colour

    return colour.XYZ_to_xy(np.asarray(_working_to_xyz_matrix()).sum(axis=1))


def _bradford(xyz: np.ndarray, source_xy: np.ndarray, target_xy: np.ndarray) -> np.ndarray:
    import colour

    return colour.chromatic_adaptation(xyz, colour.xy_to_XYZ(source_xy), colour.xy_to_XYZ(target_xy),
                                       method="Von Kries", transform="Bradford")


def working_to_xyz(rgb: np.ndarray, *, white_xy: np.ndarray | None = None) -> np.ndarray:
    """CIE 1964 10° XYZ of linear working-space RGB (``(..., 3)``); white → Y = 1. With ``white_xy``
    (e.g. D50's) the XYZ are then adapted from the working white to that white (Bradford).

    Parameters
    ----------
    rgb : array_like
        Linear working-space RGB, (..., 3).
    white_xy : array_like, optional
        A white to adapt to (xy chromaticity).

    Returns
    -------
    ndarray
        CIE XYZ, (..., 3).

    References
    ----------
    CIE 015:2018, *Colorimetry*, 4th ed. (the 1964 10° standard observer); K. M. Lam, "Metamerism and
    colour constancy", PhD thesis, University of Bradford, 1985 (the Bradford adaptation), both through
    colour-science.
    """
    xyz = np.asarray(rgb, dtype=float) @ _working_to_xyz_matrix().T
    return xyz if white_xy is None else _bradford(xyz, working_white_xy(), white_xy)


def xyz_to_working(xyz: np.ndarray, *, white_xy: np.ndarray | None = None) -> np.ndarray:
    """Linear working RGB of CIE XYZ (``(..., 3)``); with ``white_xy`` (e.g. D50's) the XYZ are first
    adapted from that white to the working white (Bradford), so that white maps to (Y, Y, Y).

    Parameters
    ----------
    xyz : array_like
        CIE XYZ, (..., 3).
    white_xy : array_like, optional
        The white the XYZ are relative to (xy chromaticity).

    Returns
    -------
    ndarray
        Linear working-space RGB, (..., 3).
    """
    xyz = np.asarray(xyz, dtype=float)
    if white_xy is not None:
        xyz = _bradford(xyz, white_xy, working_white_xy())
    return xyz @ np.linalg.inv(_working_to_xyz_matrix()).T


def working_to_srgb(rgb: np.ndarray, *, encode: bool = True, clip: bool = True) -> np.ndarray:
    """Convert linear working-space RGB to sRGB for display.

    The working white (1, 1, 1) is the equal-energy spectrum; its chromaticity (within
    2 % of E = (⅓, ⅓) with these CMFs) is adapted to sRGB's D65 with the Bradford
    transform (colour-science), so working white displays as sRGB white. ``encode``
    applies the sRGB transfer function; ``clip`` limits the result to [0, 1].

    Parameters
    ----------
    rgb : array_like
        Linear working-space RGB, (..., 3).
    encode : bool
        Apply the sRGB transfer function (display values) or keep linear sRGB.
    clip : bool
        Limit the result to [0, 1].

    Returns
    -------
    ndarray
        sRGB, (..., 3).

    References
    ----------
    IEC 61966-2-1:1999 (sRGB); the Bradford chromatic adaptation through colour-science.
    """
    import colour

    srgb = colour.XYZ_to_RGB(
        working_to_xyz(rgb),
        colour.RGB_COLOURSPACES["sRGB"],
        illuminant=working_white_xy(),
        chromatic_adaptation_transform="Bradford",
        apply_cctf_encoding=False,
    )
    if clip:
        srgb = np.clip(srgb, 0.0, 1.0)
    if encode:  # the transfer function is defined for non-negative values only
        srgb = colour.cctf_encoding(np.maximum(srgb, 0.0), function="sRGB")
    return srgb


def srgb_to_working(srgb: np.ndarray, *, encoded: bool = True) -> np.ndarray:
    """Inverse of :func:`working_to_srgb` (without clipping): display sRGB → linear working RGB.

    Parameters
    ----------
    srgb : array_like
        sRGB values, (..., 3).
    encoded : bool
        Whether the values carry the sRGB transfer function (display values) or are linear.

    Returns
    -------
    ndarray
        Linear working-space RGB, (..., 3).
    """
    import colour

    linear = colour.cctf_decoding(np.asarray(srgb, dtype=float), function="sRGB") if encoded else np.asarray(srgb, float)
    xyz = colour.RGB_to_XYZ(
        linear,
        colour.RGB_COLOURSPACES["sRGB"],
        illuminant=working_white_xy(),
        chromatic_adaptation_transform="Bradford",
        apply_cctf_decoding=False,
    )
    return xyz @ np.linalg.inv(_working_to_xyz_matrix()).T
