import sys, time, json
import numpy as np
from scatterlab.render.backend import choose_variant
from scatterlab.render.scenes.liquid_glass import LiquidGlassScene, liquid_mask, load_scene
from scatterlab.render.scenes.liquid_glass import mitsuba_scene as ms
import scatterlab.render.integrators as I
I.INTEGRATORS = I.INTEGRATORS + ("volpath_guided",)
ms.INTEGRATORS = I.INTEGRATORS
import mitsuba as mi, drjit as dr
exec(open("/tmp/exp/patch.py").read())
choose_variant()
W, H = int(sys.argv[1]), int(sys.argv[2]); secs = float(sys.argv[3]); liquid = sys.argv[4]
configs = json.loads(sys.argv[5])
desc = LiquidGlassScene().with_liquid_model(liquid)
mask = liquid_mask(desc, width=W, height=H)
def run(integ, props, seed0, seconds, spp=4):
    scene = load_scene(desc, width=W, height=H, integrator=integ, integrator_properties=props, pixel_filter="box")
    imgs = []; times = []; t0 = time.perf_counter(); k = 0
    while time.perf_counter() - t0 < seconds:
        t1 = time.perf_counter(); img = np.asarray(mi.render(scene, spp=spp, seed=seed0 + k)); imgs.append(img); k += 1; times.append(time.perf_counter() - t1)
    return np.array(imgs), times
ref = None
for name, integ, props in configs:
    imgs, times = run(integ, props, 1000, secs); t = sum(times)
    m = imgs.mean(0)
    # per-pass variance over the liquid -> variance of a pass; efficiency = 1/(var_pass * time_per_pass)
    var_pass = float(np.mean(imgs[:, mask].var(0, ddof=1)))
    tp = t / len(imgs) if not times else float(np.median(times))
    print(f"{name:28} passes {len(imgs):4} pass {tp:6.3f}s var/pass {var_pass:.4e} eff {1/(var_pass*tp):9.1f} mean {m[mask].mean(0)}", flush=True)
