"""Scenarios as a config group (conf/scenario/): the thesis scenario's results pinned bit
for bit, the shipped scenarios composed and run, a scenario swept like any key, a user's
own scenario from a directory of theirs, and bad scenarios rejected in one line."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest
from conftest import BD77477_CONSTANTS

import swarmvec
from swarmvec import config, obstacles, shapes
from swarmvec import params as P
from swarmvec import sweep as sweep_cli
from swarmvec.errors import ConfigError

# SHA-256 of the trials and trajectories tables of PIN_RUN, computed at bd77477 (the engine
# before obstacles existed) and unchanged since: the thesis scenario's physics, sensors and
# controller give the same bits with the geometry layer in place. A deliberate change of
# the thesis physics must update these (and say so in its commit).
PIN_RUN = ["prey_mass=3,4.5", "recruit=on,off", "sim.max_steps=6000", "n_robots=5,8"]
PIN = {
    "trials": "a638e9d13af8c570aee6f505195aba3d682e17be8d02711a03602ea0e7cb0013",
    "trajectories": "c913d9b4cd05045df5c996b28b17ba1de5ce87598ad9bca6659c6afd85249f47",
}


def _digest_module():
    """experiments/digest.py (the digest the engine's changes are checked with)."""
    path = Path(__file__).resolve().parents[1] / "experiments" / "digest.py"
    spec = importlib.util.spec_from_file_location("swarmvec_digest", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


frame_digest = _digest_module().frame_digest


@pytest.mark.parametrize("extra", [[], ["scenario=thesis"]], ids=["default", "scenario=thesis"])
def test_the_thesis_scenario_is_unchanged_bit_for_bit(extra):
    trials, traj = swarmvec.run(PIN_RUN + BD77477_CONSTANTS + extra, trials=2, seed=3)
    # prey_th_rad came later; the disc's is 0 throughout, the columns pinned are bd77477's
    assert (traj.pop("prey_th_rad") == 0.0).all()
    assert {"trials": frame_digest(trials), "trajectories": frame_digest(traj)} == PIN


@pytest.mark.parametrize("name", ["thesis", "obstacles", "large", "polygon"])
def test_shipped_scenarios_compose_and_pack(name):
    cfg = config.compose_one([f"scenario={name}"])
    assert cfg["scenario"]["name"] == name
    p = P.build_point(cfg)
    segs, discs = obstacles.shapes(cfg)
    assert p.scenario.n_seg == len(segs) and p.scenario.n_disc == len(discs)
    assert np.array_equal(p.scenario.seg[: len(segs)], np.array(segs).reshape(-1, 4))
    assert not p.scenario.seg[len(segs) :].any() and not p.scenario.disc[len(discs) :].any()
    if name == "obstacles":
        assert len(segs) >= 5 and len(discs) >= 2
    assert p.prey_shape.kind == (shapes.POLYGON if name == "polygon" else shapes.DISC)


def test_every_shipped_scenario_runs():
    """A few hundred steps of each (the large one with its 100 robots on the neighbour
    grid, the polygon one with its rectangular prey): finite, its own swarm size and arena,
    robots inside the arena."""
    res = swarmvec.run(
        ["scenario=thesis,obstacles,large,polygon", "sim.max_steps=300"], trials=1, seed=2, record="robots"
    )
    t = res.trials
    assert t["scenario"].tolist() == ["thesis", "obstacles", "large", "polygon"]
    assert t["n_robots"].tolist() == [5, 5, 100, 5]
    assert (t["status"] == "ok").all()
    rob = res.robots
    big = rob[rob["point"] == 2]
    assert big["robot"].nunique() == 100 and np.isfinite(big[["x_m", "y_m"]].to_numpy()).all()
    assert big["x_m"].max() < 40.0 and big["y_m"].max() < 30.0


def _cuts(seg, a, b) -> bool:
    """Does the segment seg cross the line segment a-b?"""
    p, q = np.array(seg[:2]), np.array(seg[2:])
    cross = lambda o, u, v: (u[0] - o[0]) * (v[1] - o[1]) - (u[1] - o[1]) * (v[0] - o[0])  # noqa: E731
    return cross(p, q, a) * cross(p, q, b) < 0 and cross(a, b, p) * cross(a, b, q) < 0


def test_the_obstacles_stand_between_prey_and_nest():
    cfg = config.compose_one(["scenario=obstacles"])
    prey = np.array([cfg["prey"]["x_m"], cfg["prey"]["y_m"]])
    nest = np.array([cfg["arena"]["nest_x_m"], cfg["arena"]["nest_y_m"]])
    segs, _ = obstacles.shapes(cfg)
    assert sum(_cuts(s, prey, nest) for s in segs) >= 2  # the wall and the crate


def test_the_large_scenario_needs_more_pushers():
    """Stall pushes (conf/robot: 23.5 N a robot) against mu m g: the large scenario's prey
    needs at least twice as many pushers as the thesis's 3 kg prey."""
    import xcheck_scenarios as S

    need = {}
    for name, mass in (("thesis", "prey_mass=3"), ("large", None)):
        cfg = config.compose_one([f"scenario={name}"] + ([mass] if mass else []))
        need[name] = math.floor(S.friction_force(cfg) / S.stall_push(cfg)) + 1
    assert need["thesis"] == 2 and need["large"] >= 2 * need["thesis"]
    cfg = config.compose_one(["scenario=large"])
    assert cfg["arena"]["width_m"] == 40.0 and cfg["arena"]["height_m"] == 30.0
    assert 50 <= cfg["n_robots"] <= 200


def test_a_scenario_is_swept_like_any_key():
    plan = config.expand(["scenario=thesis,obstacles", "prey_mass=3"])
    assert plan.grid_keys == ["scenario"]
    assert [p.grid["scenario"] for p in plan.points] == ["thesis", "obstacles"]
    assert [p.config["scenario"]["name"] for p in plan.points] == ["thesis", "obstacles"]
    # a command-line value still wins over the scenario's
    plan = config.expand(["scenario=large", "n_robots=50"])
    assert plan.points[0].config["n_robots"] == 50


def test_obstacle_trials_keep_bodies_out_of_obstacles():
    """Whole trials in scenario=obstacles: no robot or prey sample lies inside an obstacle
    by more than the contact slop (plus the float32 of the robots' records)."""
    res = swarmvec.run(
        ["scenario=obstacles", "sim.max_steps=6000", "n_robots=8"], trials=2, seed=1, record="robots"
    )
    cfg = config.compose_one(["scenario=obstacles"])
    segs, discs = obstacles.shapes(cfg)
    rr, pr = cfg["robot"]["radius_m"], cfg["prey"]["radius_m"]
    slop = cfg["sim"]["contact_slop_m"] + 1e-5
    rob = res.robots
    pts = [
        (rob["x_m"].to_numpy(float), rob["y_m"].to_numpy(float), rr),
        (res.trajectories["prey_x"].to_numpy(float), res.trajectories["prey_y"].to_numpy(float), pr),
    ]
    for x, y, r in pts:
        for s in segs:
            d = np.array([_seg_dist(px, py, s) for px, py in zip(x[::7], y[::7])])
            assert d.min() > r - slop
        for cx, cy, R in discs:
            assert np.hypot(x - cx, y - cy).min() > r + R - slop
        for x0, y0, x1, y1 in cfg["scenario"]["boxes"]:  # far from a box's sides may be inside it
            assert not ((x0 < x) & (x < x1) & (y0 < y) & (y < y1)).any()


def test_no_robot_starts_inside_a_box():
    """A robot placed deep inside a box is far from its four sides: the gap to them says
    nothing (7 of 200 trials of scenario=obstacles started a robot in the crate, stuck
    there for the whole trial). A box over much of the start box, and the shipped crate."""
    for extra, trials in ((["scenario.boxes=[[2.0,1.5,6.0,4.5]]"], 30), (["scenario=obstacles"], 200)):
        cfg = config.compose_one(extra)
        b = swarmvec.batch.make_batch([cfg], trials, 0)
        x, y = b.state.x, b.state.y
        rr = cfg["robot"]["radius_m"]
        for x0, y0, x1, y1 in cfg["scenario"]["boxes"]:  # the gap to the solid box
            dx = np.maximum(np.maximum(x0 - x, x - x1), 0.0)
            dy = np.maximum(np.maximum(y0 - y, y - y1), 0.0)
            gap = np.hypot(dx, dy)
            assert gap.min() >= rr, extra


def test_inside_closed_against_a_twin():
    """geometry.inside_closed against the plain rule: inside a box, or inside the closed
    triangle; the open wall (three sides of a square, not closed) encloses nothing."""
    from swarmvec import geometry as G

    box = [(2.0, 2.0, 4.0, 2.0), (4.0, 2.0, 4.0, 3.0), (4.0, 3.0, 2.0, 3.0), (2.0, 3.0, 2.0, 2.0)]
    wall = [(6.0, 1.0, 8.0, 1.0), (8.0, 1.0, 8.0, 3.0), (8.0, 3.0, 6.0, 3.0)]
    tri = [(9.0, 5.0, 12.0, 5.0), (12.0, 5.0, 9.0, 8.0), (9.0, 8.0, 9.0, 5.0)]
    seg = np.array(wall + box + tri, float)
    rng = np.random.default_rng(4)
    pts = rng.uniform([0.0, 0.0], [14.0, 10.0], size=(4000, 2))
    in_box = (2 < pts[:, 0]) & (pts[:, 0] < 4) & (2 < pts[:, 1]) & (pts[:, 1] < 3)
    in_tri = (pts[:, 0] > 9) & (pts[:, 1] > 5) & (pts[:, 0] + pts[:, 1] < 17)
    got = np.array([G.inside_closed(seg, len(seg), px, py) for px, py in pts])
    assert in_box.sum() > 20 and in_tri.sum() > 50
    np.testing.assert_array_equal(got, in_box | in_tri)
    assert not G.inside_closed(seg, 3, 7.0, 2.0)  # inside the open wall's three sides


def _seg_dist(px, py, s) -> float:
    p, q, c = np.array(s[:2]), np.array(s[2:]), np.array([px, py])
    t = np.clip((c - p) @ (q - p) / ((q - p) @ (q - p)), 0.0, 1.0)
    return float(np.linalg.norm(c - (p + t * (q - p))))


# ---------------------------------------------------------------------------- users' scenarios

USER = """# @package _global_
scenario:
  name: mine
  discs: [[5, 8, 0.4]]              # whole numbers are numbers too
  segments: [[9.0, 2.0, 9.0, 5.0]]
n_robots: 6
"""


@pytest.fixture
def user_dir(tmp_path):
    d = tmp_path / "myconf"
    (d / "scenario").mkdir(parents=True)
    (d / "scenario" / "mine.yaml").write_text(USER)
    return d


def test_a_users_scenario_from_hydra_searchpath(user_dir):
    plan = config.expand([f"hydra.searchpath=[file://{user_dir}]", "scenario=thesis,mine"])
    assert [p.grid["scenario"] for p in plan.points] == ["thesis", "mine"]
    mine = plan.points[1].config
    assert mine["n_robots"] == 6 and mine["scenario"]["discs"] == [[5.0, 8.0, 0.4]]
    assert P.build_point(mine).scenario.n_seg == 1
    with pytest.raises(ConfigError, match="scenario=mine: no such option"):
        config.expand(["scenario=mine"])


def test_a_users_scenario_from_config_dir_runs(user_dir, tmp_path, capsys):
    out = tmp_path / "run"
    rc = sweep_cli.main(
        [
            "--config-dir",
            str(user_dir),
            "scenario=mine",
            "trials=1",
            "sim.max_steps=300",
            "quiet=true",
            f"out={out}",
        ]
    )
    assert rc == 0, capsys.readouterr().err
    import pandas as pd

    t = pd.read_parquet(out / "trials.parquet")
    assert len(t) == 1 and t["n_robots"].tolist() == [6]


# ---------------------------------------------------------------------------- bad scenarios

BAD = {
    "unknown scenario": (["scenario=moon"], "scenario=moon: no such option; available: "),
    "outside the arena": (["scenario.discs=[[13.9,5.0,0.3]]"], "scenario.discs[0]=[13.9, 5.0, 0.3]: leaves"),
    "segment outside": (["scenario.segments=[[1.0,1.0,15.0,1.0]]"], "scenario.segments[0]: leaves"),
    "malformed disc": (
        ["scenario.discs=[[1.0,2.0]]"],
        "scenario.discs[0]=[1.0, 2.0]: must be [x, y, radius]",
    ),
    "empty box": (
        ["scenario.boxes=[[3.0,3.0,2.0,4.0]]"],
        "scenario.boxes[0]=[3.0, 3.0, 2.0, 4.0]: must have",
    ),
    "zero segment": (["scenario.segments=[[2.0,2.0,2.0,2.0]]"], "scenario.segments[0]: its end points"),
    "over the prey": (["scenario.discs=[[11.0,7.0,0.3]]"], "scenario.discs[0]: overlaps the prey"),
    "box round the prey": (["scenario.boxes=[[10.0,6.0,13.0,9.0]]"], "scenario.boxes[0]: covers the prey"),
    "box round the nest": (["scenario.boxes=[[0.5,0.5,2.0,2.0]]"], "scenario.boxes[0]: covers the nest"),
    "nest outside": (["arena.nest_x_m=20"], "the nest must lie inside the 14.0 x 10.0 m arena"),
    "not a list": (["scenario.discs=3"], "scenario.discs"),
    "too many": (["scenario.discs=[" + ",".join(["[3.0,8.0,0.1]"] * 17) + "]"], "at most 16"),
    "no such dir": (["--config-dir", "/nonexistent/dir"], "--config-dir /nonexistent/dir: no such"),
}


@pytest.mark.parametrize("case", list(BAD))
def test_a_bad_scenario_is_one_line_exit_2(case, tmp_path, capsys):
    args, fragment = BAD[case]
    out = tmp_path / "o"
    rc = sweep_cli.main([*args, "trials=1", "quiet=true", f"out={out}"])
    cap = capsys.readouterr()
    lines = cap.err.strip().splitlines()
    assert rc == 2 and len(lines) == 1, cap.err
    assert lines[0].startswith("swarmvec.sweep: error: ") and fragment in lines[0], lines[0]
    assert cap.out == "" and not out.exists()
