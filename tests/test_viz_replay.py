"""The HTML replay, in a real headless browser (Debian's chromium through Playwright).

Without chromium on PATH the browser tests skip and say how to install it; with ``CI``
set they fail instead (``.ci/run`` installs it). The tests of the page's data run
everywhere.
"""

from __future__ import annotations

import base64
import dataclasses
import io
import json
import re

import numpy as np
import pytest
from _programs import require_program
from click.testing import CliRunner

import encircle
from encircle.cli import cli
from encircle.viz import frames as F
from encircle.viz.replay import replay_data, replay_html, write_replay

CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


@pytest.fixture(scope="module")
def run():
    return encircle.simulate("forest")  # captured at 27.3 s, 274 samples


@pytest.fixture(scope="module")
def page_file(run, tmp_path_factory):
    return write_replay(run.trajectory, tmp_path_factory.mktemp("replay") / "forest.html", run.metrics)


@pytest.fixture(scope="module")
def browser():
    chromium = require_program("chromium", "the replay tests drive a real browser")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=chromium, args=CHROMIUM_ARGS)
        yield b
        b.close()


@pytest.fixture()
def page(browser, page_file):
    context = browser.new_context(viewport={"width": 1280, "height": 900})
    page = context.new_page()
    page.errors = []
    page.requests = []
    page.on("console", lambda m: page.errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: page.errors.append(str(e)))
    page.on("request", lambda r: page.requests.append(r.url))
    page.goto(page_file.as_uri())
    page.wait_for_function("window.replay !== undefined")
    yield page
    context.close()


def _frame(page) -> int:
    return int(page.get_attribute("body", "data-frame"))


def _canvas_pixels(page) -> np.ndarray:
    """The canvas as (H, W, 4) uint8, through a PNG data URL (fast to transfer)."""
    from PIL import Image

    url = page.evaluate("document.getElementById('view').toDataURL('image/png')")
    with Image.open(io.BytesIO(base64.b64decode(url.split(",", 1)[1]))) as im:
        return np.asarray(im.convert("RGBA"))


def test_loads_offline_without_console_errors(page, page_file, run):
    assert page.errors == []
    # Nothing but the file itself (and data: URIs) was requested: no network, no CDN.
    assert all(u.startswith(("file:", "data:")) for u in page.requests), page.requests
    assert page.evaluate("window.replay.frames") == run.trajectory.t.shape[0]
    assert page.text_content("#title") == "forest"
    assert "captured" in page.text_content("#metrics")
    html = page_file.read_text()
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:)?//""", html)


def test_slider_and_arrow_keys_move_to_the_frame_the_page_reports(page, run):
    page.evaluate(
        """() => { const s = document.getElementById('timeline'); s.value = '123';
                   s.dispatchEvent(new Event('input', {bubbles: true})); }"""
    )
    assert _frame(page) == 123 and page.evaluate("window.replay.frame") == 123
    assert "t = 12.3 s" in page.text_content("#clock")
    page.keyboard.press("ArrowRight")
    assert _frame(page) == 124
    page.keyboard.press("Shift+ArrowLeft")
    assert _frame(page) == 114
    page.keyboard.press("End")
    assert _frame(page) == run.trajectory.steps
    assert page.input_value("#timeline") == str(run.trajectory.steps)


def test_phase_panel_follows_the_time(page, run):
    k = F.capture_index(run.trajectory, run.metrics)
    page.evaluate(f"window.replay.setFrame({k})")
    assert page.text_content("#phase") == "captured"
    page.evaluate(f"window.replay.setFrame({k - 1})")
    assert page.text_content("#phase") == "capturing"
    page.evaluate("window.replay.setFrame(0)")
    assert page.text_content("#phase") == "encircling"


def test_play_advances_and_pause_stops(page):
    page.evaluate("window.replay.setFrame(0)")
    page.select_option("#speed", "4")
    page.click("#play")
    assert page.get_attribute("body", "data-playing") == "true"
    page.wait_for_function("window.replay.frame >= 10", timeout=10_000)
    page.click("#play")
    stopped = _frame(page)
    assert page.get_attribute("body", "data-playing") == "false" and stopped >= 10
    page.wait_for_timeout(300)
    assert _frame(page) == stopped
    page.keyboard.press(" ")  # space plays again
    page.wait_for_function(f"window.replay.frame > {stopped}", timeout=10_000)
    assert page.errors == []


def _light_blue(px: np.ndarray) -> int:
    r, g, b = (px[..., i].astype(int) for i in range(3))
    return int(np.count_nonzero((b > 200) & (b - r > 20) & (r > 150)))


def test_toggles_change_the_canvas(page):
    page.evaluate("window.replay.setFrame(100)")
    before = _canvas_pixels(page)
    page.uncheck("#show-cells")
    without_cells = _canvas_pixels(page)
    # The cells are the light-blue shading: most of it goes away.
    assert _light_blue(before) > 5000
    assert _light_blue(without_cells) < 0.2 * _light_blue(before)
    page.check("#show-cells")
    assert np.array_equal(_canvas_pixels(page), before)
    for toggle in ("#show-hull", "#show-box", "#show-trails"):
        page.uncheck(toggle)
        assert not np.array_equal(_canvas_pixels(page), before), toggle
        page.check(toggle)


def test_hovering_a_robot_shows_its_id_speed_and_distances(page, run):
    k = 80
    page.evaluate(f"window.replay.setFrame({k})")
    box = page.locator("#view").bounding_box()
    x, y = page.evaluate(f"window.replay.robotScreen(3, {k})")
    page.mouse.move(box["x"] + x, box["y"] + y)
    hover = page.locator("#hover")
    assert hover.is_visible()
    text = hover.inner_text()
    v = F.speeds(run.trajectory)[k, 3]
    d_e = np.hypot(*(run.trajectory.pursuers[k, 3] - run.trajectory.evader[k]))
    assert text.startswith("pursuer 3")
    assert f"speed {v:.2f} m/s" in text and f"to evader {d_e:.2f} m" in text
    assert "nearest obstacle" in text and "nearest pursuer" in text
    n = run.trajectory.pursuers.shape[1]
    x, y = page.evaluate(f"window.replay.robotScreen({n}, {k})")
    page.mouse.move(box["x"] + x, box["y"] + y)
    assert page.locator("#hover").inner_text().startswith("evader")
    page.mouse.move(box["x"] + 2, box["y"] + 2)
    assert not page.locator("#hover").is_visible()


def test_embedded_data_are_the_planners_cells(run):
    traj = run.trajectory
    data = replay_data(traj, run.metrics)
    fc = F.frame_cells(traj)
    T, n = traj.pursuers.shape[:2]
    assert len(data["cells"]) == T and all(len(c) == n + 1 for c in data["cells"])
    for k in (0, 150, T - 1):
        for i in range(n + 1):
            flat = np.array(data["cells"][k][i], dtype=float).reshape(-1, 2)
            assert np.allclose(flat, fc.polygon(k, i), atol=5e-4)
    assert data["capture_frame"] == F.capture_index(traj, run.metrics)
    assert data["metrics"]["capture_time"] == run.metrics.capture_time
    # The page carries the data verbatim (strict JSON: no NaN).
    html = replay_html(traj, run.metrics)
    blob = re.search(r'<script id="replay-data" type="application/json">(.*?)</script>', html, re.DOTALL).group(1)
    assert json.loads(blob)["phase"] == data["phase"]


def test_cli_writes_replays(tmp_path):
    runner = CliRunner()
    npz, html = tmp_path / "r.npz", tmp_path / "r.html"
    res = runner.invoke(cli, ["run", "open", "--max-time", "1", "--save", str(npz), "--html", str(tmp_path / "a.html")])
    assert res.exit_code == 0, res.output
    assert (tmp_path / "a.html").stat().st_size > 1000
    res = runner.invoke(cli, ["replay", str(npz), "--html", str(html)])
    assert res.exit_code == 0, res.output
    assert '"name":"open"' in html.read_text()
    res = runner.invoke(cli, ["replay", str(tmp_path / "none.npz"), "--html", str(html)])
    assert res.exit_code == 2 and "none.npz: cannot read the trajectory file" in res.output


@pytest.mark.parametrize(
    "name, params", [("open", {"pursuers": 2}), ("tunnel", {}), ("fig5", {"obstacles": 3})], ids=["open-2", "tunnel", "fig5"]
)
def test_other_scenes_replay_without_errors(browser, tmp_path, name, params):
    sc = encircle.load_scenario(name, **params)
    result = encircle.simulate(sc, max_time=3.0)
    path = write_replay(result.trajectory, tmp_path / f"{name}.html", result.metrics)
    page = browser.new_page()
    errors = []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(path.as_uri())
    page.wait_for_function("window.replay !== undefined")
    page.keyboard.press("End")
    assert _frame(page) == result.trajectory.steps
    page.uncheck("#show-hull")
    page.check("#show-hull")
    assert errors == []
    page.close()


@pytest.mark.parametrize("name", ["<!--<script>", "</script><script>alert(1)</script>", "a & b <b>x</b>"])
def test_a_hostile_scenario_name_cannot_break_the_page(browser, tmp_path, name):
    sc = dataclasses.replace(encircle.load_scenario("open"), name=name, description=name)
    result = encircle.simulate(sc, max_time=1.0)
    path = write_replay(result.trajectory, tmp_path / "hostile.html", result.metrics)
    blob = path.read_text().split('<script id="replay-data" type="application/json">', 1)[1].split("</script>")[0]
    assert not re.search("[<>&]", blob) and json.loads(blob)["scenario"]["name"] == name
    page = browser.new_page()
    errors = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.on("dialog", lambda d: errors.append("dialog " + d.message))
    page.goto(path.as_uri())
    page.wait_for_function("window.replay !== undefined", timeout=5000)
    assert page.text_content("#title") == name  # shown as text, not parsed as HTML
    assert page.evaluate("document.scripts.length") == 2 and errors == []
    page.close()


def test_replay_of_a_saved_run_with_extra_arrays(run, tmp_path):
    traj = run.trajectory
    npz = tmp_path / "extra.npz"
    traj.save(npz)
    with np.load(npz) as z:
        arrays = {k: z[k] for k in z.files}
    T, n = traj.pursuers.shape[:2]
    headings = np.linspace(-3, 3, T * n).reshape(T, n)
    np.savez(npz, **arrays, pursuer_headings=headings)
    html = tmp_path / "extra.html"
    res = CliRunner().invoke(cli, ["replay", str(npz), "--html", str(html)])
    assert res.exit_code == 0, res.output
    blob = re.search(r'<script id="replay-data" type="application/json">(.*?)</script>', html.read_text(), re.DOTALL).group(1)
    data = json.loads(blob)
    assert np.allclose(data["headings"], np.round(headings, 3))
    assert data["meta"]["pursuers"] == "oa-ecbvc"
