"""End to end: the viewer in headless Chromium, and a clean shutdown on Ctrl-C."""

import contextlib
import os
import shutil
import signal
import time
import urllib.request

import numpy as np
import pytest
from web_helpers import api, cli_server

#: Upper bound of a wait in the page, ms (a guard against hangs, generous for a slow shared 2-core CI machine).
WAIT_MS = 180_000

pytestmark = [pytest.mark.slow, pytest.mark.browser]
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
needs_chromium = pytest.mark.skipif(CHROMIUM is None, reason="Debian's chromium is not installed (tools/ensure-chromium.sh)")


def _serve(*options: str):
    with cli_server("view", "--width", "96", "--height", "72", *options, timeout_s=120) as (proc, url):
        yield proc, url


@pytest.fixture
def server():
    # one sample per pixel a pass: a frame of milk in about half a second, not the default 120 000 samples' ~10 s
    yield from _serve("--spp-per-pass", "1")


@pytest.fixture
def translucent_server():
    yield from _serve("--scene", "marble")


@contextlib.contextmanager
def _page(url: str):
    """A page of headless Chromium opened at ``url``, closed (with its browser) afterwards."""
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=[
            "--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
            "--no-first-run", "--disable-sync"])
        try:
            page = browser.new_page()
            page.goto(url)
            yield page
        finally:
            browser.close()


def _worker_pid(url: str) -> int:
    import json

    return json.load(urllib.request.urlopen(api(url, "api/state"), timeout=10))["worker_pid"]


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    with open(f"/proc/{pid}/stat") as stat:  # a zombie waiting to be reaped is gone too
        return stat.read().split()[2] != "Z"


def test_ctrl_c_stops_server_and_worker(server):
    proc, url = server
    worker = _worker_pid(url)
    assert _alive(worker)
    proc.send_signal(signal.SIGINT)
    assert proc.wait(timeout=30) == 0  # a clean stop, not a crash or a kill
    proc.reader.join(timeout=10)
    assert "Traceback" not in "".join(proc.captured)
    deadline = time.time() + 10
    while _alive(worker) and time.time() < deadline:
        time.sleep(0.2)
    assert not _alive(worker)


@needs_chromium
def test_page_counts_samples_reacts_to_sliders_and_compares_a_photo(server, tmp_path):
    import imageio.v3 as iio

    _, url = server
    photo = tmp_path / "photo.png"
    iio.imwrite(photo, np.full((72, 96, 3), 180, np.uint8))
    with _page(url) as page:
        page.wait_for_function("document.getElementById('stats').textContent.includes('spp')", timeout=WAIT_MS)
        spp = lambda: int(page.text_content("#stats").split(" spp")[0])  # noqa: E731
        first = spp()
        page.wait_for_function(f"parseInt(document.getElementById('stats').textContent) > {first}", timeout=WAIT_MS // 2)
        before = page.get_attribute("#render", "src")
        page.fill("#slider-concentration", "3")
        page.dispatch_event("#slider-concentration", "input")
        page.wait_for_function("document.getElementById('stats').textContent.includes('change #1')", timeout=WAIT_MS // 2)
        assert page.get_attribute("#render", "src") != before
        page.set_input_files("#photo", str(photo))
        page.wait_for_function("document.getElementById('metrics').textContent.includes('RMSE')", timeout=WAIT_MS)
        assert "SSIM" in page.text_content("#metrics") and page.text_content("#error") == ""
        assert page.is_visible("#reference")


@needs_chromium
def test_translucent_mode_picks_a_material_and_orbits_on_cached_maps(translucent_server):
    _, url = translucent_server
    with _page(url) as page:
        page.wait_for_function("document.getElementById('stats').textContent.includes('frames')", timeout=WAIT_MS * 3 // 2)
        assert "translucent" in page.text_content("#title")
        assert page.is_visible("#slider-light_azimuth_deg")
        page.select_option("#choice-material", "ketchup")
        page.wait_for_function("document.getElementById('stats').textContent.includes('change #1')", timeout=WAIT_MS)
        box = page.locator("#render").bounding_box()
        page.mouse.move(box["x"] + 40, box["y"] + 30)
        page.mouse.down()
        page.mouse.move(box["x"] + 60, box["y"] + 30)
        page.mouse.up()
        page.wait_for_function("document.getElementById('stats').textContent.includes('kept: maps')",
                               timeout=WAIT_MS)
        assert page.text_content("#error") == ""


@needs_chromium
def test_liquid_menu_plot_split_denoise_and_a_bad_recipe(server, tmp_path):
    import json

    _, url = server
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"name": "beads", "host": "water", "particles": [
        {"name": "beads", "index": 1.59, "sizes": {"distribution": "monodisperse", "diameter_um": -3},
         "volume_fraction": 0.01}]}))
    with _page(url) as page:
        page.wait_for_function("document.getElementById('stats').textContent.includes('spp')", timeout=WAIT_MS)
        page.wait_for_function("document.getElementById('spectra').dataset.liquid === 'juice'", timeout=WAIT_MS)
        plot = page.evaluate("document.getElementById('spectra').toDataURL()")
        before = page.get_attribute("#render", "src")
        page.select_option("#liquid", "milk")
        page.wait_for_function("document.getElementById('spectra').dataset.liquid === 'milk'", timeout=WAIT_MS)
        page.wait_for_function("document.getElementById('stats').textContent.includes('change #1')", timeout=WAIT_MS)
        assert page.evaluate("document.getElementById('spectra').toDataURL()") != plot
        assert page.get_attribute("#render", "src") != before
        assert "milk" in page.text_content("#title") and page.is_visible("#slider-fat_percent")
        assert "Milk RGB" in page.text_content("#rgb")
        page.check("#check-split")
        page.wait_for_selector("#slider-b\\.fat_percent", timeout=WAIT_MS)  # the B side's own sliders
        page.fill("#slider-b\\.fat_percent", "0.2")
        page.dispatch_event("#slider-b\\.fat_percent", "input")
        page.wait_for_function("document.getElementById('rgb').textContent.includes('| B')", timeout=WAIT_MS)
        page.wait_for_function("getComputedStyle(document.getElementById('split-labels')).display === 'flex'",
                               timeout=WAIT_MS)
        page.check("#check-denoise")
        page.wait_for_function("document.getElementById('badge').textContent.includes('DENOISED')", timeout=WAIT_MS * 3 // 2)
        page.uncheck("#check-denoise")
        page.wait_for_function("document.getElementById('badge').textContent === ''", timeout=WAIT_MS * 3 // 2)
        page.set_input_files("#recipe", str(bad))
        page.wait_for_function("document.getElementById('error').textContent.includes('diameter_um')",
                               timeout=WAIT_MS // 2)
        assert "particles[0].sizes.diameter_um" in page.text_content("#error")
