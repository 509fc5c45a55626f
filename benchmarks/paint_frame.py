"""Paper V's frame budget (11 ms on a Vive) for the paint page: ms per frame of the WebGL2 renderer
driven headless, with K measured materials painted over a ~100 k-triangle mesh at 1280×720.

Starts ``scatterlab paint`` on a UV sphere of about 100 k triangles, paints the vertices (or, with
``--labels texture``, a 1024² label texture on a latitude–longitude globe) with K materials in stripes, opens the page in Chromium (Playwright), renders ``--frames`` frames back to
back (a one-pixel read-back after each waits for it) and prints JSON lines and a summary: median and
90th percentile of the wall time, the median of the WebGL timer query where one is offered, and the
page's brush: ms per dab (radius 0.05, 40 dabs along the equator) over its sites.
Here Chromium draws with SwiftShader (software WebGL on the CPU), so the figure is the CPU's, not a
GPU's; on a machine with a GPU, pass ``--gpu`` to let Chromium use it.

    python benchmarks/paint_frame.py [--materials 1 4 8] [--frames 30] [--width 1280 --height 720]
                                     [--labels vertices|texture] [--gpu]
"""

from __future__ import annotations

import argparse
import json
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

import numpy as np

PRESETS = ("white-lambert", "red-plastic", "blue-satin", "rough-gold", "polished-steel")


def _port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _serve(folder: Path, mesh: Path, materials: list[str], labels: str):
    port = _port()
    proc = subprocess.Popen([sys.executable, "-m", "scatterlab", "paint", "--port", str(port), "--mesh", str(mesh),
                             "--materials", *materials, "--save-dir", str(folder), "--labels", labels,
                             "--texture-size", "1024"], stderr=subprocess.DEVNULL)
    url = f"http://127.0.0.1:{port}/"
    for _ in range(600):
        try:
            urllib.request.urlopen(url + "api/state", timeout=2)
            return proc, url
        except OSError:
            time.sleep(0.5)
    raise RuntimeError("the paint server did not start")


def main() -> None:
    import trimesh
    from playwright.sync_api import sync_playwright

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--materials", type=int, nargs="+", default=[1, 4, 8])
    parser.add_argument("--frames", type=int, default=30)
    parser.add_argument("--width", type=int, default=1280)
    parser.add_argument("--height", type=int, default=720)
    parser.add_argument("--labels", choices=("vertices", "texture"), default="vertices",
                        help="paint per vertex (a UV sphere), or in a 1024² label texture (a globe with UVs)")
    parser.add_argument("--gpu", action="store_true", help="let Chromium use the GPU instead of SwiftShader")
    args = parser.parse_args()
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    flags = ["--no-sandbox", "--disable-background-networking", "--disable-component-update", "--no-first-run",
             "--disable-sync"] + (["--enable-gpu", "--ignore-gpu-blocklist", "--use-angle=vulkan"] if args.gpu else
                                  ["--use-angle=swiftshader", "--enable-unsafe-swiftshader"])
    with tempfile.TemporaryDirectory() as folder:
        if args.labels == "texture":
            from scatterlab.geometry.solids import globe

            solid = globe(316)  # 2 · 316 · 158 ≈ 100 k triangles
            mesh = trimesh.Trimesh(solid.vertices, solid.faces, vertex_normals=solid.normals, process=False)
            mesh.visual = trimesh.visual.TextureVisuals(uv=solid.uv)
        else:
            mesh = trimesh.creation.uv_sphere(radius=0.5, count=[158, 158])  # about 4 · 158² = 100 k triangles
        mesh_file = Path(folder) / "sphere.ply"
        mesh_file.write_bytes(mesh.export(file_type="ply"))
        rows = []
        for count in args.materials:
            names = list(PRESETS[:count])
            if count > len(PRESETS):  # the presets and a seeded synthetic family for the rest
                subprocess.run([sys.executable, "-m", "scatterlab", "brdf", "synth", "--family", str(count - len(PRESETS)),
                                "--out", str(Path(folder) / "family"), "--overwrite"], check=True, stderr=subprocess.DEVNULL)
                names = list(PRESETS) + [str(Path(folder) / "family")]
            proc, url = _serve(Path(folder), mesh_file, names, args.labels)
            try:
                with sync_playwright() as p:
                    browser = p.chromium.launch(executable_path=chromium, args=flags)
                    page = browser.new_page(viewport={"width": args.width + 270, "height": args.height})
                    page.goto(url)
                    page.evaluate("window.scatterlab.ready")
                    faces = page.evaluate("window.scatterlab.state.info.mesh.face_count")
                    sites = page.evaluate("window.scatterlab.state.labels.length")
                    page.evaluate("""(k) => { const s = window.scatterlab.state, p = s.sites;
                        for (let i = 0; i < s.labels.length; i++) s.labels[i] = Math.floor((p[3 * i + 2] + 0.5) * 8 * k) % k;
                        window.scatterlab.labelsChanged(); }""", count)
                    size = page.evaluate("[document.getElementById('canvas').width, document.getElementById('canvas').height]")
                    page.evaluate("window.scatterlab.frameTimes(3)")  # warm-up: compile, upload
                    measured = page.evaluate(f"window.scatterlab.frameTimes({args.frames})")
                    times, gpu = np.array(measured["wall"]), np.array(measured["gpu"])
                    dabs = np.array(page.evaluate("""() => { const s = window.scatterlab, t = [];
                        for (let k = 0; k < 40; k++) { const t0 = performance.now();  // the page's brush, along the equator
                          s.paintSphere({ x: 0.5 * Math.cos(k / 7), y: 0.5 * Math.sin(k / 7), z: 0.5 }, 0.05, k % 2);
                          t.push(performance.now() - t0); }
                        return t; }"""))
                    renderer = page.evaluate("""() => { const gl = document.getElementById('canvas').getContext('webgl2');
                        const ext = gl.getExtension('WEBGL_debug_renderer_info');
                        return ext ? gl.getParameter(ext.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER); }""")
                    browser.close()
            finally:
                proc.send_signal(signal.SIGINT)
                proc.wait(timeout=30)
            row = {"benchmark": "paint_frame", "labels": args.labels, "materials": count, "faces": faces, "width": size[0], "height": size[1],
                   "frames": args.frames, "median_ms": float(np.median(times)), "p90_ms": float(np.percentile(times, 90)),
                   "gpu_median_ms": float(np.median(gpu)) if len(gpu) else None, "renderer": renderer,
                   "sites": sites, "dab_median_ms": float(np.median(dabs)), "dab_p90_ms": float(np.percentile(dabs, 90))}
            rows.append(row)
            print(json.dumps(row), flush=True)
    print(f"\n{'materials':>9} {'faces':>7} {'size':>10} {'median ms':>10} {'p90 ms':>8} {'timer ms':>9} "
          f"{'sites':>8} {'dab ms':>7}  renderer", file=sys.stderr)
    for r in rows:
        timer = f"{r['gpu_median_ms']:9.1f}" if r["gpu_median_ms"] is not None else " " * 9
        print(f"{r['materials']:9d} {r['faces']:7d} {r['width']:>4}×{r['height']:<5} {r['median_ms']:10.1f} "
              f"{r['p90_ms']:8.1f} {timer} {r['sites']:8d} {r['dab_median_ms']:7.2f}  {r['renderer']}", file=sys.stderr)


if __name__ == "__main__":
    main()
