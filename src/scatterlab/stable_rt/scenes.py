"""Procedural test scenes for stable ray tracing, with their camera paths."""

from __future__ import annotations

import inspect
import os
import tempfile
from dataclasses import dataclass, field

import numpy as np

from scatterlab.geometry.camera import PinholeCamera
from scatterlab.stable_rt.blinn_phong import Glossy, Materials
from scatterlab.stable_rt.shading import Light


@dataclass(frozen=True)
class Sequence:
    """A scene, its light, one camera per frame, per frame the transforms of the ``movable``
    shapes (object-to-world 4 × 4 matrices by shape name) and the light, and the shapes' materials."""

    scene: object
    light: Light
    cameras: list[PinholeCamera]
    movable: tuple[str, ...] = ()
    transforms: list[dict] = field(default_factory=list)
    lights: list[Light] = field(default_factory=list)
    materials: Materials = field(default_factory=Materials)

    def transforms_at(self, frame: int) -> dict:
        return self.transforms[frame] if self.transforms else {}

    def light_at(self, frame: int) -> Light:
        return self.lights[frame] if self.lights else self.light


def _hair_curves(rng: np.random.Generator, curves: int, segments: int, radius_m: float) -> str:
    """Random-walk polylines inside a ball of radius 1 m centred 1.2 m above the floor (Mitsuba's
    linearcurve text format: one ``x y z radius`` control point per line, curves separated by blank lines)."""
    lines = []
    for _ in range(curves):
        p = rng.normal(size=3)
        p *= rng.uniform(0.3, 1.0) / np.linalg.norm(p)
        d = rng.normal(size=3)
        for _ in range(segments):
            lines.append(f"{p[0]:.6f} {p[1]:.6f} {p[2] + 1.2:.6f} {radius_m:.6f}")
            d = d / np.linalg.norm(d) + 0.5 * rng.normal(size=3)
            p = p + 0.08 * d / np.linalg.norm(d)
            p *= min(1.0, 1.1 / np.linalg.norm(p))
        lines.append("")
    return "\n".join(lines)


def hairball(*, frames: int = 10, width: int = 96, height: int = 72, curves: int = 400, seed: int = 0,
             turn_rad_per_frame: float = 0.005, strand_radius_m: float = 0.006) -> Sequence:
    """A ball of thin curved tubes on a floor, the camera orbiting it (paper IV's hairball).

    The default orbit, 0.005 rad per frame, is 17° per second in the paper's 60 fps video (0.7
    pixel per frame at 96 × 72): a camera four times faster outruns temporal integration, and
    at 192 × 144 makes stable ray tracing flicker more than fixed supersampling
    (docs/notes/stable-ray-tracing.md)."""
    from scatterlab.render.backend import mitsuba

    mi = mitsuba()
    fd, path = tempfile.mkstemp(suffix=".txt")
    try:
        with os.fdopen(fd, "w") as handle:
            handle.write(_hair_curves(np.random.default_rng(seed), curves, 10, strand_radius_m))
        scene = mi.load_dict({"type": "scene", "floor": {"type": "rectangle", "to_world": mi.ScalarTransform4f().scale(4)},
                              "hair": {"type": "linearcurve", "filename": path}})
    finally:
        os.unlink(path)
    cameras = [PinholeCamera.look_at((4 * np.cos(turn_rad_per_frame * k), -4 * np.sin(turn_rad_per_frame * k), 2.0),
                             (0.0, 0.0, 1.1), 40.0, width, height) for k in range(frames)]
    return Sequence(scene, Light((2.0, -2.0, 4.0), 40.0), cameras)


def _translation_scale(offset, scale: float) -> np.ndarray:
    m = np.eye(4) * scale
    m[3, 3] = 1.0
    m[:3, 3] = offset
    return m


def glossy(*, frames: int = 10, width: int = 96, height: int = 72, step_m: float = 0.03) -> Sequence:
    """A shiny sphere rolling past a static one on a floor; the camera holds still, then pans."""
    from scatterlab.render.backend import mitsuba

    mi = mitsuba()
    start = np.array([-0.6, 0.0, 0.45])
    scene = mi.load_dict({
        "type": "scene", "floor": {"type": "rectangle", "to_world": mi.ScalarTransform4f().scale(4)},
        "mover": {"type": "sphere", "to_world": mi.ScalarTransform4f(_translation_scale(start, 0.45).tolist())},
        "still": {"type": "sphere", "center": [0.5, 0.8, 0.3], "radius": 0.3},
    })
    transforms = [{"mover": _translation_scale(start + [step_m * k, 0.0, 0.0], 0.45)} for k in range(frames)]
    cameras = [PinholeCamera.look_at((0.2 * max(0, k - frames // 2) * 0.05, -3.5, 1.6), (0.0, 0.3, 0.4), 40.0, width, height)
               for k in range(frames)]
    return Sequence(scene, Light((1.5, -1.5, 3.0), 25.0), cameras, ("mover",), transforms)


def _text_texture(text: str, size: tuple[int, int] = (512, 256)):
    """A function world point → diffuse multiplier: dark text printed on a 2 m × 1 m patch at the origin."""
    from PIL import Image, ImageDraw, ImageFont

    image = Image.new("L", size, 255)
    draw = ImageDraw.Draw(image)
    try:
        font = ImageFont.load_default(size=size[1] // 5)
    except TypeError:  # Pillow < 10.1
        font = ImageFont.load_default()
    for row, line in enumerate(text.split("\n")):
        draw.text((12, 12 + row * size[1] // 4), line, fill=20, font=font)
    pixels = np.asarray(image, dtype=np.float64) / 255.0

    def lookup(points: np.ndarray) -> np.ndarray:
        u = (points[:, 0] + 1.0) / 2.0  # x ∈ [−1, 1] → u
        v = (0.5 - points[:, 1]) / 1.0  # y ∈ [−0.5, 0.5] → v (top row at +y)
        inside = (u >= 0) & (u < 1) & (v >= 0) & (v < 1) & (np.abs(points[:, 2]) < 1e-3)
        px = np.clip((u * size[0]).astype(int), 0, size[0] - 1)
        py = np.clip((v * size[1]).astype(int), 0, size[1] - 1)
        return np.where(inside, 0.15 + 0.85 * pixels[py, px], 1.0)

    return lookup


def text(*, frames: int = 10, width: int = 96, height: int = 72) -> Sequence:
    """A plane with printed text (Pillow) seen at a grazing angle by a sliding camera: fine
    high-contrast detail, where aliasing and blur show first."""
    from scatterlab.render.backend import mitsuba

    mi = mitsuba()
    scene = mi.load_dict({"type": "scene", "floor": {"type": "rectangle", "to_world": mi.ScalarTransform4f().scale(4)}})
    material = Glossy(diffuse=0.8, specular=0.1, exponent=20.0,
                      texture=_text_texture("ScatterLab\nstable ray tracing\n0123456789"))
    cameras = [PinholeCamera.look_at((-0.3 + 0.015 * k, -1.6, 0.5), (0.0 + 0.015 * k, 0.0, 0.0), 35.0, width, height)
               for k in range(frames)]
    return Sequence(scene, Light((0.0, -0.5, 2.0), 8.0), cameras, materials=Materials(material))


def _tiles(size_m: float, dark: tuple[float, float, float]) -> object:
    """A function world point → RGB multiplier: square floor tiles of side ``size_m``, alternately 1 and ``dark``."""
    dark = np.asarray(dark, np.float64)

    def lookup(points: np.ndarray) -> np.ndarray:
        parity = (np.floor(points[:, 0] / size_m) + np.floor(points[:, 1] / size_m)) % 2
        return np.where(parity[:, None] > 0, dark[None], 1.0)

    return lookup


#: The atrium's materials (paper IV Fig. 9's Sponza in miniature): tiled floor, sandstone and terracotta
#: columns, an ochre back wall (diffuse, so it bounces coloured light), a glossy blue plinth.
SANDSTONE, TERRACOTTA = Glossy((0.75, 0.68, 0.55), 0.05, 10.0), Glossy((0.7, 0.3, 0.18), 0.05, 10.0)


def atrium(*, frames: int = 10, width: int = 96, height: int = 72, columns: int = 8,
           light_rad_per_frame: float = 0.1) -> Sequence:
    """A courtyard ringed by columns, an ochre wall behind them, with a light circling it; the camera walks in.

    Every shape has its own material (:data:`SANDSTONE`, :data:`TERRACOTTA`, tiled floor, glossy
    plinth), so one-bounce indirect light carries colour (``stable figure9``). The light turns
    ``light_rad_per_frame`` about the centre at 1.2 m radius (0.1: a turn in a second at 60 fps)."""
    from scatterlab.render.backend import mitsuba

    mi = mitsuba()
    shapes = {"floor": {"type": "rectangle", "to_world": mi.ScalarTransform4f().scale(6)},
              "wall": {"type": "rectangle", "to_world": mi.ScalarTransform4f().translate([0, 3.0, 1.5])
                       .rotate([1, 0, 0], 90).scale([6, 1.5, 1])}}
    for k in range(columns):
        angle = 2 * np.pi * k / columns
        shapes[f"column{k}"] = {"type": "cylinder", "radius": 0.12, "p0": [2.0 * np.cos(angle), 2.0 * np.sin(angle), 0.0],
                                "p1": [2.0 * np.cos(angle), 2.0 * np.sin(angle), 2.5]}
    shapes["plinth"] = {"type": "cube", "to_world": mi.ScalarTransform4f().translate([0, 0, 0.3]).scale(0.3)}
    scene = mi.load_dict({"type": "scene", **shapes})
    materials = Materials(Glossy(0.5, 0.1, 20.0), {
        "floor": Glossy((0.7, 0.7, 0.68), 0.15, 30.0, texture=_tiles(0.5, (0.45, 0.4, 0.35))),
        "wall": Glossy((0.8, 0.6, 0.3), 0.0, 1.0),
        "plinth": Glossy((0.15, 0.25, 0.6), 0.5, 80.0),
        **{f"column{k}": TERRACOTTA if k % 2 else SANDSTONE for k in range(columns)}})
    lights = [Light((1.2 * np.cos(light_rad_per_frame * k), 1.2 * np.sin(light_rad_per_frame * k), 2.2), 30.0)
              for k in range(frames)]
    cameras = [PinholeCamera.look_at((0.0, -4.5 + 0.04 * k, 1.4), (0.0, 0.0, 0.8), 55.0, width, height) for k in range(frames)]
    return Sequence(scene, lights[0], cameras, lights=lights, materials=materials)


def sequence(name: str, *, frames: int, width: int, height: int, seed: int = 0) -> Sequence:
    """The scene builder ``name`` (:data:`~scatterlab.stable_rt.names.SCENES`) at this size; ``seed`` goes to
    the builders that draw random geometry (the hairball) and is ignored by the others."""
    from scatterlab.errors import ScatterLabError
    from scatterlab.stable_rt.names import SCENES

    if name not in SCENES:
        raise ScatterLabError(f"unknown scene {name!r}; choose from {', '.join(SCENES)}")
    builder = globals()[name]
    seeded = {"seed": seed} if "seed" in inspect.signature(builder).parameters else {}
    return builder(frames=frames, width=width, height=height, **seeded)
