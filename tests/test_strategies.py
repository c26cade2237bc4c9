"""Strategies as data (conf/strategy/*.yaml): the vocabulary, the compiler's checks, a
user's own strategy from --config-dir, sweeping strategies, and the thesis's results
unchanged by the move to a file."""

from __future__ import annotations

import copy
import hashlib
import json
import shlex
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from conftest import BD77477_CONSTANTS, compose

import swarmvec
from swarmvec import batch, config, engine, strategies
from swarmvec import vocabulary as V
from swarmvec.errors import ConfigError
from swarmvec.world import wrap

ROOT = Path(__file__).resolve().parent.parent
SHIPPED = sorted(p.stem for p in (ROOT / "conf" / "strategy").glob("*.yaml"))


# ---- the vocabulary ------------------------------------------------------------------


def test_every_registered_name_has_its_constant():
    for i, name in enumerate(V.EVENT_NAMES):
        assert getattr(V, "EV_" + name.upper()) == i, name
    for i, name in enumerate(V.ACTION_NAMES):
        assert getattr(V, "A_" + name.upper()) == i, name
    assert V.N_EVENTS == len(V.EVENTS) < 63  # bits of one int64 mask
    assert len(set(V.EVENT_NAMES)) == V.N_EVENTS and len(set(V.ACTION_NAMES)) == V.N_ACTIONS


def test_the_docs_describe_every_event_and_action():
    doc = (ROOT / "docs" / "strategies.md").read_text()
    for name in V.EVENT_NAMES + V.ACTION_NAMES:
        assert f"`{name}`" in doc, name


@pytest.mark.parametrize("name", SHIPPED)
def test_every_shipped_strategy_compiles_and_is_checked(name):
    for recruit in (False, True):
        st = config.load_strategy(name, recruit)
        assert st.names[0] == compose(f"strategy={name}")["strategy"].get("start", st.names[0])
        assert np.all(st.trans_next < st.n_states)


# ---- the compiler's checks -------------------------------------------------------------


def spec(**states):
    return {"start": next(iter(states)), "states": states}


WALK = {"action": "walk", "led": "off", "transitions": [{"prey_seen": "push"}]}
PUSH = {"action": "push", "led": "white", "pusher": True, "transitions": [{"prey_lost": "walk"}]}

BAD = [
    (
        spec(walk={**WALK, "action": "fly"}, push=PUSH),
        "strategy: state walk: action='fly': unknown; actions: walk, avoid, approach",
    ),
    (
        spec(walk={**WALK, "led": "green"}, push=PUSH),
        "strategy: state walk: led='green': unknown; LEDs: off, white, purple, recruiter, flagged",
    ),
    (
        spec(walk={**WALK, "transitions": [{"prey_smelt": "push"}]}, push=PUSH),
        "strategy: state walk: event 'prey_smelt': unknown; events: prey_lost, timeout",
    ),
    (
        spec(walk={**WALK, "transitions": [{"prey_seen": "carry"}]}, push=PUSH),
        "strategy: state walk: prey_seen -> 'carry': no such state; states: walk, push",
    ),
    (
        spec(walk=WALK, push={**PUSH, "transitions": []}),
        "strategy: state push: a dead end (no transition to another state with recruit=off)",
    ),
    (
        spec(
            walk=WALK,
            push=PUSH,
            wait={"action": "wait", "transitions": [{"timeout": "walk"}], "timeout": 2.0},
        ),
        "strategy: state wait: unreachable from the start state walk",
    ),
    (
        spec(walk={**WALK, "transitions": [{"timeout": "push"}]}, push=PUSH),
        "strategy: state walk: a timeout transition needs the state's `timeout`",
    ),
    (
        spec(walk={**WALK, "timeout": 3.0}, push=PUSH),
        "strategy: state walk: has a timeout but no `timeout: next_state` transition",
    ),
    (
        spec(
            walk={**WALK, "timeout": "controller.walk.speed", "transitions": [{"timeout": "push"}]}, push=PUSH
        ),
        "strategy: state walk: timeout='controller.walk.speed': not a config key in seconds; allowed: ",
    ),
    (
        spec(walk={**WALK, "flags": ["sticky"]}, push=PUSH),
        "strategy: state walk: flag 'sticky': unknown; flags: recruit_done, flagged",
    ),
    (
        spec(walk={**WALK, "colour": "off"}, push=PUSH),
        "strategy: state walk: unknown key 'colour'; allowed: action, led, timeout",
    ),
    (
        spec(walk={**WALK, "transitions": [{"prey_seen": "push"}, {"prey_seen": "walk"}]}, push=PUSH),
        "strategy: state walk: event prey_seen listed twice",
    ),
    (
        {"start": "push", "states": {"walk": WALK, "push": PUSH}},
        "strategy: start='push': the start state must be listed first",
    ),
    (
        {"states": {"walk": WALK, "push": PUSH}, "alpha": "gps"},
        "strategy: alpha='gps': unknown; allowed: odometry, beacon",
    ),
    (
        {"states": {"walk": WALK, "push": PUSH}, "name": "x"},
        "strategy: unknown key 'name'; allowed: about, cite, start, alpha, states",
    ),
]


@pytest.mark.parametrize("bad,msg", BAD)
def test_a_bad_strategy_is_rejected_with_one_line_naming_it(bad, msg):
    with pytest.raises(strategies.StrategyError) as e:
        strategies.check(bad, config.TIMEOUT_KEYS)
    assert str(e.value).startswith(msg) and "\n" not in str(e.value)


def test_recruit_conditions_select_transitions_and_reachability_counts_both():
    s = spec(
        walk={
            **WALK,
            "transitions": [{"prey_seen": "push", "recruit": False}, {"prey_seen": "wait", "recruit": True}],
        },
        push=PUSH,
        wait={"action": "wait", "timeout": 1.0, "transitions": [{"timeout": "push"}]},
    )
    strategies.check(s)  # wait is reachable with recruit on only: allowed
    off, on = (strategies.compile_strategy(s, r) for r in (False, True))
    assert off.next_state(0, V.EV_PREY_SEEN) == 1 and on.next_state(0, V.EV_PREY_SEEN) == 2
    assert off.reachable() == {0, 1} and on.reachable() == {0, 1, 2}


def test_transitions_keep_the_order_the_file_gives():
    s = spec(
        walk={**WALK, "transitions": [{"obstacle": "push"}, {"prey_seen": "walk2"}]},
        walk2={**WALK, "transitions": [{"prey_seen": "push"}]},
        push=PUSH,
    )
    st = strategies.compile_strategy(s, True)
    assert list(st.trans_event[0, :2]) == [V.EV_OBSTACLE, V.EV_PREY_SEEN]
    both = (1 << V.EV_OBSTACLE) | (1 << V.EV_PREY_SEEN)
    from swarmvec import fsm

    assert fsm.transition(0, both, st.trans_event, st.trans_next) == st.index("push")


# ---- from the command line: a user's own directory, sweeps, bad input ------------------

MINE = """\
# a user's strategy: approach the prey and push, nothing else
start: search
states:
  search:
    action: walk
    led: off
    transitions:
      - prey_seen: go
      - obstacle: dodge
  dodge:
    action: avoid
    timeout: 0.5
    transitions:
      - timeout: search
  go:
    action: approach
    led: white
    transitions:
      - prey_lost: search
      - prey_near: shove
  shove:
    action: push
    led: white
    pusher: true
    transitions:
      - prey_lost: search
"""


@pytest.fixture()
def user_dir(tmp_path):
    d = tmp_path / "myconf"
    (d / "strategy").mkdir(parents=True)
    (d / "strategy" / "mine.yaml").write_text(MINE)
    return d


def test_a_users_strategy_from_their_config_dir_composes_and_runs(user_dir):
    with config.config_dirs([user_dir]):
        plan = config.expand(["strategy=mine,thesis", "sim.max_steps=300", "prey.x_m=8.4", "prey.y_m=3.0"])
    assert [p.grid["strategy"] for p in plan.points] == ["mine", "thesis"]
    b = batch.make_batch([p.config for p in plan.points], 2, 0)
    batch.run(b)
    assert b.strategies[0].names == ("search", "dodge", "go", "shove")
    assert b.state.occupancy.shape[1] == 10  # the batch's widest strategy
    assert b.state.occupancy[b.point == 0][:, 4:].sum() == 0
    from swarmvec import manifest

    rerun = manifest.rerun_command(plan, {"trials": 2, "seed": 0, "record": "prey"})
    assert rerun.startswith(f"python -m swarmvec.sweep --config-dir {user_dir.resolve()} strategy=mine")


def test_the_sweep_command_takes_a_config_dir_and_writes_each_strategys_states(user_dir, tmp_path):
    out = tmp_path / "run"
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "swarmvec.sweep",
            "--config-dir",
            str(user_dir),
            "strategy=mine,random_walk",
            "trials=2",
            "sim.max_steps=200",
            "quiet=true",
            f"out={out}",
        ],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert r.returncode == 0, r.stderr
    t = pd.read_parquet(out / "trials.parquet")
    occ = [c for c in t.columns if c.startswith("occ_")]
    assert occ == ["occ_search", "occ_dodge", "occ_go", "occ_shove", "occ_walk", "occ_avoid"]
    mine, rw = t[t["strategy"] == "mine"], t[t["strategy"] == "random_walk"]
    assert len(mine) == len(rw) == 2
    assert np.allclose(mine[occ[:4]].sum(axis=1), 1.0) and (mine[["occ_walk", "occ_avoid"]] == 0).all().all()
    assert np.allclose(rw[["occ_walk", "occ_avoid"]].sum(axis=1), 1.0) and (rw[occ[:4]] == 0).all().all()


@pytest.mark.slow
def test_multirun_takes_the_config_dir_too(user_dir, tmp_path):
    out = tmp_path / "mr"
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "swarmvec.sweep",
            "-m",
            "--config-dir",
            str(user_dir),
            "strategy=mine,thesis",
            "trials=1",
            "sim.max_steps=100",
            "quiet=true",
            f"out={out}",
        ],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert r.returncode == 0, r.stderr
    occ = [c for c in pd.read_parquet(out / "0" / "trials.parquet").columns if c.startswith("occ_")]
    assert occ == ["occ_search", "occ_dodge", "occ_go", "occ_shove"]
    # the job's re-run line composes with the directory too (it was left out: strategy=mine
    # was then no such file) and repeats the job
    rerun = json.loads((out / "0" / "manifest.json").read_text())["rerun"]
    head = f"python -m swarmvec.sweep --config-dir {user_dir.resolve()} 'strategy=choice(mine)' "
    assert rerun.startswith(head), rerun
    again = tmp_path / "again"
    cmd = [sys.executable, "-m", "swarmvec.sweep", *shlex.split(rerun)[3:], "quiet=true", f"out={again}"]
    r = subprocess.run(cmd, capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    job = pd.read_parquet(out / "0" / "trials.parquet")
    pd.testing.assert_frame_equal(pd.read_parquet(again / "trials.parquet"), job, check_exact=True)


def test_a_bad_user_strategy_exits_2_with_one_line(user_dir, tmp_path):
    (user_dir / "strategy" / "broken.yaml").write_text(MINE.replace("action: push", "action: shove"))
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "swarmvec.sweep",
            "--config-dir",
            str(user_dir),
            "strategy=broken",
            "trials=1",
            f"out={tmp_path / 'x'}",
        ],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert r.returncode == 2
    assert r.stderr.strip().count("\n") == 0
    assert "state shove: action='shove': unknown; actions: walk, avoid" in r.stderr
    assert not (tmp_path / "x").exists()


def test_a_missing_config_dir_is_a_usage_error(tmp_path):
    with pytest.raises(ConfigError, match="--config-dir .*nowhere: no such directory"):
        with config.config_dirs([tmp_path / "nowhere"]):
            pass


def test_a_config_dir_left_out_before_a_setting_says_so(tmp_path, monkeypatch):
    """--config-dir trials=1 (the directory left out): the setting taken for a directory
    was "no such directory" alone; the line says it reads as a setting."""
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ConfigError) as e:
        with config.config_dirs(["trials=1"]):
            pass
    assert str(e.value) == (
        f"--config-dir {tmp_path / 'trials=1'}: no such directory; it reads as a KEY=VALUE "
        f"setting: give the directory after --config-dir"
    )


def test_a_config_dir_that_is_a_file_is_said_to_be_one(tmp_path):
    """It said "no such directory" of a path that exists, as a file."""
    (tmp_path / "trials.parquet").write_text("x")
    with pytest.raises(ConfigError, match=r"--config-dir .*trials\.parquet: a file, not a directory$"):
        with config.config_dirs([tmp_path / "trials.parquet"]):
            pass


# ---- the thesis strategy's results are those of the engine before strategy files ----


def frame_digest(df: pd.DataFrame) -> str:
    """experiments/digest.py's digest of a table (every column's name, dtype and bytes)."""
    h = hashlib.sha256()
    for name in df.columns:
        a = df[name].to_numpy()
        h.update(f"{name}:{df[name].dtype}:{a.shape}".encode())
        h.update(a.tobytes() if a.dtype.kind != "O" else "\x00".join(map(str, a)).encode())
    return h.hexdigest()


# measured at bd77477, the engine's last commit with the strategies in Python
# (/tmp: git archive bd77477, then this grid through its swarmvec.run)
PINNED = {
    "trials": "06df327fa23013265f460526be9c2584d7ece4e327964f4a9ba77b93b569fc07",
    "trajectories": "a46e9ab6e757f4a2f80f9141369d301e54bcc98ca3bef916b9d626bb85e01d6b",
}


@pytest.mark.slow
def test_the_thesis_strategy_file_gives_the_results_of_the_python_tables():
    """The default sweep's grid (prey_mass=3,4.5 recruit=on,off), the prey beside the start
    box so that robots find, circle, wait, recruit and push within the 30 s run."""
    tr, traj = swarmvec.run(
        [
            "prey_mass=3,4.5",
            "recruit=on,off",
            "sim.max_steps=3000",
            "prey.x_m=8.4",
            "prey.y_m=3.0",
            *BD77477_CONSTANTS,
        ],
        trials=3,
        seed=0,
    )
    assert tr["recruitments"].sum() > 0 and tr["occ_push"].sum() > 0
    assert frame_digest(tr) == PINNED["trials"]
    assert (traj.pop("prey_th_rad") == 0.0).all()  # a later column (the disc's angle: 0)
    assert frame_digest(traj) == PINNED["trajectories"]


def test_a_strategy_sweep_puts_unpadded_names_in_the_robot_table():
    cfgs = [
        compose("strategy=random_walk", "sim.max_steps=20", "n_robots=2"),
        compose("sim.max_steps=20", "n_robots=2"),
    ]
    b = batch.run(batch.make_batch(cfgs, 1, 0, record_robots=True))
    from swarmvec import tables

    rob = tables.robots(b)
    assert set(rob[rob["point"] == 0]["state"]) <= {"walk", "avoid"}
    assert set(rob[rob["point"] == 1]["state"]) <= set(b.strategies[1].names)
    assert not any(s.startswith("_unused") for s in rob["state"])
    assert copy.deepcopy(b.strategies[0]).names == ("walk", "avoid")


# ---- behaviour scenarios of the strategies beyond the thesis's -------------------------


def scene(strategy, where, mass, *ov, odo_error=(0.0, 0.0, 0.0), steps=20000, off_deg=0.0):
    """A one-robot batch with the robot `where` ("behind": 1.25 m centre to centre on the far
    side of the prey from the nest, "front": between prey and nest), facing the prey, in
    state 0 of `strategy`; odo_error: its odometry's error (m, m, rad); off_deg: the robot
    placed that far round the prey (counter-clockwise) from there."""
    c = compose(f"strategy={strategy}", "n_robots=1", f"prey_mass={mass}", f"sim.max_steps={steps}", *ov)
    b = batch.make_batch([c], 1, 0, record_robots=True)
    p = b.params.point[0]
    px, py, nx, ny = p.prey.x_m, p.prey.y_m, p.arena.nest_x_m, p.arena.nest_y_m
    u = np.array([px - nx, py - ny]) / np.hypot(px - nx, py - ny)
    t = np.radians(off_deg)
    u = np.array([np.cos(t) * u[0] - np.sin(t) * u[1], np.sin(t) * u[0] + np.cos(t) * u[1]])
    side = 1.0 if where == "behind" else -1.0
    x, y = px + side * 1.25 * u[0], py + side * 1.25 * u[1]
    phi = np.arctan2(-side * u[1], -side * u[0])
    st = b.state
    for arr, v in (
        (st.x, x),
        (st.y, y),
        (st.phi, phi),
        (st.x_est, x + odo_error[0]),
        (st.y_est, y + odo_error[1]),
        (st.phi_est, phi + odo_error[2]),
        (st.walk_heading, phi + odo_error[2]),
        (st.anchor_x, x + odo_error[0]),
        (st.anchor_y, y + odo_error[1]),
    ):
        arr[0, 0] = v
    return b


def advance(b, seconds):
    """Run to `seconds`; (state names per record, the prey's distance to the nest then)."""
    p = b.params.point[0]
    steps = int(round(seconds / p.sim.dt_s))
    engine.advance(b.params, b.state, b.rec, b.point, b.seeds, steps)
    n = steps // int(p.sim.record_every) + 1
    names = np.array(b.strategies[0].names)[b.rec.robot_state[0, :n, 0]]
    return names, float(np.hypot(b.state.prey_x[0] - p.arena.nest_x_m, b.state.prey_y[0] - p.arena.nest_y_m))


def nest_dist0(b):
    p = b.params.point[0]
    return float(np.hypot(p.prey.x_m - p.arena.nest_x_m, p.prey.y_m - p.arena.nest_y_m))


def test_occlusion_pushes_at_once_where_the_prey_hides_the_goal():
    b = scene("occlusion", "behind", 1.0)
    names, d = advance(b, 20.0)
    assert names[20] == "push" and set(names[20:]) == {"push"}  # from 2 s on, only pushing
    assert d < nest_dist0(b) - 1.0  # towards the nest


def test_occlusion_goes_round_a_prey_that_does_not_hide_the_goal():
    b = scene("occlusion", "front", 1.0)
    names, d = advance(b, 60.0)
    first_push = int(np.argmax(names == "push"))
    assert names[first_push] == "push" and "circle" in set(names[:first_push])
    # it pushed only once round the back: there, the prey hides the nest
    p = b.params.point[0]
    u = np.array([p.prey.x_m - p.arena.nest_x_m, p.prey.y_m - p.arena.nest_y_m]) / nest_dist0(b)
    rx, ry = b.rec.robot_x[0, first_push, 0], b.rec.robot_y[0, first_push, 0]
    assert (rx - p.prey.x_m) * u[0] + (ry - p.prey.y_m) * u[1] > 0.5
    assert d < nest_dist0(b) - 0.5


def test_occlusion_needs_no_odometry_but_the_thesis_does():
    """The robot's odometry believes it is 3 m off and turned 90 degrees: the occlusion
    robot, seeing the goal itself, still pushes the prey home; the thesis's robot, whose
    alpha comes from that estimate, does not push it there in the same time."""
    wrong = (3.0, -3.0, np.pi / 2)
    occ = scene("occlusion", "behind", 1.0, odo_error=wrong)
    _, d_occ = advance(occ, 20.0)
    th = scene("thesis", "behind", 1.0, "recruit=off", odo_error=wrong)
    _, d_th = advance(th, 20.0)
    assert d_occ < nest_dist0(occ) - 1.0
    assert d_th > d_occ + 0.5


def test_alpha_from_the_prey_makes_a_robot_near_the_nest_circle_to_the_prey_nest_line():
    """The prey 2.3 m from the nest, the robot touching it 60 deg round from the prey-nest
    line: alpha from the robot's own position (the thesis) reads 40 deg, under the 51.4 deg
    of "behind", so it pushes at once, 60 deg off the line; from the prey's estimated centre
    (controller.prepare.alpha_from=prey) it reads 60 deg, so the robot circles first and
    pushes from within 51.4 deg of the line. The behind window is held at 51.4 deg (a previous
    fit's) so that 60 deg lies outside it by more than the camera's noise."""
    near = ("recruit=off", "prey.x_m=3.2", "prey.y_m=2.4", "controller.prepare.alpha_behind_deg=51.4")
    first, off = {}, {}
    for origin in ("robot", "prey"):
        b = scene("thesis", "behind", 3.0, *near, f"controller.prepare.alpha_from={origin}", off_deg=60.0)
        names, _ = advance(b, 4.0)
        k = int(np.argmax(names == "push"))
        assert names[k] == "push", origin
        p = b.params.point[0]
        # the robot's angle round the prey from the prey-nest line's far side, when it pushes
        away = np.arctan2(p.prey.y_m - p.arena.nest_y_m, p.prey.x_m - p.arena.nest_x_m)
        at = np.arctan2(b.rec.robot_y[0, k, 0] - p.prey.y_m, b.rec.robot_x[0, k, 0] - p.prey.x_m)
        first[origin], off[origin] = k, abs(np.degrees(wrap(at - away)))
    p = b.params.point[0]
    assert first["robot"] == 1 and off["robot"] == pytest.approx(60.0, abs=1.0)  # 0.1 s records
    # circled for half a second or more, and pushed once the camera's (noisy) alpha fell under
    # 51.4 deg: at most two standard deviations of its bearing noise early (54.7 deg here)
    early = np.degrees(p.controller.prepare.alpha_behind_rad + 2 * p.sensors.camera.bearing_noise_rad)
    assert first["prey"] >= 5 and off["prey"] < early < 60.0


def _entered(names, *seq):
    """Indices at which names enters each state of `seq`, in that order (raises if not)."""
    out, k = [], 0
    for s in seq:
        hit = np.flatnonzero((names[k:] == s) & (np.r_[[None], names[k:][:-1]] != s))
        assert len(hit), f"never entered {s} after {out}"
        k += int(hit[0])
        out.append(k)
    return out


def test_stagnation_realigns_then_repositions_when_the_prey_does_not_move():
    # 3 kg: friction 35 N, one robot pushes 23.3 N. No slide along the rim: a robot sliding
    # towards alpha = 0 makes progress of its own, which delays the stall by the slide's time
    b = scene("stagnation", "behind", 3.0, "controller.transport.slide_gain=0")
    names, d = advance(b, 40.0)
    push, realign, again, repos = _entered(names, "push", "realign", "push_again", "reposition")
    # then it turns away, leaves, comes back and pushes again
    left = repos + int(np.argmax(names[repos:] != "reposition"))
    assert names[left] == "turn_away" and "push" in set(names[left:])
    ctl = b.params.point[0].controller
    every = 0.1  # s per record
    assert ctl.stagnation.stall_s <= (realign - push) * every <= ctl.stagnation.stall_s + 0.5
    assert (again - realign) * every == pytest.approx(ctl.stagnation.realign_s, abs=0.15)
    # stalled again: 5 s without progress once it is back on the rim (closing the gap the
    # circling left counts as progress)
    assert ctl.stagnation.stall_s <= (repos - again) * every <= ctl.stagnation.stall_s + 1.5
    assert (left - repos) * every == pytest.approx(ctl.stagnation.reposition_s, abs=0.15)
    assert abs(d - nest_dist0(b)) < 0.05  # the prey never moved


def _round_the_prey_deg(b, k):
    """The robot's angle round the prey's centre at record k (degrees)."""
    rec = b.rec
    return np.degrees(
        np.arctan2(rec.robot_y[0, k, 0] - rec.prey_y[0, k], rec.robot_x[0, k, 0] - rec.prey_x[0, k])
    )


def test_stagnation_repositioning_brings_the_robot_back_somewhere_else():
    """After repositioning, the robot's next push is at another place round the prey: more
    than a robot's width (19 deg seen from the prey's centre) from where it left. Backing off
    alone left the prey in the camera's view and brought it back to the same spot (0.0 deg)."""
    b = scene("stagnation", "behind", 3.0, "controller.transport.slide_gain=0")
    names, _ = advance(b, 40.0)
    (repos,) = _entered(names, "reposition")
    pushing = np.isin(names, ("push", "push_again"))
    back = repos + int(np.argmax(pushing[repos:]))
    assert pushing[back], "never pushed again"
    moved = abs(np.degrees(wrap(np.radians(_round_the_prey_deg(b, back) - _round_the_prey_deg(b, repos)))))
    assert moved > 20.0, moved
    # out of the prey's camera range on the way (1 m from the rim; the robot's centre)
    p = b.params.point[0]
    rec = b.rec
    dist = np.hypot(
        rec.robot_x[0, repos:back, 0] - rec.prey_x[0, repos:back],
        rec.robot_y[0, repos:back, 0] - rec.prey_y[0, repos:back],
    )
    assert dist.max() - p.prey.radius_m > p.sensors.camera.range_m
    # turn away, leave along the rim and come back: the states in between, in that order
    between = [n for i, n in enumerate(names[repos:back]) if i == 0 or names[repos + i - 1] != n]
    assert between[:3] == ["reposition", "turn_away", "leave"], between


def test_stagnation_repositioning_ignores_the_prey_until_it_comes_back():
    """From reposition until come_back no state reacts to the prey (so a robot that still sees
    it does not turn straight back to the spot it left), and each has a time limit, so the
    detour is bounded; come_back approaches the prey once in view, or searches after its own."""
    prey_events = {
        V.EV_PREY_SEEN,
        V.EV_PREY_NEAR,
        V.EV_PREY_LOST,
        V.EV_ALIGN_LOST,
        V.EV_BEHIND_FREE,
        V.EV_BEHIND_ASSIGNED,
        V.EV_BEHIND_FREE_DONE,
        V.EV_BEHIND_PAIR,
        V.EV_GOAL_OCCLUDED,
        V.EV_GOAL_VISIBLE,
    }
    for recruit in (False, True):
        st = config.load_strategy("stagnation", recruit)
        back = st.index("come_back") if "come_back" in st.names else -1
        detour, todo = set(), [st.index("reposition")]
        while todo:
            s = todo.pop()
            if s in detour or s == back:
                continue
            detour.add(s)
            events = [int(e) for e in st.trans_event[s] if e >= 0]
            assert not prey_events & set(events), st.names[s]
            assert st.timeout_key[s] is not None and V.EV_TIMEOUT in events, st.names[s]
            todo += [int(t) for t in st.trans_next[s] if t >= 0]
        assert {st.names[s] for s in detour} == {"reposition", "turn_away", "leave", "dodge"}
        assert st.next_state(back, V.EV_PREY_SEEN) == st.index("approach")
        assert st.next_state(back, V.EV_TIMEOUT) == st.index("walk")


def test_stagnation_leaves_a_robot_alone_while_the_prey_moves():
    b = scene("stagnation", "behind", 1.0)
    names, d = advance(b, 30.0)
    assert "push" in set(names) and not {"realign", "push_again", "reposition"} & set(names)
    assert d < nest_dist0(b) - 1.5


def test_decide_to_recruit_recruits_when_pushing_alone_does_not_move_the_prey():
    b = scene("decide_recruit", "behind", 3.0)
    names, _ = advance(b, 15.0)
    push, out = _entered(names, "push_first", "recruit_out")
    stall = b.params.point[0].controller.stagnation.stall_s
    assert stall <= (out - push) * 0.1 <= stall + 0.5
    assert b.state.entries[0, b.strategies[0].index("recruit_out")] == 1


def test_decide_to_recruit_does_not_recruit_when_the_prey_moves():
    b = scene("decide_recruit", "behind", 1.0)
    names, d = advance(b, 30.0)
    assert "push_first" in set(names) and not {"recruit_out", "recruit_back"} & set(names)
    assert d < nest_dist0(b) - 1.5


def test_decide_to_recruit_with_recruit_off_keeps_pushing():
    b = scene("decide_recruit", "behind", 3.0, "recruit=off")
    names, _ = advance(b, 15.0)
    assert set(names[20:]) == {"push_first"}


def test_stalled_alone_needs_no_white_robot_near(phys):
    from swarmvec import camera as C
    from swarmvec import fsm

    cam = np.zeros(C.N_CF)
    still = int(np.ceil(phys.controller.stagnation.stall_s / phys.sim.dt_s))

    def names(c, s):
        ev = fsm.events(c, 0.0, 0.0, 0, 0, 0, 0, 0, 0, 5.0, 5.0, 0.0, -1.0, s, phys)
        return {V.EVENT_NAMES[k] for k in range(V.N_EVENTS) if (ev >> k) & 1}

    assert {"stalled", "stalled_alone"} <= names(cam, still)
    assert not {"stalled", "stalled_alone"} & names(cam, still - 1)
    assert not {"stalled", "stalled_alone"} & names(cam, -1)  # not tracked
    cam[C.CF_WHITE_NEAR] = 1.0
    assert "stalled" in names(cam, still) and "stalled_alone" not in names(cam, still)


# ---- experiments/compare_strategies.py: the pairing ----------------------------------


def test_the_comparison_pairs_arms_by_seed(monkeypatch):
    monkeypatch.syspath_prepend(str(ROOT / "experiments"))
    import compare_strategies as cs

    rows = []
    times = {"thesis": [100.0, 200.0, np.nan, 150.0], "fast": [90.0, 170.0, 120.0, np.nan]}
    for arm, ts in times.items():
        for seed, t in zip([7, 3, 9, 5], ts):
            rows.append(
                {
                    "arm": arm,
                    "scenario": "thesis",
                    "prey_mass": 3.0,
                    "seed": seed,
                    "success": bool(np.isfinite(t)),
                    "transport_time_s": t,
                    "recruitments": 0,
                    "mean_pushers": 2.0,
                }
            )
    t = pd.DataFrame(rows).sample(frac=1.0, random_state=1)  # order must not matter
    s = cs.summarise(t, "thesis").set_index("arm")
    fast = s.loc["fast"]
    assert (fast.successes, fast.trials) == (3, 4)
    assert fast.success_lo == pytest.approx(stats_wilson(3, 4)[0])
    # seeds 7 and 3 succeeded in both: differences -10 and -30
    assert fast.pairs_both_succeeded == 2 and fast.d_time_s == pytest.approx(-20.0)
    half = 12.706204736174707 * np.std([-10.0, -30.0], ddof=1) / np.sqrt(2)  # t(0.975, 1)
    assert fast.d_time_hi_s - fast.d_time_s == pytest.approx(half, rel=1e-6)
    # success differences per seed: 0, 0, +1, -1
    assert fast.d_success == pytest.approx(0.0)
    assert s.loc["thesis"].d_time_s == pytest.approx(0.0)
    text = cs.markdown(cs.summarise(t, "thesis"), "thesis", 4, 0)
    assert "| `fast` |" in text and "n = 2" in text


def stats_wilson(k, n):
    from swarmvec import stats

    return stats.wilson(k, n)


def test_the_comparison_runs_each_scenario_at_its_own_size_and_mass(monkeypatch, capsys, tmp_path):
    """--scenarios NAME:TRIALS sets a scenario's trials per cell; a scenario whose file sets
    prey_mass (large: 9 kg) runs at it, the others at --masses; bad items: one line, exit 2."""
    monkeypatch.syspath_prepend(str(ROOT / "experiments"))
    import compare_strategies as cs

    assert cs.own_mass("large") == 9.0 and cs.own_mass("polygon") is None
    calls = []

    def fake_run(ov, trials, seed, keep=None):
        calls.append((tuple(ov), trials))
        raise SystemExit(0)  # the overrides are all this test needs

    monkeypatch.setattr(cs, "run_arm", fake_run)
    for item, want in [("large:3", 3), ("polygon", 40)]:
        calls.clear()
        with pytest.raises(SystemExit):
            cs.main(["--scenarios", item, "--arms", "thesis", "--out", str(tmp_path)])
        ((ov, n),) = calls
        assert n == want and f"scenario={item.split(':')[0]}" in ov
        assert ("prey_mass=3,4.5" in ov) == (item == "polygon")
    for item, msg in [
        ("maze", "--scenarios maze: unknown scenario; known: "),
        ("large:0", "--scenarios large:0: trials must be"),
    ]:
        capsys.readouterr()
        assert cs.main(["--scenarios", item, "--out", str(tmp_path)]) == 2
        err = capsys.readouterr().err.strip()
        assert err.startswith(f"compare_strategies: error: {msg}") and "\n" not in err, err


def test_the_comparison_writes_outside_the_committed_study_unless_told(monkeypatch, tmp_path, capsys):
    """Without --out the comparison writes results/compare_strategies (as the study scripts
    write results/NAME), never into experiments/studies/compare_strategies; --out writes
    where it says, and table.md records the command that made it."""
    monkeypatch.syspath_prepend(str(ROOT / "experiments"))
    import compare_strategies as cs

    repo = tmp_path / "repo"  # stands in for the checkout: its committed study must stay alone
    monkeypatch.setattr(cs, "ROOT", repo)
    study = repo / "experiments" / "studies" / "compare_strategies"
    study.mkdir(parents=True)
    (study / "table.md").write_text("committed\n")
    rows = [
        {
            "arm": arm,
            "scenario": "thesis",
            "prey_mass": 3.0,
            "seed": seed,
            "success": True,
            "transport_time_s": 100.0 + seed + (5.0 if arm == "thesis_off" else 0.0),
            "recruitments": 0,
            "mean_pushers": 2.0,
        }
        for arm in ("thesis", "thesis_off")
        for seed in (1, 2, 3)
    ]
    monkeypatch.setattr(cs, "run_arms", lambda *a: pd.DataFrame(rows))
    work = tmp_path / "cwd"
    work.mkdir()
    monkeypatch.chdir(work)
    args = ["--arms", "thesis,thesis_off", "--trials", "3", "--masses", "3"]
    assert cs.main(args) == 0
    written = work / "results" / "compare_strategies"
    assert sorted(p.name for p in written.iterdir()) == [
        "figure.png",
        "summary.csv",
        "table.md",
        "trials.parquet",
    ]
    assert sorted(p.name for p in study.iterdir()) == ["table.md"]
    assert (study / "table.md").read_text() == "committed\n"
    assert cs.main([*args, "--out", str(study)]) == 0  # regenerating the study: said so
    assert (
        (study / "table.md")
        .read_text()
        .startswith(f"<!-- python experiments/compare_strategies.py {' '.join(args)} --out {study} -->")
    )
    assert "--out experiments/studies/compare_strategies" in cs.__doc__


def test_the_comparison_figure_draws_a_single_pair_without_an_interval(monkeypatch, tmp_path):
    """A paired difference over one seed has no t interval: the figure draws it hollow and
    says so, and an arm with none is left out; two or more pairs get their interval."""
    monkeypatch.syspath_prepend(str(ROOT / "experiments"))
    import compare_strategies as cs
    import matplotlib.pyplot as plt

    s = pd.read_csv(ROOT / "experiments" / "studies" / "compare_strategies" / "summary.csv")
    drawn = {}
    real_savefig = plt.Figure.savefig

    def grab(fig, *a, **k):
        drawn["fig"] = fig
        return real_savefig(fig, *a, **k)

    monkeypatch.setattr(plt.Figure, "savefig", grab)
    cs.figure(s, "thesis", tmp_path / "f.png")
    axes = drawn["fig"].axes
    cells = list(s.groupby(["scenario", "prey_mass"], sort=False))
    n_cols = len(cells)
    assert len(axes) == 3 * n_cols  # success, time, paired difference: rows of cells
    for j, (_, cell) in enumerate(cells):
        ax = axes[2 * n_cols + j]
        pairs = cell.loc[cell["arm"] != "thesis", "pairs_both_succeeded"].to_numpy()
        hollow = [ln for ln in ax.lines if ln.get_markerfacecolor() == "none"]
        n_hollow = sum(len(ln.get_xdata()) for ln in hollow)
        assert n_hollow == int((pairs == 1).sum())
        legend = ax.get_legend()
        assert (legend is not None) == bool((pairs == 1).any())
        if legend is not None:
            assert legend.get_texts()[0].get_text() == "one pair, no interval"
        bars = [c for c in ax.containers if hasattr(c, "lines")]
        n_bars = sum(len(c.lines[0].get_xdata()) for c in bars)
        assert n_bars == int((pairs >= 2).sum())
    assert (tmp_path / "f.png").stat().st_size > 10_000


PROG = "python experiments/compare_strategies.py"


def _refused(monkeypatch, capsys, tmp_path, args, run) -> str:
    """compare_strategies.main(args) with its run of an arm replaced by `run`: its stderr,
    once it has returned 2 and made no OUT."""
    monkeypatch.syspath_prepend(str(ROOT / "experiments"))
    import compare_strategies as cs

    monkeypatch.setattr(cs, "run_arm", run)
    out = tmp_path / "out"
    capsys.readouterr()
    try:
        code = cs.main([*args, "--out", str(out)])
    except SystemExit as e:  # argparse's own refusals (cli.ScriptParser) exit from parse_args
        code = e.code
    assert code == 2
    assert not out.exists()
    return capsys.readouterr().err


@pytest.mark.parametrize(
    "args, msg",
    [
        (["--trials", "0"], f"argument --trials: 0: must be a whole number >= 1 (see {PROG} --help)"),
        (["--seed", "-1"], f"argument --seed: -1: must be a whole number in [0, 2**63) (see {PROG} --help)"),
        (["--masses", "abc"], "--masses abc: abc is not a prey mass in kg"),
        (["--masses", "3,-1"], "--masses 3,-1: -1 is not a prey mass in kg"),
        (["--masses", "3,nan"], "--masses 3,nan: nan is not a prey mass in kg"),
        (["--arms", "thesis,occlusion,thesis"], "--arms thesis,occlusion,thesis: thesis is given twice"),
    ],
)
def test_the_comparison_refuses_bad_arguments_in_one_line_before_writing(
    monkeypatch, capsys, tmp_path, args, msg
):
    """A bad --trials, --seed or --masses, or an arm given twice, is one line on stderr naming
    the script and exit 2 before anything runs or is written. They were a traceback (exit 1) after OUT was
    made, or, for a repeated arm, an IndexError once every arm had run (its trials lost)."""

    def never(*a, **k):
        raise AssertionError("ran")

    assert _refused(monkeypatch, capsys, tmp_path, args, never) == f"compare_strategies: error: {msg}\n"


def test_the_comparison_says_what_the_simulator_refuses_in_one_line(monkeypatch, capsys, tmp_path):
    """A value the simulator refuses (swarmvec's ConfigError) is one line, exit 2, no OUT."""
    from swarmvec.errors import ConfigError

    def refuse(*a, **k):
        raise ConfigError("prey_mass=0.001: too light")

    err = _refused(monkeypatch, capsys, tmp_path, ["--masses", "0.001"], refuse)
    assert err == "compare_strategies: error: prey_mass=0.001: too light\n"


def test_an_interrupted_comparison_resumes_and_loses_nothing_computed(monkeypatch, capsys, tmp_path):
    """Ctrl-C after the first arm: one line, exit 130, and that arm's trials kept under
    OUT/runs; the same command then reads that arm back (it does not run it again), runs the
    other, and writes the tables an uninterrupted comparison writes, and OUT/runs is gone.
    Before, every trial was held in memory until the end: a Ctrl-C, or any failure, lost
    every arm already run."""
    monkeypatch.syspath_prepend(str(ROOT / "experiments"))
    import compare_strategies as cs

    args = ["--arms", "thesis,thesis_off", "--trials", "2", "--masses", "3"]
    real, found = cs.run_arm, []

    def first_only(ov, n, seed, keep=None):
        if found:
            raise KeyboardInterrupt
        return spy(ov, n, seed, keep)

    def spy(ov, n, seed, keep=None):
        got = real(ov, n, seed, keep)
        found.append(got[1])
        return got

    out = tmp_path / "cut"
    monkeypatch.setattr(cs, "run_arm", first_only)
    assert cs.main([*args, "--out", str(out)]) == 130
    err = capsys.readouterr().err.splitlines()
    assert err[-1] == (
        f"compare_strategies: interrupted; the finished trials are kept in {out / 'runs'}; "
        "run the same command to resume"
    )
    assert (out / "runs" / "thesis" / "thesis" / "manifest.json").is_file()
    assert not (out / "trials.parquet").exists()

    found.clear()
    monkeypatch.setattr(cs, "run_arm", spy)
    assert cs.main([*args, "--out", str(out)]) == 0
    assert found == [True, False]  # the first arm read back, the second run
    assert "thesis arena / thesis: 2 trials saved by an earlier run" in capsys.readouterr().err
    assert not (out / "runs").exists()
    assert cs.main([*args, "--out", str(tmp_path / "whole")]) == 0
    for name in ("trials.parquet", "summary.csv"):
        read = pd.read_parquet if name.endswith("parquet") else pd.read_csv
        pd.testing.assert_frame_equal(read(out / name), read(tmp_path / "whole" / name))


def test_a_comparison_over_runs_of_other_arguments_says_how_to_start_afresh(monkeypatch, capsys, tmp_path):
    """OUT/runs left by an interrupted comparison of other arguments (here 2 trials, now 3)
    is refused by swarmvec in one line, exit 2; the line says whose runs they are and how
    to start afresh (it named only the arm's own directory: "give a new directory")."""
    monkeypatch.syspath_prepend(str(ROOT / "experiments"))
    import compare_strategies as cs

    out = tmp_path / "out"
    cs.run_arm(cs.ARMS["thesis"] + ["prey_mass=3"], 2, 0, out / "runs" / "thesis" / "thesis")
    capsys.readouterr()
    assert cs.main(["--arms", "thesis", "--masses", "3", "--trials", "3", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("compare_strategies: error: out="), err
    assert f"delete {out / 'runs'} to start afresh, or give another --out" in err, err
    assert not (out / "trials.parquet").exists()
