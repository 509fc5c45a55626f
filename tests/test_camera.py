"""The one camera model: its pixel convention is Mitsuba's film's (a lamp lands where it projects), rays and
projections invert each other, and OpenCV calibrations convert once, exactly."""

import numpy as np
import pytest

from scatterlab import ScatterLabError
from scatterlab.geometry.camera import PinholeCamera, from_opencv_px, to_opencv_px


def test_rays_through_pixel_centres_project_back_onto_them():
    camera = PinholeCamera.look_at((0.7, -2.0, 0.9), (0.0, 0.1, 0.3), 40.0, 32, 24)
    xy = camera.pixel_centres()
    assert xy[0].tolist() == [0.5, 0.5] and xy[-1].tolist() == [31.5, 23.5]
    points = np.asarray(camera.eye) + camera.directions(xy) * np.linspace(0.5, 4.0, len(xy))[:, None]
    assert np.allclose(camera.project(points), xy, atol=1e-9)
    assert np.allclose(camera.directions(camera.principal_px), np.subtract((0.0, 0.1, 0.3), camera.eye)
                       / np.linalg.norm(np.subtract((0.0, 0.1, 0.3), camera.eye)))
    assert camera.fov_deg == pytest.approx(40.0)
    assert np.isnan(camera.project(np.asarray(camera.eye) - camera.directions(xy[:1]))).all()  # behind it


def test_opencv_calibrations_convert_once_and_back():
    rng = np.random.default_rng(3)
    K = np.array([[900.0, 0.0, 319.5], [0.0, 900.0, 239.5], [0.0, 0.0, 1.0]])  # a centred principal point
    R, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    R *= np.sign(np.linalg.det(R))
    t = np.array([0.1, -0.2, 2.0])
    camera = PinholeCamera.from_opencv(K, R, t, 640, 480)
    assert camera.principal_px == (320.0, 240.0)  # ScatterLab's centred principal point is (W/2, H/2)
    assert np.allclose(camera.opencv_K, K) and np.allclose(camera.t, t)
    points = rng.normal(size=(20, 3)) * 0.3
    opencv = (points @ R.T + t) @ K.T
    assert np.allclose(camera.project(points), from_opencv_px(opencv[:, :2] / opencv[:, 2:]), atol=1e-9)
    assert np.allclose(to_opencv_px(from_opencv_px([3.0, 4.0])), [3.0, 4.0])
    with pytest.raises(ScatterLabError, match="square pixels"):
        PinholeCamera.from_opencv(np.diag([900.0, 800.0, 1.0]), R, t)
    with pytest.raises(ScatterLabError, match="rotation"):
        PinholeCamera(900.0, (1.0, 1.0), 4, 4, rotation=((1, 0, 0), (0, 1, 0), (0, 0, -1)))
    with pytest.raises(ScatterLabError, match="no image size"):
        PinholeCamera.from_opencv(K, R, t).pixel_centres()


@pytest.mark.slow
def test_a_lamp_lands_where_the_camera_projects_it_in_mitsubas_film():
    """Mitsuba renders a small lamp with the camera's own pose and field of view; the image centroid of the
    lamp is the projected point to 0.05 px — the pixel convention is the film's (centres at +½)."""
    from scatterlab.render.plugins import register

    mi = register()
    width, height = 96, 72
    camera = PinholeCamera.look_at((0.3, -1.5, 0.6), (0.0, 0.0, 0.2), 35.0, width, height)
    lamp = np.asarray(camera.eye) + 0.8 * camera.directions(np.array([62.6, 19.7]))  # 2.3 px across
    scene = mi.load_dict({
        "type": "scene", "integrator": {"type": "direct"},
        "sensor": {"type": "perspective", "fov": camera.fov_deg, "fov_axis": "x",
                   "to_world": mi.ScalarTransform4f().look_at(origin=list(camera.eye), target=[0.0, 0.0, 0.2],
                                                              up=[0, 0, 1]),
                   "film": {"type": "hdrfilm", "width": width, "height": height, "rfilter": {"type": "box"}}},
        "lamp": {"type": "sphere", "center": lamp.tolist(), "radius": 0.012, "emitter": {"type": "area", "radiance": 1.0}}})
    image = np.asarray(mi.render(scene, spp=256))[..., 0]
    ys, xs = np.mgrid[0:height, 0:width] + 0.5  # pixel centres in the film's convention
    centroid = np.array([(image * xs).sum(), (image * ys).sum()]) / image.sum()
    assert np.allclose(centroid, camera.project(lamp), atol=0.05), (centroid, camera.project(lamp))
