"""``scatterlab capture``: from photographs to a comparable scene — HDR merging, colour calibration,
mirror-probe environment maps and marker placement (paper II §3)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from scatterlab.cli._arguments import add_result_flags, complex_index, integer, number, number_list, print_json


def _pair(text: str) -> tuple[float, float]:
    values = number_list(number())(text)
    if len(values) != 2:
        raise argparse.ArgumentTypeError(f"expected X,Y, got {text!r}")
    return values[0], values[1]


def _points(text: str) -> np.ndarray:
    values = number_list(number())(text)
    if len(values) % 2:
        raise argparse.ArgumentTypeError(f"expected x,y pairs, got {len(values)} numbers")
    return np.array(values).reshape(-1, 2)


def _indices(text: str) -> np.ndarray:
    parts = [p for p in text.split(",") if p.strip()]
    if len(parts) not in (1, 3):
        raise argparse.ArgumentTypeError("give one complex index, or three (R, G, B), comma-separated")
    values = [complex_index(p) for p in parts]
    return np.array(values * 3 if len(values) == 1 else values)


def _vector(text: str) -> np.ndarray:
    values = number_list(number())(text)
    if len(values) != 3 or np.linalg.norm(values) == 0:
        raise argparse.ArgumentTypeError(f"expected a non-zero X,Y,Z, got {text!r}")
    return np.array(values)


def register(groups: argparse._SubParsersAction) -> None:
    from scatterlab.capture.calibration import DEGREES
    from scatterlab.capture.hdr import RESPONSES
    from scatterlab.capture.probe import METALS, MODELS

    group = groups.add_parser("capture", help="photographs to a comparable scene: HDR, colour, probes, markers")
    commands = group.add_subparsers(dest="command", metavar="COMMAND", required=True, parser_class=type(group))

    hdr = commands.add_parser("hdr", help="merge an exposure stack into a linear EXR",
                              description="Merge exposures of one scene (16-bit/float TIFFs developed linearly, or "
                                          "8-bit JPEG/PNG through the sRGB curve or a recovered response) into relative "
                                          "radiance (value per second of exposure) with colour-hdri.")
    hdr.add_argument("images", nargs="+", metavar="IMAGE")
    hdr.add_argument("--out", required=True, metavar="FILE.exr")
    hdr.add_argument("--times", type=number_list(number(0, 1e5, low_open=True)), metavar="T1,T2,…",
                     help="exposure times in seconds, one per image (default: from EXIF)")
    hdr.add_argument("--response", choices=RESPONSES, default=None,
                     help="linear (default for 16-bit and float images), srgb (default for 8-bit) or recover")
    hdr.add_argument("--noise-floor", type=number(0, 0.5), default=0.01, metavar="Z",
                     help="stored values below this carry no weight (default 0.01)")
    hdr.add_argument("--saturation", type=number(0.5, 1), default=0.99, metavar="Z",
                     help="stored values above this carry no weight (default 0.99)")
    add_result_flags(hdr, run_hdr)

    calibrate = commands.add_parser("calibrate", help="fit camera RGB → XYZ (D50) → working RGB on a ColorChecker",
                                    description="Root-polynomial colour correction (Finlayson 2015) of the 24 patches "
                                                "of a ColorChecker Classic, refined by BFGS on the mean ΔE00; the "
                                                "reference is colour-science's ColorChecker24 - After November 2014.")
    source = calibrate.add_mutually_exclusive_group(required=True)
    source.add_argument("--patches", metavar="FILE.json|FILE.csv", help='{"rgb": [[r, g, b], … 24 rows]} or 24 CSV rows')
    source.add_argument("--image", metavar="FILE", help="a linear image of the chart (with --corners)")
    calibrate.add_argument("--corners", type=_points, metavar="x,y,x,y,x,y,x,y",
                           help="the chart's outer corners, clockwise from dark skin's")
    calibrate.add_argument("--degree", type=int, choices=DEGREES, default=2, help="root-polynomial degree (default 2)")
    calibrate.add_argument("--reference", metavar="FILE.json",
                           help='your own chart measurements: {"xyz": [[X, Y, Z], … 24 rows], "white_xy": [x, y]}')
    calibrate.add_argument("--out", required=True, metavar="calib.json")
    calibrate.add_argument("--plot", metavar="FILE.png", help="also draw the swatches: reference | calibrated")
    add_result_flags(calibrate, run_calibrate)

    apply = commands.add_parser("apply", help="convert a linear camera image to working RGB with a calibration")
    apply.add_argument("calibration", metavar="calib.json")
    apply.add_argument("image", metavar="IMAGE")
    apply.add_argument("--out", required=True, metavar="FILE.exr")
    add_result_flags(apply, run_apply)

    probe = commands.add_parser("probe", help="unwrap a mirror-ball photograph into a latitude–longitude EXR",
                                description="Unwrap a linear photograph of a chrome ball (pinhole camera, x right, y "
                                            "down; pixel positions in OpenCV's convention, centres at integers) into a latitude–longitude environment "
                                            "map, dividing by the metal's Fresnel reflectance; unrecoverable "
                                            "directions are 0.")
    probe.add_argument("photo", metavar="PHOTO.exr", nargs="?", help="one probe photograph (or --views)")
    probe.add_argument("--views", metavar="probes.json",
                       help='several posed photographs of the ball, merged: {"views": [{"image": …, "center_px": [x, y], '
                            '"radius_px": r, "camera_forward": [x, y, z]}, …]} plus focal_px, distance_m, '
                            'ball_radius_m (each also per view)')
    probe.add_argument("--center", type=_pair, metavar="X,Y", help="the ball's centre in the image (pixels)")
    probe.add_argument("--radius-px", type=number(0, 1e6, low_open=True), metavar="R", help="its radius in pixels")
    probe.add_argument("--edge-points", type=_points, metavar="x,y,…",
                       help="points on the ball's outline, instead of --center and --radius-px (a circle fit)")
    probe.add_argument("--focal-px", type=number(0, 1e7, low_open=True), metavar="F")
    probe.add_argument("--principal", type=_pair, metavar="X,Y", help="principal point (default: the image centre)")
    probe.add_argument("--distance-m", type=number(0, 1e4, low_open=True), metavar="D",
                       help="camera to ball centre, metres")
    probe.add_argument("--ball-radius-m", type=number(0, 10, low_open=True), metavar="r")
    metal = probe.add_mutually_exclusive_group()
    metal.add_argument("--metal", choices=tuple(METALS), default="chrome", help="the ball's metal (default chrome)")
    metal.add_argument("--metal-index", type=_indices, metavar="N+Kj[,N+Kj,N+Kj]", help="its complex index (R, G, B)")
    probe.add_argument("--model", choices=MODELS, default=MODELS[0],
                       help="exact (default: view direction from each point), pinhole (the paper's), orthographic")
    probe.add_argument("--camera-forward", type=_vector, metavar="X,Y,Z",
                       help="the camera's optical axis in ScatterLab's z-up world (level camera, no roll): the map "
                            "is then in world coordinates, ready for a scene's environment (default: camera frame)")
    probe.add_argument("--width", type=integer(8, 16384), default=1024, metavar="W", help="map width (height W/2)")
    probe.add_argument("--out", required=True, metavar="env.exr")
    add_result_flags(probe, run_probe)

    camera = commands.add_parser("camera", help="put a calibrated view's camera into a glass scene JSON",
                                 description="Replace the liquid glass scene's camera by view N of views.json "
                                             "(K, R, t as for place): position, orientation, focal length and "
                                             "principal point, for an image of the given size.")
    camera.add_argument("--views", required=True, metavar="views.json")
    camera.add_argument("--view", type=integer(0), default=0, metavar="N", help="which camera (default 0)")
    camera.add_argument("--image-size", type=_pair, required=True, metavar="W,H", help="the photograph's size in pixels")
    camera.add_argument("--scene", metavar="FILE.json", help="the scene to change (default: the built-in glass)")
    camera.add_argument("--out", required=True, metavar="FILE.json")
    add_result_flags(camera, run_camera)

    synth = commands.add_parser("synth", help="write a synthetic capture session with known truth (to try the rest)",
                                description="Render a juice glass lit by a known environment, a ColorChecker and a "
                                            "chrome ball, all 'photographed' by a synthetic camera, into DIR with "
                                            "session.json (the truth and every number the walk-through needs).")
    synth.add_argument("--out", required=True, metavar="DIR")
    synth.add_argument("--concentration", type=number(0, 5, low_open=True), default=1.2, metavar="G_PER_L",
                       help="the juice's true concentration (default 1.2 g/l)")
    synth.add_argument("--width", type=integer(16, 2048), default=160, metavar="W")
    synth.add_argument("--height", type=integer(16, 2048), default=120, metavar="H")
    synth.add_argument("--spp", type=integer(1, 1 << 20), default=512, metavar="N")
    synth.add_argument("--seed", type=integer(0), default=0, metavar="K")
    add_result_flags(synth, run_synth)

    place = commands.add_parser("place", help="triangulate markers and fit an object's rigid pose",
                                description="Triangulate markers seen in two or more calibrated views (DLT + least "
                                            "squares, outlier views dropped) and fit each piece's rotation and "
                                            "translation (never a reflection) from its markers' model coordinates.")
    place.add_argument("--views", required=True, metavar="views.json",
                       help='{"cameras": [{"K": 3×3, "R": 3×3, "t": [3]}, …], "markers": {"name": [[x, y] | null, …]}}')
    place.add_argument("--model-points", required=True, metavar="model.json",
                       help='{"pieces": {"piece": {"name": [X, Y, Z], …}, …}} or {"markers": {"name": [X, Y, Z]}}')
    place.add_argument("--with-scale", action="store_true", help="also fit one uniform scale")
    place.add_argument("--outlier-px", type=number(0, 1e4, low_open=True), default=3.0, metavar="PX",
                       help="drop a view whose reprojection error exceeds this (default 3 px)")
    place.add_argument("--mesh", metavar="FILE.ply|FILE.obj", help="a piece's mesh to move into place (one piece)")
    place.add_argument("--mesh-out", metavar="FILE.ply", help="where to write the placed mesh")
    add_result_flags(place, run_place)


def _read_linear(path: str) -> np.ndarray:
    from scatterlab.compare.images import load_image

    return load_image(path, assume="linear")


def _write_exr(path: str, image: np.ndarray, overwrite: bool) -> Path:
    from scatterlab.exr import write_exr

    return write_exr(path, np.asarray(image, dtype=np.float32), overwrite=overwrite)


def run_hdr(args: argparse.Namespace) -> int:
    from scatterlab.capture.hdr import merge_exposures, read_exposure
    from scatterlab.errors import ScatterLabError
    from scatterlab.files import check_writable

    check_writable(args.out, overwrite=args.overwrite)
    if args.times is not None and len(args.times) != len(args.images):
        raise ScatterLabError(f"{len(args.images)} images but {len(args.times)} exposure times")
    times = args.times or [None] * len(args.images)
    exposures = [read_exposure(path, t) for path, t in zip(args.images, times)]
    response = args.response or ("srgb" if max(e.bits for e in exposures) == 8 else "linear")
    result = merge_exposures(exposures, response=response, noise_floor=args.noise_floor, saturation=args.saturation)
    path = _write_exr(args.out, result.image, args.overwrite)
    summary = {"file": str(path), "exposures": result.exposures, "response": response,
               "times_s": sorted(e.exposure_time_s for e in exposures),
               "clipped_high_fraction": result.clipped_high_fraction, "clipped_low_fraction": result.clipped_low_fraction}
    if args.json:
        print_json(summary)
    print(f"wrote {path} from {result.exposures} exposures ({response} response); saturated in every frame: "
          f"{100 * result.clipped_high_fraction:.2f} %, below the noise floor in every frame: "
          f"{100 * result.clipped_low_fraction:.2f} %", file=sys.stderr)
    return 0


def run_calibrate(args: argparse.Namespace) -> int:
    from scatterlab.capture.calibration import PATCHES, calibrate, load_patches, plot_calibration, sample_patches
    from scatterlab.errors import ScatterLabError
    from scatterlab.files import check_writable, read_json

    check_writable(args.out, overwrite=args.overwrite)
    if args.plot:
        check_writable(args.plot, overwrite=args.overwrite)
    if args.image:
        if args.corners is None or len(args.corners) != 4:
            raise ScatterLabError("--image needs --corners with the chart's four corners (eight numbers)")
        rgb = sample_patches(_read_linear(args.image), args.corners)
    else:
        rgb = load_patches(args.patches)
    reference = white = None
    if args.reference:
        data = read_json(args.reference, "reference")
        try:
            reference = np.asarray(data["xyz"], dtype=float)
            white = np.asarray(data.get("white_xy", [0.34570, 0.35850]), dtype=float)
        except (KeyError, TypeError, ValueError, AttributeError):
            raise ScatterLabError(f'{args.reference} must hold {{"xyz": [[X, Y, Z], … {PATCHES} rows], '
                                  f'"white_xy": [x, y]}}') from None
    calibration = calibrate(rgb, degree=args.degree, reference=reference, white_xy=white)
    path = calibration.save(args.out, overwrite=args.overwrite)
    if args.plot:
        plot_calibration(calibration, rgb, args.plot, reference=reference, overwrite=args.overwrite)
    summary = calibration.summary()
    if args.json:
        print_json({"file": str(path), **{k: v for k, v in summary.items() if k != "matrix"}})
    print(f"wrote {path}: ΔE00 {summary['delta_e00_mean']:.2f} ± {summary['delta_e00_sd']:.2f} (max "
          f"{summary['delta_e00_max']:.2f}; root-polynomial alone {summary['delta_e00_mean_before_refinement']:.2f})",
          file=sys.stderr)
    return 0


def run_apply(args: argparse.Namespace) -> int:
    from scatterlab.capture.calibration import load_calibration
    from scatterlab.files import check_writable

    check_writable(args.out, overwrite=args.overwrite)
    calibration = load_calibration(args.calibration)
    image = _read_linear(args.image)
    path = _write_exr(args.out, calibration.to_working(image), args.overwrite)
    if args.json:
        print_json({"file": str(path), "width": image.shape[1], "height": image.shape[0]})
    print(f"wrote {path} (working RGB)", file=sys.stderr)
    return 0


def run_probe(args: argparse.Namespace) -> int:
    from scatterlab.capture.probe import merge_views, solid_angles
    from scatterlab.errors import ScatterLabError
    from scatterlab.files import check_writable

    check_writable(args.out, overwrite=args.overwrite)
    if (args.photo is None) == (args.views is None):
        raise ScatterLabError("give one probe photograph, or --views with several")
    if args.views:
        views = _probe_views(args)
        result = merge_views([unwrapped for unwrapped, _, _ in views])
    else:
        missing = [flag for flag, value in (("--focal-px", args.focal_px), ("--distance-m", args.distance_m),
                                            ("--ball-radius-m", args.ball_radius_m)) if value is None]
        if missing:
            raise ScatterLabError(f"a probe photograph needs {', '.join(missing)}")
        if args.edge_points is None and (args.center is None or args.radius_px is None):
            raise ScatterLabError("give the ball's --center and --radius-px, or --edge-points on its outline")
        view = {"image": args.photo, "focal_px": args.focal_px, "principal_px": args.principal,
                "distance_m": args.distance_m, "ball_radius_m": args.ball_radius_m, "center_px": args.center,
                "radius_px": args.radius_px, "edge_points": args.edge_points, "camera_forward": args.camera_forward}
        views = [_unwrap_view(view, args)]
        result = views[0][0]
    path = _write_exr(args.out, result.image, args.overwrite)
    recovered = float((solid_angles(result.weight.shape[1]) * (result.weight > 0)).sum() / (4 * np.pi))
    if args.json:
        print_json({"file": str(path), "model": args.model, "views": [{"center_px": list(c), "radius_px": r}
                                                                      for _, c, r in views],
                    "width": result.image.shape[1], "height": result.image.shape[0], "recovered_fraction": recovered})
    print(f"wrote {path}: {100 * recovered:.1f} % of the sphere of directions recovered from {len(views)} view(s) "
          f"({args.model} model)", file=sys.stderr)
    return 0


def _unwrap_view(view: dict, args: argparse.Namespace):
    """(unwrapped map, centre, radius) of one probe photograph described by ``view``, whose pixel
    positions (principal point, circle centre, edge points) are OpenCV's, as image tools give them."""
    from scatterlab.capture.probe import MirrorBall, fit_circle, level_camera, unwrap
    from scatterlab.geometry.camera import PinholeCamera, from_opencv_px

    photo = _read_linear(view["image"])
    height, width = photo.shape[:2]
    principal = view.get("principal_px") or ((width - 1) / 2, (height - 1) / 2)
    camera = PinholeCamera(float(view["focal_px"]), tuple(from_opencv_px(principal).tolist()), width, height)
    if view.get("edge_points") is not None:
        x, y, radius = fit_circle(np.asarray(view["edge_points"], float))
        centre = (x, y)
    else:
        centre, radius = tuple(view["center_px"]), float(view["radius_px"])
    ball = MirrorBall.from_image(camera, tuple(from_opencv_px(centre).tolist()), radius, float(view["distance_m"]),
                                 float(view["ball_radius_m"]))
    forward = view.get("camera_forward")
    pose = level_camera(np.asarray(forward, float)) if forward is not None else None
    unwrapped = unwrap(photo, camera, ball, width=args.width, model=args.model, metal=args.metal,
                       metal_index_rgb=args.metal_index, camera_to_world=pose)
    return unwrapped, centre, radius


def _probe_views(args: argparse.Namespace) -> list:
    from scatterlab.errors import ScatterLabError
    from scatterlab.files import read_json

    data = read_json(args.views, "probe views")
    entries = data.get("views") if isinstance(data, dict) else None
    if not isinstance(entries, list) or not entries:
        raise ScatterLabError(f'{args.views} must hold {{"views": [{{"image": …, "center_px": …, …}}, …]}}')
    shared = {k: v for k, v in data.items() if k != "views"}
    folder = Path(args.views).parent
    views = []
    for i, entry in enumerate(entries):
        view = {**shared, **entry} if isinstance(entry, dict) else {}
        missing = [key for key in ("image", "focal_px", "distance_m", "ball_radius_m", "camera_forward")
                   if view.get(key) is None]
        if "edge_points" not in view and ("center_px" not in view or "radius_px" not in view):
            missing.append("center_px and radius_px (or edge_points)")
        if missing:
            raise ScatterLabError(f"{args.views}: views[{i}] needs {', '.join(missing)}")
        view["image"] = str(folder / view["image"])
        try:
            views.append(_unwrap_view(view, args))
        except (TypeError, ValueError) as exc:
            raise ScatterLabError(f"{args.views}: views[{i}]: {exc}") from None
    return views


def _views(path: str, size: tuple[int, int] | None = None):
    """The views file's data and its cameras (OpenCV calibrations: K, R, t), of image ``size`` if given."""
    from scatterlab.errors import ScatterLabError
    from scatterlab.files import read_json
    from scatterlab.geometry.camera import PinholeCamera

    data = read_json(path, "views")
    try:
        return data, [PinholeCamera.from_opencv(c["K"], c["R"], c["t"], *(size or (None, None))) for c in data["cameras"]]
    except (KeyError, TypeError, ValueError) as exc:
        raise ScatterLabError(f"{path}: needs cameras, each with K, R and t ({exc})") from None


def run_camera(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from scatterlab.errors import ScatterLabError
    from scatterlab.render.scenes.description import to_dict
    from scatterlab.render.scenes.liquid_glass import CameraSpec, LiquidGlassScene
    from scatterlab.render.scenes.registry import read_scene, save_scene

    width, height = (int(v) for v in args.image_size)
    if width < 1 or height < 1 or (width, height) != tuple(args.image_size):
        raise ScatterLabError(f"--image-size must be two positive whole numbers, got {args.image_size}")
    _, views = _views(args.views, (width, height))
    if args.view >= len(views):
        raise ScatterLabError(f"{args.views} has {len(views)} camera(s); --view {args.view} is not one of them")
    description = read_scene(args.scene, kinds=("liquid",)) if args.scene else LiquidGlassScene()
    posed = replace(description, camera=CameraSpec.from_camera(views[args.view]))
    path = save_scene(posed, args.out, overwrite=args.overwrite)
    if args.json:
        print_json({"file": str(path), "camera": to_dict(posed.camera)})
    print(f"wrote {path} with camera {args.view} of {args.views}", file=sys.stderr)
    return 0


def run_synth(args: argparse.Namespace) -> int:
    from scatterlab.render.capture_session import synthesize_session

    session = synthesize_session(args.out, concentration_g_per_l=args.concentration, width=args.width,
                                 height=args.height, spp=args.spp, seed=args.seed, overwrite=args.overwrite)
    if args.json:
        print_json(session)
    print(f"wrote a synthetic capture session into {args.out} (truth: {args.concentration} g/l; see session.json)",
          file=sys.stderr)
    return 0


def run_place(args: argparse.Namespace) -> int:
    from scatterlab.capture.placement import fit_rigid, triangulate
    from scatterlab.errors import ScatterLabError
    from scatterlab.files import read_json
    from scatterlab.geometry.camera import from_opencv_px

    views_data, views = _views(args.views)
    model_data = read_json(args.model_points, "model points")
    try:
        markers = {name: [None if p is None else from_opencv_px(p) for p in pixels]  # OpenCV's pixels, as detected
                   for name, pixels in views_data["markers"].items()}
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise ScatterLabError(f"{args.views}: needs markers {{name: [[x, y] | null per view]}} ({exc})") from None
    for name, pixels in markers.items():
        if len(pixels) != len(views):
            raise ScatterLabError(f"{args.views}: marker {name!r} lists {len(pixels)} views, there are {len(views)}")
    pieces = model_data.get("pieces") if isinstance(model_data, dict) else None
    pieces = pieces if pieces is not None else {"object": model_data.get("markers") if isinstance(model_data, dict) else None}
    if not isinstance(pieces, dict) or not all(isinstance(p, dict) for p in pieces.values()):
        raise ScatterLabError(f"{args.model_points}: needs pieces {{name: {{marker: [X, Y, Z]}}}} or markers")
    triangulated = {name: triangulate(views, pixels, outlier_px=args.outlier_px) for name, pixels in markers.items()}
    world = {name: t.position for name, t in triangulated.items()}
    fits = {piece: fit_rigid({k: np.asarray(v, float) for k, v in points.items()}, world, with_scale=args.with_scale)
            for piece, points in pieces.items()}
    if args.mesh:
        if len(fits) != 1 or not args.mesh_out:
            raise ScatterLabError("--mesh moves one piece: give one piece and --mesh-out")
        _place_mesh(args.mesh, args.mesh_out, next(iter(fits.values())), args.overwrite)
    summary = {"pieces": {piece: fit.summary() for piece, fit in fits.items()},
               "markers": {name: {"position_m": t.position.tolist(), "rms_px": t.rms_px, "views_dropped": list(t.dropped)}
                           for name, t in triangulated.items()}}
    if args.json:
        print_json(summary)
    for piece, fit in fits.items():
        print(f"{piece}: {len(fit.residuals_m)} markers, RMS residual {1e3 * fit.rms_m:.2f} mm, scale {fit.scale:.4f}",
              file=sys.stderr)
    return 0


def _place_mesh(source: str, target: str, fit, overwrite: bool) -> None:
    from scatterlab.errors import ScatterLabError
    from scatterlab.files import check_writable, write_atomically
    from scatterlab.render.backend import mitsuba

    check_writable(target, overwrite=overwrite)
    mi = mitsuba()
    kind = Path(source).suffix.lower().lstrip(".")
    if kind not in ("ply", "obj") or not Path(source).is_file():
        raise ScatterLabError(f"--mesh must be an existing .ply or .obj file, got {source}")
    matrix = np.eye(4)
    matrix[:3, :3] = fit.scale * fit.rotation
    matrix[:3, 3] = fit.translation
    mesh = mi.load_dict({"type": kind, "filename": source, "to_world": mi.ScalarTransform4f(matrix)})
    write_atomically(target, lambda tmp: mesh.write_ply(str(tmp)), overwrite=overwrite)
