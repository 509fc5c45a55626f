"""Sweeps on the executor layer: task keys, the result store, history-free workers, serial vs Ray
bit for bit, a worker killed mid-sweep, Ctrl-C and resume, and bad input."""

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from scatterlab import ScatterLabError
from scatterlab.distributed import ResultStore, SerialExecutor, make_executor, sweep_tasks
from scatterlab.distributed.store import MANIFEST
from scatterlab.distributed.sweep import run_sweep
from scatterlab.distributed.worker import SceneWorker
from scatterlab.render.scenes.liquid_glass import LiquidGlassScene

#: One worker runs these: Ray clusters of their own, started side by side on two cores, would compete.
pytestmark = pytest.mark.xdist_group("ray")
AXES = [("concentration_g_per_l", "concentration", [0.2, 1.0, 2.0]), ("storage_days", "storage-days", [4.0, 27.0])]


def tiny_tasks(spp: int = 4, axes=AXES):
    return sweep_tasks(LiquidGlassScene(), axes, width=32, height=24, spp=spp)


def test_task_keys_name_the_image_not_the_labels():
    tasks = tiny_tasks()
    assert len(tasks) == 6 and len({t.key for t in tasks}) == 6
    assert [t.parameters for t in tasks[:2]] == [{"concentration": 0.2, "storage-days": 4.0},
                                                 {"concentration": 1.0, "storage-days": 4.0}]  # first axis fastest
    relabelled = type(tasks[0])(**{**tasks[0].to_json(), "parameters": {"x": 1.0}})
    assert relabelled.key == tasks[0].key
    assert tiny_tasks(spp=8)[0].key != tasks[0].key
    with pytest.raises(ScatterLabError, match="outside|must be"):
        sweep_tasks(LiquidGlassScene(), [("concentration_g_per_l", "concentration", [-1.0])], width=8, height=8, spp=1)


def test_an_image_does_not_depend_on_what_the_worker_rendered_before():
    tasks = tiny_tasks()[:3]
    forward = [SceneWorker().run(t)["image"] for t in tasks]  # a fresh worker per task
    worker = SceneWorker()
    backward = [worker.run(t)["image"] for t in reversed(tasks)][::-1]
    assert worker.scenes_loaded == 1
    assert all(np.array_equal(a, b) for a, b in zip(forward, backward))
    assert not np.array_equal(forward[0], forward[1])


def test_serial_sweep_stores_resumes_and_re_renders_only_what_is_invalid(tmp_path):
    tasks = tiny_tasks()
    store = ResultStore(tmp_path / "store")
    first = run_sweep(tasks, store, SerialExecutor(), progress=False)
    assert (first["rendered"], first["skipped"], first["failed"], first["interrupted"]) == (6, 0, 0, False)
    assert (tmp_path / "store" / "sheet.png").is_file() and (tmp_path / "store" / "summary.json").is_file()
    lines = (tmp_path / "store" / MANIFEST).read_text().splitlines()
    assert len(lines) == 6 and all(json.loads(line)["spp"] == 4 for line in lines)

    again = run_sweep(tasks, ResultStore(tmp_path / "store"), SerialExecutor(), progress=False)
    assert (again["rendered"], again["skipped"]) == (0, 6)

    entry = json.loads(lines[2])
    (tmp_path / "store" / entry["exr"]).write_bytes(b"corrupt")  # a damaged file is not a result
    with open(tmp_path / "store" / MANIFEST, "a") as f:
        f.write('{"key": "torn')  # a line cut short by a crash
    repaired = run_sweep(tasks, ResultStore(tmp_path / "store"), SerialExecutor(), progress=False)
    assert (repaired["rendered"], repaired["skipped"]) == (1, 5)
    assert not [p for p in (tmp_path / "store" / "renders").iterdir() if p.name.startswith(".")]


def test_a_store_never_takes_over_a_folder_of_other_files(tmp_path):
    (tmp_path / "photos").mkdir()
    (tmp_path / "photos" / "mine.jpg").write_bytes(b"x")
    with pytest.raises(ScatterLabError, match="not a result store"):
        ResultStore(tmp_path / "photos")
    (tmp_path / "file").write_text("x")
    with pytest.raises(ScatterLabError, match="not a folder"):
        ResultStore(tmp_path / "file")


def test_executor_choices_are_checked():
    with pytest.raises(ScatterLabError, match="need --executor ray"):
        make_executor("serial", workers=2)
    with pytest.raises(ScatterLabError, match="unknown executor"):
        make_executor("dask")
    with pytest.raises(ScatterLabError, match="≥ 2"):  # a one-thread Dr.Jit pool hangs loading an envmap
        make_executor("serial", threads=1)


def test_the_cli_rejects_bad_sweeps_with_one_line(cli, tmp_path):
    for args in (["--vary", "concentration=-3"], ["--vary", "colour=1,2"], ["--vary", "concentration=1", "--workers", "2",
                                                                             "--executor", "serial"]):
        code, _, err = cli("sweep", "render", *args, "--out", str(tmp_path / "s"), "--spp", "1")
        assert code == 2 and err.strip().count("\n") == 0, err


def test_ray_is_imported_only_when_a_ray_executor_is_made():
    code = ("import sys; from scatterlab.cli import build_parser; build_parser();"
            "import scatterlab.distributed, scatterlab.fit.liquid_glass; print('ray' in sys.modules)")
    probe = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert probe.returncode == 0, probe.stderr
    assert probe.stdout.strip() == "False"


@pytest.mark.slow
def test_ray_sweep_equals_the_serial_one_bit_for_bit_and_survives_a_killed_worker(tmp_path):
    import ray

    tasks = tiny_tasks(spp=16) + tiny_tasks(spp=16, axes=[("concentration_g_per_l", "concentration", [0.5, 1.5])])
    serial = run_sweep(tasks, ResultStore(tmp_path / "serial"), SerialExecutor(), progress=False)
    executor = make_executor("ray", workers=2)
    try:
        pids = [ray.get(actor.identity.remote())["pid"] for actor in executor.actors]
        # at the driver's priority, not Ray's nice 15: beside any busy process those starve
        assert [os.getpriority(os.PRIO_PROCESS, pid) for pid in pids] == [os.nice(0)] * 2
        killed = threading.Event()

        def kill_one_when_busy():
            time.sleep(1.0)  # the workers have started on their tasks
            os.kill(pids[0], signal.SIGKILL)
            killed.set()

        threading.Thread(target=kill_one_when_busy, daemon=True).start()
        distributed = run_sweep(tasks, ResultStore(tmp_path / "ray"), executor, progress=False)
        assert killed.is_set()
        assert (distributed["rendered"], distributed["failed"], distributed["engine"]) == (len(tasks), 0, "ray"), \
            distributed.get("failures")
        assert distributed["retried"] >= 1  # the killed worker's task went to a live one
        again = run_sweep(tasks, ResultStore(tmp_path / "ray"), executor, progress=False)
        assert again["rendered"] == 0 and again["skipped"] == len(tasks)
    finally:
        executor.close()
    by_key = {json.loads(line)["key"]: json.loads(line) for line in (tmp_path / "ray" / MANIFEST).read_text().splitlines()}
    assert len({e["worker"] for e in by_key.values()}) >= 2
    for result in serial["results"]:
        key = result["exr"].rsplit("-", 1)[1].removesuffix(".exr")
        serial_bytes = open(result["exr"], "rb").read()
        assert serial_bytes == (tmp_path / "ray" / by_key[key]["exr"]).read_bytes(), result["parameters"]


@pytest.mark.slow
@pytest.mark.parametrize("executor", [["--executor", "serial"], ["--executor", "ray", "--workers", "2"]])
def test_ctrl_c_keeps_finished_renders_and_the_same_command_resumes(tmp_path, executor):
    store = tmp_path / "store"
    command = [sys.executable, "-m", "scatterlab", "sweep", "render", *executor, "--vary",
               "concentration=0.1,0.3,0.6,1,1.5,2,3,4", "--spp", "64", "--width", "48", "--height", "36", "--quiet",
               "--out", str(store), "--json"]
    # in a session of its own: nothing the command or its Ray cluster does on Ctrl-C reaches the test's worker
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               start_new_session=True)
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline and not (store / MANIFEST).is_file():
        time.sleep(0.2)
    process.send_signal(signal.SIGINT)
    out, err = process.communicate(timeout=240)
    assert process.returncode == 130, err
    assert "run the same command again to resume" in err
    summary = json.loads(out)
    assert summary["interrupted"] and 1 <= summary["rendered"] < 8
    assert not [p for p in (store / "renders").iterdir() if p.name.startswith(".")]  # no partial files
    resumed = subprocess.run(command, capture_output=True, text=True, timeout=600, start_new_session=True)
    assert resumed.returncode == 0, resumed.stderr
    final = json.loads(resumed.stdout)
    assert final["skipped"] == summary["rendered"] and final["rendered"] == 8 - summary["rendered"]


@pytest.mark.slow
def test_a_fit_on_workers_gives_the_in_process_estimate():
    from scatterlab.compare import Region
    from scatterlab.distributed.fit import fit_liquid_on
    from scatterlab.fit.liquid_glass import LiquidRenderer, fit_liquid

    description = LiquidGlassScene().with_liquid(storage_days=4.0)
    photo = 1.2 * LiquidRenderer(description, width=32, height=24, spp=64)({"concentration": 0.8}, 999)
    options = dict(description=description, parameters=("concentration",), width=32, spp=16, progress=False)
    region = Region(patch=(9, 4, 18, 18))
    here = fit_liquid(photo, region, **options)
    executor = make_executor("ray", workers=2)
    try:
        there = fit_liquid_on(executor, photo, region, **options)
    finally:
        executor.close()
    assert there.estimate == here.estimate and there.uncertainty == here.uncertainty
    assert there.renders == here.renders
    with pytest.raises(ScatterLabError, match="liquid's parameters only"):
        fit_liquid_on(SerialExecutor(), photo, region, **{**options, "parameters": ("glass_sigma_a_red_per_m",)})


def test_translucent_and_merl_sweeps_render_each_cell_and_resume(cli, tmp_path):
    from scatterlab.cli import main

    assert main(["brdf", "synth", "--preset", "all", "--out", str(tmp_path / "merl")]) == 0
    runs = [("sss", "--vary", "material_scale=0.5,2", "--width", "32", "--height", "24"),
            ("brdf", "--vary", f"material_file={tmp_path / 'merl' / 'red-plastic.binary'},"
                               f"{tmp_path / 'merl' / 'rough-gold.binary'}", "--width", "24", "--height", "24")]
    for kind, *flags in runs:
        store = tmp_path / kind
        command = ("sweep", kind, *flags, "--spp", "4", "--executor", "serial", "--quiet", "--json", "--out", str(store))
        code, out, err = cli(*command)
        summary = json.loads(out)
        assert code == 0 and (summary["rendered"], summary["failed"]) == (2, 0), err
        images = [ResultStore(store).image({"exr": Path(r["exr"]).relative_to(store)}) for r in summary["results"]]
        assert not np.array_equal(images[0], images[1])  # the varied field reached the scene
        code, out, _ = cli(*command)
        assert code == 0 and json.loads(out)["skipped"] == 2


def test_field_sweeps_reject_unknown_fields_and_bad_values(cli, tmp_path):
    for args, message in ((("sss", "--vary", "colour=1,2"), "no field 'colour'"),
                          (("sss", "--vary", "material_scale=-1"), "material_scale"),
                          (("brdf", "--vary", "light.elevation_deg=20"), "--material"),
                          (("brdf", "--material", str(tmp_path / "none.binary"), "--vary", "camera.fov_deg=20"), "none.binary")):
        code, _, err = cli("sweep", *args, "--out", str(tmp_path / "s"), "--executor", "serial")
        assert code == 2 and message in err and err.strip().count("\n") == 0, err


@pytest.mark.slow
def test_the_contact_sheet_renders_on_workers(cli, tmp_path):
    code, out, err = cli("render", "juice-grid", "--concentrations", "0.2,1", "--storage-days", "4,27", "--spp", "4",
                         "--width", "32", "--height", "24", "--executor", "ray", "--workers", "2", "--quiet", "--json",
                         "--out", str(tmp_path / "sheet.png"))
    assert code == 0, err
    cells = json.loads(out)["cells"]
    assert (tmp_path / "sheet.png").is_file() and len(cells) == 4 and all(c["spp"] == 4 for c in cells)
    code, _, err = cli("render", "juice-grid", "--executor", "ray", "--time-limit", "5", "--out", str(tmp_path / "b.png"))
    assert code == 2 and "--time-limit" in err


@pytest.mark.slow
def test_an_environment_lit_sweep_finishes_on_workers_that_share_two_cores(tmp_path):
    # Two local workers on two cores would get one Dr.Jit thread each, and with one thread Mitsuba
    # hangs loading an environment map: workers keep at least two.
    from dataclasses import replace

    from scatterlab.exr import write_exr
    from scatterlab.render.scenes.liquid_glass import EnvironmentSpec

    write_exr(tmp_path / "sky.exr", np.full((16, 32, 3), 0.5, np.float32))
    lit = replace(LiquidGlassScene(), environment=EnvironmentSpec(file=str(tmp_path / "sky.exr")))
    tasks = sweep_tasks(lit, [("concentration_g_per_l", "concentration", [0.5, 1.0])], width=24, height=18, spp=4)
    executor = make_executor("ray", workers=2)
    try:
        summary = run_sweep(tasks, ResultStore(tmp_path / "store"), executor, progress=False)
    finally:
        executor.close()
    assert (summary["rendered"], summary["failed"]) == (2, 0)
