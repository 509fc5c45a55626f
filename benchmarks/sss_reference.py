"""The BSSRDF reference renderer: estimators at equal time, and each model against the volume truth.

Part 1 (``estimators``): each estimator renders a scene progressively for a few time budgets;
the MSE against a long ``probe`` reference (its own noise, from two independent halves,
subtracted) shows how fast each converges. A biased estimator stops improving at its bias.

Part 2 (``models``): the same objects rendered as homogeneous media inside a smooth dielectric
with ``volpath_mnee`` (the physical ground truth) and with each diffusion model (``probe``
estimator, many samples). RMSE over the object's pixels, of images clipped to [0, 1] like the
thesis' figures (a sub-pixel glint of the sun must not dominate); ``truth_noise`` is the RMSE the
truth's own noise contributes (from its two halves), which every model's RMSE includes.

    python benchmarks/sss_reference.py            # ≈ 25 min on 2 cores
    python benchmarks/sss_reference.py --quick    # ≈ 3 min
    python benchmarks/sss_reference.py --json     # JSON lines on stdout, tables on stderr
    python benchmarks/sss_reference.py --part figure --figure benchmarks/sss_models.png   # ≈ 2 min
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import replace

import numpy as np

from scatterlab.bssrdf.models import MODEL_LABELS, MODELS as MODEL_REGISTRY
from scatterlab.render.backend import choose_variant
from scatterlab.render.progressive import ProgressiveRenderer
from scatterlab.render.scenes.specs import OrbitLightSpec
from scatterlab.render.scenes.translucent import load_scene, preset

ESTIMATORS = ("probe", "camera", "thesis")
MODELS = tuple(MODEL_REGISTRY)
#: (label, scene preset, changes): a 0.5 m slab (semi-infinite: where the diffusion models were
#: derived) of white grapefruit juice and of skin1 (low albedo), the thesis tech report's white-grapefruit
#: bunny lit from the side at two sizes and from the front, a potato torus at two sizes (at 1 cm its tube is
#: a thin feature), and other materials lit from the side.
SIDE = {"light": OrbitLightSpec(elevation_deg=20.0, azimuth_deg=100.0)}
MODEL_CASES = (
    ("slab", "slab", {"light": OrbitLightSpec(elevation_deg=60.0)}),
    ("slab, skin1", "slab", {"light": OrbitLightSpec(elevation_deg=60.0), "material": "skin1"}),
    ("bunny side", "bunny", SIDE),
    ("bunny 2 cm", "bunny", {**SIDE, "size_m": 0.02}),
    ("bunny front", "bunny", {"light": OrbitLightSpec(elevation_deg=30.0, azimuth_deg=30.0)}),
    ("torus", "torus", SIDE),
    ("torus 1 cm", "torus", {**SIDE, "size_m": 0.01}),  # the thin feature: its tube is ≈ 2 mean free paths
    ("ketchup", "ketchup", SIDE),
    ("skin", "skin", SIDE),
    ("marble 1 cm", "marble", {**SIDE, "size_m": 0.01}),
)


def _halves(description, args, seconds: float, **options) -> tuple[np.ndarray, np.ndarray, int]:
    """Two independent progressive renders of ``seconds`` / 2 each."""
    images, spp = [], 0
    for seed in (1_000_000, 2_000_000):
        scene = load_scene(description, width=args.width, height=args.height, **options)
        result = ProgressiveRenderer(scene, spp_per_pass=4, seed=seed).run(time_limit_s=seconds / 2, progress=False)
        images.append(result.image)
        spp += result.spp
    return images[0], images[1], spp


def estimators(args) -> list[dict]:
    records = []
    budgets = (1.0, 4.0) if args.quick else (1.0, 4.0, 16.0)
    for name in ("marble", "torus"):
        description = preset(name)
        first, second, spp = _halves(description, args, args.reference_seconds, estimator="probe")
        reference, noise = (first + second) / 2, float(np.mean((first - second) ** 2) / 4)
        records.append({"part": "estimators", "scene": name, "estimator": "reference (probe)", "spp": spp,
                        "noise_mse": noise})
        for estimator in ESTIMATORS:
            scene = load_scene(description, width=args.width, height=args.height, estimator=estimator)
            renderer = ProgressiveRenderer(scene, spp_per_pass=4, seed=0)
            renderer.render_pass()  # compile outside the budget
            renderer.reset()
            start = time.perf_counter()
            for budget in budgets:
                while time.perf_counter() - start < budget:
                    image = renderer.render_pass()
                mse = max(float(np.mean((image - reference) ** 2)) - noise, 0.0)
                records.append({"part": "estimators", "scene": name, "estimator": estimator, "seconds": budget,
                                "spp": renderer.spp, "mse": mse, "rmse": mse**0.5,
                                "samples_per_s": args.width * args.height * renderer.spp / (time.perf_counter() - start)})
    return records


def _display_rmse(image: np.ndarray, truth: np.ndarray, mask: np.ndarray) -> float:
    return float(np.sqrt(np.mean((np.clip(image[mask], 0, 1) - np.clip(truth[mask], 0, 1)) ** 2)))


def models(args, cases=None) -> tuple[list[dict], dict]:
    """Records per case, and the images (truth and each model) of the last case."""
    records, images = [], {}
    for label, name, changes in cases or (MODEL_CASES[:2] if args.quick else MODEL_CASES):
        description = preset(name, floor=False, **changes)
        tick = time.perf_counter()
        first, second, spp = _halves(description, args, args.volume_seconds, method="volume")
        truth = (first + second) / 2
        images = {"volume": truth}
        mask = truth.max(axis=-1) > 1e-4
        noise = float(np.sqrt(np.mean((np.clip(first[mask], 0, 1) - np.clip(second[mask], 0, 1)) ** 2) / 4))
        record = {"part": "models", "scene": label, "material": description.material, "size_m": description.size_m,
                  "volume_spp": spp, "volume_seconds": time.perf_counter() - tick, "truth_noise": noise}
        level = float(np.mean(np.clip(truth[mask], 0, 1)))
        for model in MODELS:
            if model == "tabulated":  # its table nodes are walked (and cached) once, outside the budget
                load_scene(replace(description, model=model), width=8, height=8)
            one, two, model_spp = _halves(replace(description, model=model), args, args.model_seconds,
                                          estimator="probe", area_lights=True)
            images[model] = (one + two) / 2
            record[model] = rmse = _display_rmse(images[model], truth, mask)
            record[f"{model}_spp"] = model_spp
            record[f"{model}_samples_per_s"] = model_spp * args.width * args.height / args.model_seconds
            # the model's own error: the truth's noise taken out in quadrature, relative to the object's level
            record[f"{model}_relative"] = max(rmse**2 - noise**2, 0.0) ** 0.5 / level
            record[f"{model}_mean_ratio"] = float(np.mean(np.clip(images[model][mask], 0, 1))) / level
        records.append(record)
    return records, images


def save_figure(images: dict, path: str) -> None:
    """The truth and each model (top), and |model − truth| on the display scale (bottom)."""
    from scatterlab.plotting import pyplot, save_figure as save
    from scatterlab.render.io import to_srgb8

    plt = pyplot()
    figure, axes = plt.subplots(2, 1 + len(MODELS), figsize=(2.4 * (1 + len(MODELS)), 4.2))
    truth = np.clip(images["volume"], 0, 1)
    mask = truth.max(axis=-1) > 1e-4
    axes[1, 0].text(0.5, 0.5, "RMSE over the object,\nimages clipped to [0, 1]", ha="center", va="center", fontsize=8)
    for column, name in enumerate(("volume", *MODELS)):
        axes[0, column].imshow(to_srgb8(images[name]))
        axes[0, column].set_title("volume (truth)" if name == "volume" else MODEL_LABELS[name], fontsize=8)
        if name != "volume":
            error = np.abs(np.clip(images[name], 0, 1) - truth).mean(axis=-1)
            axes[1, column].imshow(error, cmap="magma", vmin=0, vmax=0.3)
            axes[1, column].set_title(f"|error|, RMSE {_display_rmse(images[name], truth, mask):.3f}", fontsize=8)
    for axis in axes.ravel():
        axis.set_axis_off()
    figure.suptitle("white-grapefruit bunny, 5 cm, side light: BSSRDF models against volume rendering", fontsize=9)
    save(figure, path, overwrite=True)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="smaller images, fewer cases and shorter budgets")
    parser.add_argument("--json", action="store_true", help="JSON lines on stdout")
    parser.add_argument("--part", choices=("estimators", "models", "both", "figure"), default="both")
    parser.add_argument("--figure", metavar="FILE.png", help="with --part figure: the models-vs-volume figure")
    args = parser.parse_args()
    args.width, args.height = (96, 72) if args.quick else (128, 96)
    args.reference_seconds = 20.0 if args.quick else 80.0
    args.volume_seconds = 30.0 if args.quick else 90.0
    args.model_seconds = 4.0 if args.quick else 10.0
    variant = choose_variant()
    records = []
    if args.part in ("estimators", "both"):
        records += estimators(args)
    if args.part in ("models", "both"):
        records += models(args)[0]
    if args.part == "figure":
        case_records, images = models(args, cases=[case for case in MODEL_CASES if case[0] == "bunny side"])
        records += case_records
        save_figure(images, args.figure or "benchmarks/sss_models.png")
    _report(records, variant, args)
    return 0


def _report(records: list[dict], variant: str, args) -> None:
    print(f"variant {variant}, {args.width}×{args.height}", file=sys.stderr)
    for r in records:
        if r["part"] == "estimators" and "seconds" in r:
            print(f"  {r['scene']:7s} {r['estimator']:7s} {r['seconds']:5.0f} s  {r['spp']:6d} spp  "
                  f"RMSE {r['rmse']:.4f}  {r['samples_per_s'] / 1e6:.2f} M samples/s", file=sys.stderr)
        elif r["part"] == "models":
            errors = "  ".join(f"{m} {r[m]:.4f} ({r[f'{m}_relative']:.1%}, ×{r[f'{m}_mean_ratio']:.2f})" for m in MODELS)
            print(f"  {r['scene']:11s} {r['material']:24s} {r['size_m']:.2f} m  {errors}  "
                  f"(truth noise {r['truth_noise']:.4f}, {r['volume_spp']} spp)", file=sys.stderr)
    if args.json:
        for r in records:
            print(json.dumps({"variant": variant, **r}))


if __name__ == "__main__":
    sys.exit(main())
