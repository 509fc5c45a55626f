"""From photographs to a comparable scene (paper II §3): HDR merging (:mod:`~scatterlab.capture.hdr`), camera colour
calibration against a ColorChecker (:mod:`~scatterlab.capture.calibration`), mirror-probe environment maps (:mod:`~scatterlab.capture.probe`)
and marker placement (:mod:`~scatterlab.capture.placement`). numpy, scipy and colour-science; no Mitsuba."""

from scatterlab.capture.calibration import (Calibration, calibrate, chart_transform, delta_e00, load_calibration,
                                            load_patches, plot_calibration, reference_xyz, sample_patches)
from scatterlab.capture.hdr import Exposure, HDRResult, exif_exposure_time, merge_exposures, read_exposure
from scatterlab.capture.placement import RigidTransform, Triangulated, fit_rigid, triangulate
from scatterlab.capture.probe import (MirrorBall, UnwrappedProbe, conductor_reflectance, fit_circle, level_camera,
                                      map_directions, merge_views, solid_angles, unwrap)

__all__ = [
    "Calibration", "Exposure", "HDRResult", "MirrorBall", "RigidTransform", "Triangulated", "UnwrappedProbe",
    "calibrate", "chart_transform", "conductor_reflectance", "delta_e00", "exif_exposure_time", "fit_circle",
    "fit_rigid", "level_camera", "load_calibration", "load_patches", "map_directions", "merge_exposures",
    "merge_views", "plot_calibration", "read_exposure", "reference_xyz", "sample_patches", "solid_angles",
    "triangulate", "unwrap",
]
