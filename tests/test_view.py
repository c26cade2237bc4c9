"""The trial viewer (swarmvec.view): the data it embeds, and the page itself in a real
browser, Debian's Chromium driven headless by selenium through chromedriver. `make test`
installs Chromium when it is missing (.ci/browser); when it is not there these tests fail
with a message saying so (they never skip).

The screenshot test asserts structural properties of the screenshot (the LED colour under
every robot where the page says it drew it, the nest, the prey and the floor in their
colours, a change where robots moved) rather than comparing with a committed reference
image: fonts and anti-aliasing differ between Chromium builds, and a reference image
would fail on every browser update without the page being wrong."""

from __future__ import annotations

import io as _io
import json
import math
import re
import shutil
import time
from pathlib import Path

import numpy as np
import pytest
import runs
from conftest import PREV_FIT_CONSTANTS

import swarmvec
from swarmvec import analysis, obstacles, style, view, world

CHROMIUM = "/usr/bin/chromium"
CHROMEDRIVER = "/usr/bin/chromedriver"
FLAGS = [
    "--headless=new",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--disable-quic",
    "--disable-dev-shm-usage",
    "--window-size=1500,950",
    "--force-device-scale-factor=1",
]


@pytest.fixture(scope="module")
def run(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("view") / "run"
    swarmvec.run(
        [
            "prey_mass=3,4.5",
            "recruit=on",
            "sim.max_steps=6000",
            # obstacles among the robots, so the page draws them and casts rays at them
            "scenario.discs=[[4.0,3.0,0.3]]",
            "scenario.segments=[[2.0,5.6,6.0,5.6]]",
        ],
        trials=2,
        seed=4,
        out=out,
        record="robots",
    )
    return out


@pytest.fixture(scope="module")
def page(run) -> Path:
    return view.write(run, point=0, trial=1)


# ---------------------------------------------------------------- the file, without a browser


def embedded(path: Path) -> dict:
    text = path.read_text(encoding="utf-8")
    m = re.search(r'<script type="application/json" id="swarmvec-data">(.*?)</script>', text, re.S)
    return json.loads(m.group(1))


def test_the_page_is_one_self_contained_file(page):
    text = page.read_text(encoding="utf-8")
    assert page.name == "view-point0.html" and text.startswith("<!doctype html>")
    # nothing fetched: no external script, style, image or font, no URL at all
    assert not re.search(r"\b(src|href)\s*=", text) and "http://" not in text and "https://" not in text
    assert "import " not in text.split("<script>")[1]


def test_the_embedded_trials_are_the_recorded_ones(run, page):
    data = embedded(page)
    rob = analysis.load_robots(run)
    trials, traj = analysis.load(run)
    assert [(t["point"], t["trial"]) for t in data["trials"]] == [(0, 0), (0, 1)]
    assert data["initial"] == 1
    for t in data["trials"]:
        r = rob[(rob["point"] == t["point"]) & (rob["trial"] == t["trial"])].sort_values(["t_s", "robot"])
        n = t["n_robots"]
        assert n == 5 and len(t["x"]) == len(t["t"]) * n == len(r)  # every frame kept
        np.testing.assert_allclose(np.array(t["x"]) / 1000, r["x_m"], atol=5e-4)
        np.testing.assert_allclose(np.array(t["phi"]) / 1000, r["phi_rad"], atol=5e-4)
        assert [data["states"][k] for k in t["state"]] == r["state"].tolist()
        assert [data["leds"][k] for k in t["led"]] == r["led"].tolist()
        p = traj[(traj["point"] == t["point"]) & (traj["trial"] == t["trial"])]
        np.testing.assert_allclose(np.array(t["prey_y"]) / 1000, p["prey_y"], atol=5e-4)
        row = trials[(trials["point"] == t["point"]) & (trials["trial"] == t["trial"])].iloc[0]
        assert t["success"] == bool(row["success"])


def test_max_frames_keeps_every_kth_sample_and_the_last(run, tmp_path):
    data = embedded(view.write(run, point=1, max_frames=100, dest=tmp_path / "v.html"))
    rob = analysis.load_robots(run)
    for t in data["trials"]:
        times = np.sort(rob[(rob["point"] == 1) & (rob["trial"] == t["trial"])]["t_s"].unique())
        k = math.ceil((len(times) - 1) / 99)  # with the last sample, at most 100
        want = np.r_[times[::k], times[-1]] if (len(times) - 1) % k else times[::k]
        np.testing.assert_allclose(t["t"], want, atol=1e-3)
        assert len(t["t"]) <= 100 and len(t["x"]) == len(t["t"]) * t["n_robots"]
        assert len(t["t"]) > 50  # the smallest stride that fits, not a needlessly coarse one
    for m in (2, 3, 7):  # "at most": the last sample counts among them
        for t in embedded(view.write(run, point=1, max_frames=m, dest=tmp_path / "v.html"))["trials"]:
            assert 2 <= len(t["t"]) <= m and t["t"][0] == 0.0, (m, t["t"])


def test_all_points_includes_every_trial(run, page, tmp_path, capsys):
    assert view.main([str(run), "--all-points", "--out", str(tmp_path / "all.html")]) == 0
    assert capsys.readouterr().out.strip() == str(tmp_path / "all.html")
    data = embedded(tmp_path / "all.html")
    assert [(t["point"], t["trial"]) for t in data["trials"]] == [(0, 0), (0, 1), (1, 0), (1, 1)]
    assert [p["label"] for p in data["points"]] == ["3 kg", "4.5 kg"]
    assert embedded(page)["points"][1]["label"] == "4.5 kg"  # a one-point page names them all too


def test_all_points_opens_on_the_given_point_and_trial(run, tmp_path, capsys):
    dest = tmp_path / "all.html"
    assert view.main([str(run), "--all-points", "--point", "1", "--trial", "1", "--out", str(dest)]) == 0
    data = embedded(dest)
    assert (data["trials"][data["initial"]]["point"], data["trials"][data["initial"]]["trial"]) == (1, 1)
    assert view.main([str(run), "--all-points", "--point", "1", "--out", str(dest)]) == 0
    data = embedded(dest)  # no --trial: the point's first
    assert (data["trials"][data["initial"]]["point"], data["trials"][data["initial"]]["trial"]) == (1, 0)
    assert len(data["trials"]) == 4 and capsys.readouterr().err == ""


@pytest.mark.parametrize(
    "args,fragment",
    [
        (["--point", "5"], "--point 5: the run has grid points 0..1"),
        (["--all-points", "--point", "5"], "--point 5: the run has grid points 0..1"),
        (["--trial", "9"], "--trial 9: no recorded trial 9 at point 0"),
        (["--all-points", "--point", "1", "--trial", "9"], "--trial 9: no recorded trial 9 at point 1"),
        (["--max-frames", "1"], "--max-frames 1: must be at least 2"),
        (
            ["--out", "/missing/dir/v.html"],
            "--out /missing/dir/v.html: cannot write in /missing/dir (No such file or directory)",
        ),
        (["--out", "/"], "--out /: must end in .html"),
    ],
)
def test_bad_arguments_are_one_line_exit_2(run, args, fragment, capsys):
    before = sorted(p.name for p in run.iterdir())
    assert view.main([str(run), *args]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and fragment in err
    assert sorted(p.name for p in run.iterdir()) == before  # nothing written, no temporary left


def test_the_page_never_writes_over_a_runs_own_files(run, tmp_path, capsys):
    """--out names a page: a typo naming the run's tables or manifest is refused before
    anything is read or rendered, and the file is left as it was (as replay's --out)."""
    mine = tmp_path / "run"
    shutil.copytree(run, mine)
    for name in ("trials.parquet", "robots.parquet", "manifest.json", "notes.txt"):
        (mine / "notes.txt").write_text("mine\n")
        before = (mine / name).read_bytes()
        assert view.main([str(mine), "--out", str(mine / name)]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and f"--out {mine / name}: must end in .html" in err, err
        assert (mine / name).read_bytes() == before
    (mine / "d.html").mkdir()  # a page's name, but a directory
    assert view.main([str(mine), "--out", str(mine / "d.html")]) == 2
    assert "d.html: exists and is not a file" in capsys.readouterr().err


def test_a_directory_that_is_not_a_run_is_said_as_analysis_says_it(run, tmp_path, capsys):
    for out, fragment in runs.not_runs(run, tmp_path):
        assert view.main([str(out)]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and fragment in err and "robots.parquet" not in err, err


def test_a_run_without_robot_records_says_how_to_record_them(run, tmp_path, capsys):
    bare = tmp_path / "bare"
    shutil.copytree(run, bare)
    (bare / "robots.parquet").unlink()
    assert view.main([str(bare)]) == 2
    err = capsys.readouterr().err
    assert "no robots.parquet" in err and "record=robots" in err


# ---------------------------------------------------------------- the page, in Chromium


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    missing = [p for p in (CHROMIUM, CHROMEDRIVER) if not Path(p).exists()]
    if missing:
        pytest.fail(
            f"{', '.join(missing)} not found: the viewer's browser tests need Debian's "
            f"chromium and chromium-driver. `make test` installs them with apt when run as "
            f"root (bash .ci/browser); otherwise: apt-get install chromium chromium-driver",
            pytrace=False,
        )
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
    except ImportError:
        pytest.fail("selenium is not installed: pip install -e '.[dev]'", pytrace=False)
    opts = webdriver.ChromeOptions()
    opts.binary_location = CHROMIUM
    for flag in FLAGS + [f"--user-data-dir={tmp_path_factory.mktemp('chromium')}"]:
        opts.add_argument(flag)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=opts)
    yield driver
    driver.quit()


@pytest.fixture
def opened(browser, page):
    browser.get(page.as_uri())
    browser.get_log("browser")  # start each test with an empty console
    return browser


def js(driver, code, *args):
    return driver.execute_script(code, *args)


def seek(driver, frame: int):
    """Move the slider as a user does: set its value and fire its input event."""
    js(
        driver,
        "const s = document.getElementById('slider'); s.value = arguments[0];"
        "s.dispatchEvent(new Event('input', {bubbles: true}));",
        frame,
    )


def test_the_page_loads_without_console_errors(browser, page):
    browser.get(page.as_uri())
    logs = browser.get_log("browser")
    assert not [e for e in logs if e["level"] in ("SEVERE", "ERROR")], logs
    assert js(browser, "return window.swarmview.errors") == []
    drawn = js(browser, "return window.swarmview.drawn")
    assert (drawn["point"], drawn["trial"], drawn["frame"]) == (0, 1, 0)  # --trial 1
    assert browser.find_element("id", "clock").text == "t = 0.0 s"
    legend = browser.find_element("id", "legend").text
    assert all(style.LED_MEANINGS[k] in legend for k in style.LED_COLOURS)
    assert "success ring" in legend and "nest" in legend


def test_the_slider_puts_the_robots_where_they_were_at_that_time(opened, run):
    rob = analysis.load_robots(run)
    rob = rob[(rob["point"] == 0) & (rob["trial"] == 1)]
    times = js(opened, "return window.swarmview.data.trials[1].t")
    for frame in (len(times) // 3, len(times) - 1, 7):
        seek(opened, frame)
        drawn = js(opened, "return window.swarmview.drawn")
        t = times[frame]
        assert drawn["frame"] == frame and drawn["t"] == pytest.approx(t)
        assert opened.find_element("id", "clock").text == f"t = {t:.1f} s"
        want = rob[np.isclose(rob["t_s"], t)].sort_values("robot")
        assert len(want) == len(drawn["robots"]) == 5
        for r, (_, w) in zip(drawn["robots"], want.iterrows()):
            assert r["x"] == pytest.approx(w["x_m"], abs=6e-4) and r["y"] == pytest.approx(w["y_m"], abs=6e-4)
            assert r["phi"] == pytest.approx(w["phi_rad"], abs=6e-4)
            assert (r["state"], r["led"]) == (w["state"], w["led"])
        # and that is where the canvas shows them: their LED colour beside the centre
        # (away from the heading tick), read back from the canvas's pixels
        for r in drawn["robots"]:
            sx = r["px"] - 0.5 * r["r_px"] * math.cos(r["phi"])
            sy = r["py"] + 0.5 * r["r_px"] * math.sin(r["phi"])
            rgba = js(
                opened,
                "const c = document.getElementById('arena');"
                "const d = window.devicePixelRatio || 1;"
                "return Array.from(c.getContext('2d').getImageData("
                "Math.round(arguments[0] * d), Math.round(arguments[1] * d), 1, 1).data);",
                sx,
                sy,
            )
            assert _close(rgba[:3], r["colour"]), (r, rgba)


def _rgb(hexcode: str) -> tuple[int, int, int]:
    return tuple(int(hexcode[k : k + 2], 16) for k in (1, 3, 5))


def _close(rgb, hexcode, tol=10) -> bool:
    return all(abs(int(a) - b) <= tol for a, b in zip(rgb, _rgb(hexcode)))


def test_hovering_a_robot_names_its_fsm_state(opened):
    from selenium.webdriver.common.action_chains import ActionChains

    seek(opened, 400)
    canvas = opened.find_element("id", "arena")
    w, h = canvas.size["width"], canvas.size["height"]
    for r in js(opened, "return window.swarmview.drawn.robots")[:3]:
        ActionChains(opened).move_to_element_with_offset(
            canvas, round(r["px"] - w / 2), round(r["py"] - h / 2)
        ).perform()
        tip = opened.find_element("id", "tip")
        assert tip.is_displayed()
        assert tip.text == f"robot {r['robot']}: {r['state']} ({style.LED_MEANINGS[r['led']]})"
    ActionChains(opened).move_to_element_with_offset(canvas, -w // 2 + 3, -h // 2 + 3).perform()
    assert not opened.find_element("id", "tip").is_displayed()


def test_the_rays_the_page_draws_are_the_engines(opened):
    """The page's ray casts against walls, obstacles, prey and robots equal world.ray_* on
    the same (decoded) positions."""
    seek(opened, 500)
    opened.find_element("id", "rays").click()
    tr = js(
        opened,
        "const t = window.swarmview; const d = t.data.trials[t.trial];"
        "return {x: d.x, y: d.y, phi: d.phi, px: d.prey_x, py: d.prey_y, n: d.n_robots};",
    )
    rays = js(opened, "return window.swarmview.rays(500)")
    geo = embedded_geometry(opened)
    n, f = tr["n"], 500
    x = np.array(tr["x"][f * n : (f + 1) * n]) / 1000
    y = np.array(tr["y"][f * n : (f + 1) * n]) / 1000
    phi = np.array(tr["phi"][f * n : (f + 1) * n]) / 1000
    prey = (tr["px"][f] / 1000, tr["py"][f] / 1000)
    w = world.World(
        geo["width_m"],
        geo["height_m"],
        *prey,
        geo["prey_radius_m"],
        obstacles.record(geo["segments"], geo["discs"]),
    )
    assert len(rays) == n * 2 * 3
    k = 0
    for i in range(n):
        for side in (1.0, -1.0):
            a0 = phi[i] + side * geo["ir_offset_rad"]
            sx, sy = x[i] + geo["robot_radius_m"] * math.cos(a0), y[i] + geo["robot_radius_m"] * math.sin(a0)
            for j in range(3):
                a = a0 + geo["ir_opening_rad"] * (j / 2 - 0.5)
                dx, dy = math.cos(a), math.sin(a)
                d = engine_ray(w, geo, sx, sy, dx, dy, x, y, i)
                assert rays[k][0] == i and rays[k][5] == pytest.approx(d, abs=1e-9)
                k += 1
    assert js(opened, "return window.swarmview.errors") == []


def engine_ray(w, geo, sx, sy, dx, dy, x, y, i) -> float:
    """The engine's IR ray from robot i: the nearest of world w (walls, obstacles, prey), the
    other robots at (x, y), and the sensor's range."""
    r = geo["robot_radius_m"]
    others = [world.ray_circle(sx, sy, dx, dy, x[m], y[m], r) for m in range(len(x)) if m != i]
    return min(world.ray(w, sx, sy, dx, dy), *others, geo["ir_range_m"])


def embedded_geometry(driver) -> dict:
    return js(
        driver,
        "const t = window.swarmview; const p = t.data.trials[t.trial].point;"
        "return t.data.points.find((q) => q.point === p).geometry;",
    )


def test_picking_another_trial_from_the_list(opened):
    from selenium.webdriver.support.ui import Select

    seek(opened, 300)
    Select(opened.find_element("id", "trials")).select_by_value("0")
    drawn = js(opened, "return window.swarmview.drawn")
    assert (drawn["trial"], drawn["frame"]) == (0, 0)
    first = js(opened, "return window.swarmview.data.trials[0]")
    assert drawn["robots"][2]["x"] == pytest.approx(first["x"][2] / 1000)
    options = [o.text for o in Select(opened.find_element("id", "trials")).options]
    assert len(options) == 2 and "trial 0" in options[0] and "trial 1" in options[1]


def test_play_advances_and_pause_stops(opened):
    from selenium.webdriver.support.ui import Select

    Select(opened.find_element("id", "speed")).select_by_value("20")
    opened.find_element("id", "play").click()
    time.sleep(1.0)
    opened.find_element("id", "play").click()  # pause (the trial lasts 60 s)
    t1 = js(opened, "return window.swarmview.drawn.t")
    time.sleep(0.5)
    t2 = js(opened, "return window.swarmview.drawn.t")
    assert 5.0 < t1 < 60.0 and t2 == t1, (t1, t2)  # ~20x real time, then still
    assert "Play" in opened.find_element("id", "play").text
    assert opened.find_element("id", "slider").get_attribute("value") == str(
        js(opened, "return window.swarmview.drawn.frame")
    )


def _pixel(pix, border, x, y):
    """The screenshot's pixel at the page's CSS pixel (x, y) inside the canvas's border."""
    return pix[int(round(x + border[0])), int(round(y + border[1]))]


def test_screenshot_shows_what_the_page_says_it_drew(opened, tmp_path):
    from PIL import Image

    canvas = opened.find_element("id", "arena")
    border = js(opened, "const c = document.getElementById('arena'); return [c.clientLeft, c.clientTop];")
    shots = []
    for frame in (300, 900):
        seek(opened, frame)
        drawn = js(opened, "return window.swarmview.drawn")
        img = Image.open(_io.BytesIO(canvas.screenshot_as_png)).convert("RGB")
        img.save(tmp_path / f"view-{frame}.png")
        assert img.size == (round(canvas.size["width"]), round(canvas.size["height"]))
        pix = img.load()
        for part, colour in (("nest", style.NEST), ("floor", style.FLOOR), ("prey", style.PREY)):
            assert _close(_pixel(pix, border, drawn[part]["px"], drawn[part]["py"]), colour), part
        for r in drawn["robots"]:
            sx = r["px"] - 0.5 * r["r_px"] * math.cos(r["phi"])
            sy = r["py"] + 0.5 * r["r_px"] * math.sin(r["phi"])
            assert _close(_pixel(pix, border, sx, sy), r["colour"]), (frame, r)
            # outlined: a dark rim even on the light floor (a white robot must show)
            a = r["phi"] + 2.0
            rim = min(
                sum(
                    _pixel(
                        pix,
                        border,
                        r["px"] + (r["r_px"] + e) * math.cos(a),
                        r["py"] - (r["r_px"] + e) * math.sin(a),
                    )
                )
                for e in (-1, 0, 1)
            )
            assert rim < 3 * 120, (frame, r, rim)
        shots.append((np.asarray(img, dtype=np.int16), drawn))
    (a, da), (b, db) = shots
    moved = [
        ra
        for ra, rb in zip(da["robots"], db["robots"])
        if math.hypot(ra["px"] - rb["px"], ra["py"] - rb["py"]) > 3 * ra["r_px"]
    ]
    assert moved, "no robot moved between the frames"
    for r in moved:  # the old place no longer shows that robot
        y0, x0 = int(r["py"] + border[1]), int(r["px"] + border[0])
        assert np.abs(a[y0 - 2 : y0 + 3, x0 - 2 : x0 + 3] - b[y0 - 2 : y0 + 3, x0 - 2 : x0 + 3]).max() > 30


# ---------------------------------------------------------------- a polygon prey

# scenario=polygon beside the start box on a slippery floor: the rectangle turns in 30 s
POLYGON_RUN = ["scenario=polygon", "prey_mass=3", "prey.x_m=8.4", "prey.y_m=3.0", "prey.friction_coeff=0.05"]
POLYGON_RUN += PREV_FIT_CONSTANTS  # the constants it was chosen with (conftest)


@pytest.fixture(scope="module")
def poly_page(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("view_poly") / "run"
    swarmvec.run(POLYGON_RUN + ["sim.max_steps=3000"], trials=1, seed=0, out=out, record="robots")
    return view.write(out, point=0)


def _turned_frame(data: dict) -> int:
    """The frame where the prey is turned furthest."""
    return int(np.argmax(np.abs(data["trials"][0]["prey_th"])))


def test_a_polygon_preys_outline_and_angle_are_embedded(poly_page):
    data = embedded(poly_page)
    cfg = analysis.load_manifest(poly_page.parent)["points"][0]["config"]
    geo = data["points"][0]["geometry"]
    assert geo["prey_vertices_m"] == cfg["prey"]["vertices_m"]
    _, traj = analysis.load(poly_page.parent)
    th = np.array(data["trials"][0]["prey_th"]) / 1000  # mrad
    np.testing.assert_allclose(th, traj.sort_values("t_s")["prey_th_rad"], atol=5e-4)
    assert np.abs(th).max() > 0.1


def test_the_legend_shows_the_prey_in_its_shape(browser, poly_page, page):
    """A polygon prey's swatch is its outline (scaled into 14 px, y up), a disc's is round."""
    browser.get(poly_page.as_uri())
    sw = browser.find_element("css selector", "#legend #prey-swatch")
    assert sw.tag_name == "svg"
    pts = sw.find_element("css selector", "polygon").get_attribute("points").split()
    got = np.array([[float(a) for a in q.split(",")] for q in pts])
    v = np.array(js(browser, "return window.swarmview.data.points[0].geometry.prey_vertices_m"))
    r = np.hypot(v[:, 0], v[:, 1]).max()
    want = np.stack([7 + 6.5 * v[:, 0] / r, 7 - 6.5 * v[:, 1] / r], axis=1)
    np.testing.assert_allclose(got, want, atol=0.006)  # drawn with 2 decimals
    browser.get(page.as_uri())
    sw = browser.find_element("css selector", "#legend #prey-swatch")
    assert sw.tag_name == "i" and sw.value_of_css_property("border-radius") == "50%"


def test_the_legend_names_the_obstacles_where_the_point_has_some(browser, poly_page, page):
    """Obstacles are drawn in the walls' black: the legend says what they are (README: every
    colour has a legend entry), at a point that has some only."""
    browser.get(page.as_uri())  # a pillar among the robots
    assert "obstacle" in browser.find_element("id", "legend").text
    browser.get(poly_page.as_uri())
    assert "obstacle" not in browser.find_element("id", "legend").text


def test_the_page_draws_the_polygon_at_its_pose_and_casts_rays_at_it(browser, poly_page):
    """The outline the page drew is prey.vertices_m turned by the frame's angle; the prey's
    colour fills a corner outside the disc of prey.radius_m; the rays equal world.ray's
    against the engine's placed polygon."""
    browser.get(poly_page.as_uri())
    data = js(browser, "return window.swarmview.data")
    f = _turned_frame(data)
    seek(browser, f)
    drawn = js(browser, "return window.swarmview.drawn")
    tr, geo = data["trials"][0], data["points"][0]["geometry"]
    x, y, th = tr["prey_x"][f] / 1000, tr["prey_y"][f] / 1000, tr["prey_th"][f] / 1000
    v = np.array(geo["prey_vertices_m"])
    c, s = math.cos(th), math.sin(th)
    want = np.stack([x + c * v[:, 0] - s * v[:, 1], y + s * v[:, 0] + c * v[:, 1]], axis=1)
    assert drawn["prey"]["th"] == pytest.approx(th) and abs(th) > 0.1
    np.testing.assert_allclose(drawn["prey"]["outline"], want, atol=1e-12)
    # a point 0.9 of the way to a corner, clear of the robots: prey-coloured
    scale = js(browser, "const d = window.swarmview.drawn; return d.robots[0].r_px") / geo["robot_radius_m"]
    rob = np.array([[r["x"], r["y"]] for r in drawn["robots"]])
    corners = [(x + 0.9 * (p[0] - x), y + 0.9 * (p[1] - y)) for p in want]
    clear = [q for q in corners if np.hypot(*(rob - q).T).min() > geo["robot_radius_m"] + 0.1]
    assert clear and math.hypot(corners[0][0] - x, corners[0][1] - y) > geo["prey_radius_m"]
    for qx, qy in clear:
        sx = drawn["prey"]["px"] + (qx - x) * scale
        sy = drawn["prey"]["py"] - (qy - y) * scale
        rgba = js(
            browser,
            "const c = document.getElementById('arena'); const d = window.devicePixelRatio || 1;"
            "return Array.from(c.getContext('2d').getImageData("
            "Math.round(arguments[0] * d), Math.round(arguments[1] * d), 1, 1).data);",
            sx,
            sy,
        )
        assert _close(rgba[:3], style.PREY), (qx, qy, rgba)
    # the rays, against the polygon the engine places
    from swarmvec import geometry, shapes

    body = np.rec.array(np.zeros(1, shapes.DTYPE))[0]
    body.n = len(v)
    body.v[: len(v)] = v
    q = np.rec.array(np.zeros(1, geometry.POLY))[0]
    geometry.place(q, body, x, y, th)
    bound = float(np.hypot(v[:, 0], v[:, 1]).max())
    w = world.World(geo["width_m"], geo["height_m"], x, y, bound, obstacles.record([], []), q)
    rays = js(browser, "return window.swarmview.rays(arguments[0])", f)
    n = tr["n_robots"]
    rx = np.array(tr["x"][f * n : (f + 1) * n]) / 1000
    ry = np.array(tr["y"][f * n : (f + 1) * n]) / 1000
    hit = 0
    for i, sx, sy, ex, ey, d in rays:
        dx, dy = (ex - sx) / d if d else 0.0, (ey - sy) / d if d else 0.0
        if not d:
            continue
        assert d == pytest.approx(engine_ray(w, geo, sx, sy, dx, dy, rx, ry, i), abs=1e-9)
        hit += geometry.ray_polygon(sx, sy, dx, dy, q) == pytest.approx(d, abs=1e-9)
    assert hit > 0  # some ray stops at the outline
    assert js(browser, "return window.swarmview.errors") == []
