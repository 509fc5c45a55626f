"""``scatterlab brdf``: measured BRDFs — inspect, plot and render MERL tables, make synthetic ones,
build a PCA basis from a database and reconstruct a table from sparse observations (paper II §3.B)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from scatterlab.cli._arguments import add_result_flags, integer, number, positive_int, print_json
from scatterlab.render.backend import VARIANTS
from scatterlab.render.merl import INTERPOLATIONS, RGB_READINGS, SAMPLING


def register(groups: argparse._SubParsersAction) -> None:
    from scatterlab.brdf.synthetic import PRESETS

    group = groups.add_parser("brdf", help="measured BRDFs: MERL tables, plots, renders, PCA reconstruction")
    commands = group.add_subparsers(dest="command", metavar="COMMAND", required=True, parser_class=type(group))

    info = commands.add_parser("info", help="albedo, reflectance, f_max and coverage of a MERL file",
                               description="Figures of a MERL .binary table in the file's own RGB (stored values "
                                           "times the format's scale factors): the albedo at normal incidence and "
                                           "the bihemispherical reflectance (Monte Carlo, with standard errors), "
                                           "f_max, ρ_avg and the unmeasured fraction.")
    info.add_argument("file", metavar="FILE.binary")
    info.add_argument("--samples", type=integer(1000, 10**8), default=400_000, metavar="N",
                      help="Monte Carlo samples per estimate (default 400000)")
    info.add_argument("--seed", type=integer(0), default=0, metavar="K")
    info.add_argument("--json", action="store_true", help="print JSON on stdout")
    info.set_defaults(run=run_info)

    plot = commands.add_parser("plot", help="polar lobes, the θh/θd slice and ρ(θi) of a MERL file")
    plot.add_argument("file", metavar="FILE.binary")
    plot.add_argument("--out", required=True, metavar="FILE.png")
    plot.add_argument("--overwrite", action="store_true", help="replace an existing file")
    plot.set_defaults(run=run_plot)

    render = commands.add_parser(
        "render", help="render a sphere of a MERL material, or a saved painting (progressive; Ctrl-C keeps what "
                       "is rendered)",
        description="Render a sphere with the merl BSDF — or, with --painting, a model painted on `scatterlab "
                    "paint`'s page, each face in its material — under an environment (constant or an EXR map) and "
                    "a point light. Writes FILE.png (sRGB) and FILE.exr (linear).")
    render.add_argument("file", metavar="FILE.binary", nargs="?", help="the material of the sphere")
    render.add_argument("--painting", metavar="FILE.json", help="a saved painting instead of a sphere (the camera "
                                                               "and light orbit the model; default environment: "
                                                               "the page's studio)")
    render.add_argument("--materials", nargs="+", metavar="DIR|FILE.binary|PRESET",
                        help="with --painting: tables for materials whose recorded source is not a file here")
    render.add_argument("--out", required=True, metavar="FILE.png|FILE.exr")
    render.add_argument("--environment", metavar="FILE.exr", help="environment map (default: a constant one)")
    render.add_argument("--environment-radiance", type=number(0, 1e6), default=None, metavar="L",
                        help="constant environment radiance, or the map's scale (default 0.3; 1 with --environment)")
    render.add_argument("--light-intensity", type=number(0, 1e9), default=20.0, metavar="I",
                        help="point light intensity in W/sr (default 20; 0 for none)")
    render.add_argument("--light-elevation", type=number(-90, 90), default=50.0, metavar="DEG")
    render.add_argument("--light-azimuth", type=number(-360, 360), default=-40.0, metavar="DEG")
    render.add_argument("--camera-elevation", type=number(-89, 89), default=15.0, metavar="DEG")
    render.add_argument("--camera-azimuth", type=number(-360, 360), default=0.0, metavar="DEG")
    render.add_argument("--sampling", choices=SAMPLING, default=SAMPLING[0],
                        help="tabulated: half-vector importance sampling (default); cosine: cosine-weighted")
    render.add_argument("--interpolation", choices=INTERPOLATIONS, default=INTERPOLATIONS[0])
    render.add_argument("--rgb", choices=RGB_READINGS, default=RGB_READINGS[0],
                        help="srgb: the file's RGB is linear sRGB (default); raw: render the stored values as they are")
    render.add_argument("--width", type=positive_int, default=320, metavar="W")
    render.add_argument("--height", type=positive_int, default=320, metavar="H")
    render.add_argument("--spp", type=positive_int, metavar="N", help="samples per pixel (default 256 unless "
                                                                      "--time-limit is given)")
    render.add_argument("--time-limit", type=number(0, 1e7, low_open=True), metavar="S", help="stop after about S seconds")
    render.add_argument("--spp-per-pass", type=positive_int, default=8, metavar="N", help="samples per progressive pass")
    render.add_argument("--seed", type=integer(0), default=0, metavar="K")
    render.add_argument("--variant", choices=VARIANTS, help="Mitsuba variant (default: CUDA if present)")
    add_result_flags(render, run_render, progress=True)

    synth = commands.add_parser("synth", help="write synthetic MERL tables (Lambert + GGX), no measured data needed",
                                description="Write MERL-format tables of analytic BRDFs into DIR: named presets, or a "
                                            "seeded family of N rough-to-glossy, dielectric- and metal-like members.")
    which = synth.add_mutually_exclusive_group(required=True)
    which.add_argument("--preset", choices=tuple(PRESETS) + ("all",), help="one preset, or all of them")
    which.add_argument("--family", type=integer(1, 1000), metavar="N", help="N seeded random members")
    synth.add_argument("--seed", type=integer(0), default=0, metavar="K", help="the family's seed (default 0)")
    synth.add_argument("--out", required=True, metavar="DIR")
    synth.add_argument("--overwrite", action="store_true", help="replace existing files")
    synth.add_argument("--json", action="store_true", help="print the written files as JSON")
    synth.set_defaults(run=run_synth)

    basis = commands.add_parser("basis", help="build a PCA basis from a folder of MERL files",
                                description="Map every table of DIR (*.binary) as Nielsen et al. 2015 do, and store "
                                            "the mean and the scaled principal components Q = VΣ as .npz (out of "
                                            "core: the tables are read one at a time).")
    basis.add_argument("folder", metavar="DIR")
    basis.add_argument("--out", required=True, metavar="basis.npz")
    basis.add_argument("--components", type=positive_int, metavar="K", help="keep the first K components (default all)")
    add_result_flags(basis, run_basis, progress=True)

    observe = commands.add_parser("observe", help="sample observations of a MERL file (to try reconstruct)",
                                  description="Write N observations {wi, wo, rgb} of a table at random measured "
                                              "bin centres, in the format reconstruct reads.")
    observe.add_argument("file", metavar="FILE.binary")
    observe.add_argument("--count", type=integer(1, 10**6), default=100, metavar="N", help="observations (default 100)")
    observe.add_argument("--noise", type=number(0, 1), default=0.0, metavar="S",
                         help="relative Gaussian noise on each value (default 0)")
    observe.add_argument("--seed", type=integer(0), default=0, metavar="K")
    observe.add_argument("--out", required=True, metavar="OBSERVATIONS.json")
    observe.add_argument("--overwrite", action="store_true", help="replace an existing file")
    observe.set_defaults(run=run_observe)

    rebuild = commands.add_parser("reconstruct", help="a full MERL table from sparse observations (Eq. 1)",
                                  description="Fit the basis' coefficients to the observations by Tikhonov-regularised "
                                              "least squares (paper II Eq. 1) — η given, or chosen per channel by "
                                              "generalised cross-validation — and write the reconstructed table.")
    rebuild.add_argument("basis", metavar="basis.npz")
    rebuild.add_argument("observations", metavar="OBSERVATIONS.json")
    rebuild.add_argument("--out", required=True, metavar="FILE.binary")
    rebuild.add_argument("--eta", type=number(0, 1e12), metavar="η", help="Tikhonov weight (default: by GCV)")
    rebuild.add_argument("--overwrite", action="store_true", help="replace an existing file")
    rebuild.add_argument("--json", action="store_true", help="print a JSON summary on stdout")
    rebuild.set_defaults(run=run_reconstruct)


def _rounded(values) -> list[float]:
    return [float(f"{v:.6g}") for v in values]


def run_info(args: argparse.Namespace) -> int:
    from scatterlab.brdf.analysis import bihemispherical_reflectance, directional_albedo, f_max, rho_average
    from scatterlab.brdf.merl import DIMS, read_merl

    table = read_merl(args.file)
    albedo = directional_albedo(table, 0.0, samples=args.samples, seed=args.seed)
    reflectance = bihemispherical_reflectance(table, samples=args.samples, seed=args.seed + 1)
    summary = {
        "file": str(args.file), "dims": list(DIMS), "rgb": "file (stored × scale factors)",
        "albedo_normal": _rounded(albedo.value), "albedo_normal_standard_error": _rounded(albedo.standard_error),
        "bihemispherical_reflectance": _rounded(reflectance.value),
        "bihemispherical_reflectance_standard_error": _rounded(reflectance.standard_error),
        "f_max": _rounded(f_max(table)), "rho_average": float(f"{rho_average(reflectance.value):.6g}"),
        "unmeasured_fraction": float(f"{table.unmeasured_fraction:.6g}"),
    }
    if args.json:
        print_json(summary)
        return 0
    fmt = lambda values, errors=None: "  ".join(  # noqa: E731
        f"{v:.4f}" + (f" ± {e:.4f}" if errors is not None else "") for v, e in zip(values, errors or values))
    print(f"{table.name}: MERL table {'×'.join(map(str, DIMS))}, {100 * table.unmeasured_fraction:.1f} % unmeasured")
    print(f"  albedo at normal incidence (R G B)  {fmt(summary['albedo_normal'], summary['albedo_normal_standard_error'])}")
    print(f"  bihemispherical reflectance         {fmt(summary['bihemispherical_reflectance'], summary['bihemispherical_reflectance_standard_error'])}")
    print(f"  f_max [1/sr]                        {fmt(summary['f_max'])}")
    print(f"  ρ_avg                               {summary['rho_average']:.4f}")
    return 0


def run_plot(args: argparse.Namespace) -> int:
    from scatterlab.brdf.merl import read_merl
    from scatterlab.brdf.plots import plot_table
    from scatterlab.files import check_writable

    check_writable(args.out, overwrite=args.overwrite)
    path = plot_table(read_merl(args.file), args.out, overwrite=args.overwrite)
    print(f"wrote {path}", file=sys.stderr)
    return 0


def run_render(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from scatterlab.brdf.merl import read_merl
    from scatterlab.errors import ScatterLabError
    from scatterlab.render.io import check_outputs
    from scatterlab.render.scenes.brdf_sphere import BRDFSphereScene, load_scene

    if (args.file is None) == (args.painting is None):
        raise ScatterLabError("give a MERL FILE.binary for a sphere, or --painting FILE.json, not both")
    check_outputs(args.out, overwrite=args.overwrite)
    if args.painting:
        return _render_painting(args)
    read_merl(args.file)  # a clear error for a bad file before Mitsuba starts
    from scatterlab.render.scenes.specs import EnvironmentSpec, OrbitLightSpec

    radiance = args.environment_radiance if args.environment_radiance is not None else (
        1.0 if args.environment else 0.3)
    environment = EnvironmentSpec(args.environment, scale=radiance) if args.environment else EnvironmentSpec(
        radiance=radiance)
    default = BRDFSphereScene()
    light = replace(default.light, elevation_deg=args.light_elevation, azimuth_deg=args.light_azimuth,
                    irradiance_w_per_m2=OrbitLightSpec.irradiance_of(args.light_intensity, default.light.distance))
    description = BRDFSphereScene(
        material_file=str(args.file), interpolation=args.interpolation, sampling=args.sampling, rgb=args.rgb,
        environment=environment, light=light,
        camera=replace(default.camera, elevation_deg=args.camera_elevation, azimuth_deg=args.camera_azimuth))
    from scatterlab.cli._rendering import render_and_report

    return render_and_report(load_scene(description, args.width, args.height, variant=args.variant), args,
                              {"file": str(args.file)})


def _render_painting(args: argparse.Namespace) -> int:
    from scatterlab.paint import painting as paintings
    from scatterlab.paint.environment import default_environment
    from scatterlab.paint.ground_truth import SceneFiles, PageView, scene_dict
    from scatterlab.paint.palette import painting_palette
    from scatterlab.render.plugins import load_error, register

    painting = paintings.load(args.painting)
    palette, sources = painting_palette(painting.materials, painting.sources, args.materials, progress=not args.quiet)
    view = PageView.orbit(painting.mesh, elevation_deg=args.camera_elevation, azimuth_deg=args.camera_azimuth,
                      light_elevation_deg=args.light_elevation, light_azimuth_deg=args.light_azimuth,
                      light_intensity=args.light_intensity, width=args.width, height=args.height)
    environment = args.environment or (args.environment_radiance if args.environment_radiance is not None
                                       else default_environment())
    mi = register(args.variant)
    files = SceneFiles()
    try:
        scene = mi.load_dict(scene_dict(painting, palette, view, environment, files, sources=sources))
    except RuntimeError as exc:
        raise load_error(exc) from None
    from scatterlab.cli._rendering import render_and_report

    return render_and_report(scene, args, {"painting": str(args.painting)})


def run_synth(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from scatterlab.brdf.merl import write_merl
    from scatterlab.brdf.synthetic import PRESETS, family
    from scatterlab.files import output_folder

    if args.family:
        members = family(args.family, seed=args.seed)
    else:
        members = list(PRESETS.items()) if args.preset == "all" else [(args.preset, PRESETS[args.preset])]
    names = [f"{name}.binary" for name, _ in members]
    folder = output_folder(args.out, names, args.overwrite)
    written = []
    for name, brdf in tqdm(members, desc="tabulating", unit="table", file=sys.stderr, disable=len(members) < 2):
        written.append(str(write_merl(brdf.table(name), folder / f"{name}.binary", overwrite=args.overwrite)))
    if args.json:
        print_json({"files": written})
    else:
        print(f"wrote {len(written)} table(s) into {folder}", file=sys.stderr)
    return 0


def _database(folder: str) -> list[Path]:
    from scatterlab.errors import ScatterLabError

    path = Path(folder)
    if not path.is_dir():
        raise ScatterLabError(f"{path} is not a folder of MERL .binary files")
    files = sorted(path.glob("*.binary"))
    if len(files) < 2:
        raise ScatterLabError(f"{path} holds {len(files)} .binary file(s); a basis needs at least two")
    return files


def run_basis(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from scatterlab.brdf.pca import build_basis
    from scatterlab.files import check_writable

    check_writable(args.out, overwrite=args.overwrite)
    files = _database(args.folder)
    with tqdm(total=None, desc="basis", unit="step", file=sys.stderr, disable=args.quiet) as bar:
        def progress(done: int, total: int) -> None:
            bar.total = total
            bar.n = done
            bar.refresh()

        basis = build_basis(files, components=args.components, progress=progress)
    path = basis.save(args.out, overwrite=args.overwrite)
    explained = basis.singular_values**2
    summary = {"basis": str(path), "tables": len(files), "components": basis.k, "bins": int(basis.bins.size),
               "singular_values": _rounded(basis.singular_values[:10])}
    if args.json:
        print_json(summary)
    else:
        print(f"wrote {path}: {basis.k} components over {basis.bins.size} bins from {len(files)} tables "
              f"(first component {100 * explained[0] / explained.sum():.1f} % of the kept variance)", file=sys.stderr)
    return 0


def run_observe(args: argparse.Namespace) -> int:
    import numpy as np

    from scatterlab.brdf.merl import read_merl
    from scatterlab.brdf.pca import Observations, observe, save_observations
    from scatterlab.files import check_writable

    check_writable(args.out, overwrite=args.overwrite)
    observations = observe(read_merl(args.file), args.count, seed=args.seed)
    if args.noise > 0:
        rng = np.random.default_rng(args.seed + 1)
        noisy = observations.rgb * np.maximum(1.0 + args.noise * rng.standard_normal(observations.rgb.shape), 0.0)
        observations = Observations(observations.wi, observations.wo, noisy)
    path = save_observations(observations, args.out, overwrite=args.overwrite)
    print(f"wrote {args.count} observations to {path}", file=sys.stderr)
    return 0


def run_reconstruct(args: argparse.Namespace) -> int:
    from scatterlab.brdf.merl import write_merl
    from scatterlab.brdf.pca import load_basis, load_observations, reconstruct
    from scatterlab.files import check_writable

    check_writable(args.out, overwrite=args.overwrite)
    basis = load_basis(args.basis)
    observations = load_observations(args.observations)
    result = reconstruct(basis, observations, eta=args.eta, name=Path(args.out).stem)
    path = write_merl(result.table, args.out, overwrite=args.overwrite)
    summary = {"file": str(path), "observations": result.used + result.outside, "used": result.used,
               "outside_basis": result.outside, "components": basis.k, "eta": _rounded(result.eta),
               "eta_chosen_by": "given" if args.eta is not None else "gcv",
               "residual_rms": _rounded(result.residual_rms), "relative_residual": _rounded(result.relative_residual)}
    if args.json:
        print_json(summary)
    else:
        print(f"wrote {path} from {result.used} observations ({result.outside} outside the basis); η = "
              f"{', '.join(f'{e:.3g}' for e in result.eta)} ({summary['eta_chosen_by']}); relative residual "
              f"{', '.join(f'{r:.3g}' for r in result.relative_residual)}", file=sys.stderr)
    return 0
