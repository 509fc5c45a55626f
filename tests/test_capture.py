"""Capture (paper II §3): HDR merging, colour calibration, probe geometry and optics, marker placement —
each against ground truth ScatterLab makes itself."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from scatterlab import ScatterLabError
from scatterlab.capture.calibration import (PATCHES, calibrate, delta_e00, load_calibration, load_patches, reference_xyz,
                                       sample_patches)
from scatterlab.capture.hdr import Exposure, merge_exposures
from scatterlab.capture.placement import fit_rigid, triangulate
from scatterlab.capture.probe import (MirrorBall, conductor_reflectance, fit_circle, map_directions, metal_index, solid_angles)
from scatterlab.geometry.camera import PinholeCamera
from scatterlab.capture.synthetic import SyntheticCamera, chart_reflectances, mixtures, xyz_d50

# --- HDR -------------------------------------------------------------------------------------------

RADIANCE_RANGE = (0.05, 400.0)
TIMES = (1 / 500, 1 / 60, 1 / 8, 1.0)


def _scene(seed=0, shape=(40, 60)):
    rng = np.random.default_rng(seed)
    grey = np.exp(rng.uniform(*np.log(RADIANCE_RANGE), (*shape, 1)))
    return grey * np.array([1.0, 0.8, 0.5])


def _stack(radiance, encode, bits, seed=1):
    import colour

    rng = np.random.default_rng(seed)
    frames = []
    for t in TIMES:
        linear = np.clip(radiance * t + rng.normal(0, 5e-4, radiance.shape), 0, 1)
        stored = colour.cctf_encoding(linear, function="sRGB") if encode else linear
        levels = 2**bits - 1
        frames.append(Exposure(np.round(stored * levels) / levels, t, f"{t:.4f}s", bits))
    return frames


def test_a_linear_stack_merges_to_the_radiance():
    radiance = _scene()
    result = merge_exposures(_stack(radiance, False, 16), response="linear")
    ratio = result.image / radiance
    assert abs(np.median(ratio) - 1) < 0.005 and np.percentile(np.abs(ratio - 1), 95) < 0.03
    assert result.clipped_high_fraction == 0 and result.clipped_low_fraction == 0 and result.exposures == 4


@pytest.mark.parametrize("response", ["srgb", "recover"])
def test_an_8_bit_srgb_stack_merges_through_its_response(response):
    radiance = _scene(2)
    result = merge_exposures(_stack(radiance, True, 8, seed=3), response=response)
    ratio = (result.image / radiance)[radiance[..., 0] > 5]  # above the darkest frames' quantisation
    assert abs(np.median(ratio) - 1) < 0.02 and np.percentile(np.abs(ratio - 1), 90) < 0.06


def test_clipped_pixels_are_reported_and_bad_stacks_refused():
    radiance = _scene(4)
    radiance[:4] = 5000.0  # brighter than the shortest exposure can hold
    result = merge_exposures(_stack(radiance, False, 16), response="linear")
    assert result.clipped_high_fraction == pytest.approx(4 / 40, abs=1e-9)
    small = Exposure(np.zeros((10, 10, 3)), 1.0, "small")
    with pytest.raises(ScatterLabError, match="differ in size"):
        merge_exposures([small, Exposure(np.zeros((12, 10, 3)), 2.0, "big")])
    with pytest.raises(ScatterLabError, match="exposure time must be > 0"):
        Exposure(np.zeros((2, 2, 3)), 0.0, "x")
    with pytest.raises(ScatterLabError, match="at least two exposures"):
        merge_exposures([small], response="recover")


# --- colour calibration -----------------------------------------------------------------------------

def _held_out(count=200):
    reference, _ = reference_xyz()
    chart = xyz_d50(chart_reflectances())
    return xyz_d50(mixtures(count, seed=3)) * reference[18, 1] / chart[18, 1]  # the chart's white level


@pytest.mark.parametrize("degree", [1, 2, 3])
def test_calibration_recovers_colours_through_a_known_camera(degree):
    camera = SyntheticCamera()
    reference, white = reference_xyz()
    calibration = calibrate(camera.shoot(reference, seed=1), degree=degree)
    held = _held_out()
    recovered = calibration.to_xyz(camera.shoot(held, seed=4))
    assert calibration.per_patch.mean() < 1.0
    assert delta_e00(recovered, held, white).mean() < 2.0
    assert calibration.per_patch.mean() <= calibration.per_patch_before_refinement.mean()  # BFGS never worsens


def test_a_user_reference_overrides_the_chart_data():
    spectra = chart_reflectances()
    truth = xyz_d50(spectra)
    camera = SyntheticCamera(noise=0.0, gamma=1.0)
    calibration = calibrate(camera.shoot(truth), degree=1, reference=truth, white_xy=np.array([0.3457, 0.3585]))
    assert calibration.reference == "user-supplied" and calibration.per_patch.max() < 0.05  # exactly invertible


def test_patches_sampled_from_an_image_by_its_corners(tmp_path):
    reference, white = reference_xyz()
    height, width = 300, 420
    corners = np.array([[40, 50], [380, 30], [395, 270], [30, 255]], float)
    from scatterlab.capture.calibration import chart_transform

    transform = chart_transform(corners)
    yy, xx = np.mgrid[0:height, 0:width]
    chart = transform.inverse(np.stack([xx.ravel(), yy.ravel()], axis=-1))
    column, row = np.floor(chart[:, 0]).astype(int), np.floor(chart[:, 1]).astype(int)
    inside = (column >= 0) & (column < 6) & (row >= 0) & (row < 4)
    xyz = np.where(inside[:, None], reference[np.where(inside, row * 6 + column, 0)], 0.05)
    camera = SyntheticCamera(noise=0.004)  # per pixel; the per-patch medians average it down
    image = camera.shoot(xyz, seed=9).reshape(height, width, 3)
    patches = sample_patches(image, corners)
    noiseless = SyntheticCamera(noise=0.0).shoot(reference)
    assert np.allclose(patches, noiseless, atol=2e-3)
    calibration = calibrate(patches)
    assert calibration.per_patch.mean() < 1.0
    path = calibration.save(tmp_path / "calib.json")
    again = load_calibration(path)
    assert np.allclose(again.to_xyz(patches), calibration.to_xyz(patches))
    assert again.summary() == calibration.summary()  # the fit's figures, before refinement too, come back
    with pytest.raises(ScatterLabError, match="outside"):
        sample_patches(image, corners + [500, 0])
    with pytest.raises(ScatterLabError, match="degenerate"):
        sample_patches(image, np.array([[10, 10], [20, 20], [30, 30], [10, 90]], float))


def test_patch_files_are_validated(tmp_path):
    (tmp_path / "ok.csv").write_text("\n".join("0.1,0.2,0.3" for _ in range(PATCHES)))
    assert load_patches(tmp_path / "ok.csv").shape == (PATCHES, 3)
    (tmp_path / "short.json").write_text('{"rgb": [[0.1, 0.2, 0.3]]}')
    with pytest.raises(ScatterLabError, match="must be 24 rows"):
        load_patches(tmp_path / "short.json")
    with pytest.raises(ScatterLabError, match="degree must be one of 1, 2, 3"):
        calibrate(np.ones((PATCHES, 3)), degree=4)
    with pytest.raises(ScatterLabError, match="do not span three colour dimensions"):
        calibrate(np.ones((PATCHES, 3)))


# --- probe geometry and optics ----------------------------------------------------------------------

def test_conductor_reflectance_has_its_closed_forms():
    index = metal_index("chrome")
    normal = ((index.real - 1) ** 2 + index.imag**2) / ((index.real + 1) ** 2 + index.imag**2)
    assert np.allclose(conductor_reflectance(np.array(1.0), index), normal)
    assert np.allclose(conductor_reflectance(np.array(0.0), index), 1.0)
    assert np.all((0.5 < normal) & (normal < 0.75))  # chromium reflects 55–70 % in the visible (Palik)
    assert np.allclose(conductor_reflectance(np.array(1.0), np.array([1.5 + 0j])), 0.04)  # a dielectric


def test_the_map_covers_the_sphere_once():
    assert solid_angles(64).sum() == pytest.approx(4 * np.pi)
    d = map_directions(64)
    assert np.allclose(np.linalg.norm(d, axis=-1), 1) and d[0, :, 1].min() > 0.99  # the top row is up


def test_circle_fit_and_ball_placement():
    angles = np.linspace(0, 2 * np.pi, 12, endpoint=False)
    points = np.stack([200 + 50 * np.cos(angles), 150 + 50 * np.sin(angles)], axis=-1)
    assert np.allclose(fit_circle(points), (200, 150, 50))
    with pytest.raises(ScatterLabError, match="collinear"):
        fit_circle(np.array([[0, 0], [1, 1], [2, 2]], float))
    camera = PinholeCamera(800.0, (200.0, 150.0), 400, 300)
    ball = MirrorBall.from_image(camera, (200.0, 150.0), 40.0, 0.5, 0.025)
    assert np.allclose(ball.center_m, (0, 0, 0.5))
    with pytest.raises(ScatterLabError, match="leaves the image"):
        MirrorBall.from_image(camera, (380.0, 150.0), 40.0, 0.5, 0.025)


# --- placement ---------------------------------------------------------------------------------------

def _views():
    K = np.array([[1200, 0, 640], [0, 1200, 480], [0, 0, 1.0]])

    def look(eye):
        z = -eye / np.linalg.norm(eye)
        x = np.cross(z, [0, 0, 1.0])
        x /= np.linalg.norm(x)
        R = np.stack([x, np.cross(z, x), z])
        return PinholeCamera.from_opencv(K, R, -R @ eye)

    return [look(np.array(e)) for e in ([0.8, -1.0, 0.5], [-0.9, -0.9, 0.6], [0.1, -1.2, 1.0])]


def test_a_rigid_transform_is_recovered_from_noisy_triangulated_markers():
    rng = np.random.default_rng(0)
    views = _views()
    model = {f"m{i}": rng.uniform(-0.05, 0.05, 3) for i in range(8)}
    rotation = Rotation.from_euler("xyz", [20, -35, 60], degrees=True).as_matrix()
    shift = np.array([0.02, 0.01, 0.05])
    errors = {}
    for sigma in (0.25, 1.0):
        angles = []
        for trial in range(10):
            world = {}
            for name, x in model.items():
                pixels = [v.project(rotation @ x + shift) + rng.normal(0, sigma, 2) for v in views]
                if name == "m3":
                    pixels[1] = pixels[1] + 40.0  # a mismatched detection: an outlier view
                marker = triangulate(views, pixels)
                assert name != "m3" or marker.dropped == (1,)
                world[name] = marker.position
            fit = fit_rigid(model, world)
            angles.append(np.degrees(Rotation.from_matrix(fit.rotation.T @ rotation).magnitude()))
        errors[sigma] = float(np.mean(angles))
    assert errors[0.25] < 0.3 and 2.0 < errors[1.0] / errors[0.25] < 8.0  # error ∝ noise


def test_a_reflection_is_never_returned_and_scale_is_recovered():
    rng = np.random.default_rng(1)
    model = {f"m{i}": rng.normal(size=3) for i in range(6)}
    mirrored = fit_rigid(model, {k: v * np.array([1, 1, -1]) for k, v in model.items()})  # a mirror image
    assert np.linalg.det(mirrored.rotation) == pytest.approx(1.0) and mirrored.rms_m > 0.1
    rotation = Rotation.from_euler("z", 30, degrees=True).as_matrix()
    scaled = fit_rigid(model, {k: 2.5 * rotation @ v + 1.0 for k, v in model.items()}, with_scale=True)
    assert scaled.scale == pytest.approx(2.5) and scaled.rms_m < 1e-9
    with pytest.raises(ScatterLabError, match="collinear"):
        fit_rigid({str(i): np.array([i, 0, 0.0]) for i in range(4)}, {str(i): np.array([0, i, 0.0]) for i in range(4)})
    with pytest.raises(ScatterLabError, match="two or more views"):
        triangulate(_views(), [np.zeros(2), None, None])
