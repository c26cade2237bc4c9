"""swarmvec's physics cross-checked against closed forms and an independent engine, pymunk
(Chipmunk2D): collisions, walls, a sliding prey, constant pushes below and above floor
friction, motor-driven columns and a wedge of robots behind the prey, a team pushing the
prey into a wall (scenarios, measures and tolerances: xcheck_scenarios.py), and whole
engine trials of teams too weak to move the prey.

swarmvec runs through xcheck_harness.py (the one place that calls its internals), pymunk
through pymunk_ref.py; `python experiments/crosscheck.py` prints every figure as a table.
"""

from __future__ import annotations

import numpy as np
import pytest
import xcheck_scenarios as S
from xcheck_world import Robot, Trajectory, World, jitter, pair_overlap, wall_penetration

# What the physics gets wrong, as strict expected failures (reason per check id): a fix
# turns them into XPASS, which strict=True reports as a failure, so each mark must then go.
# Empty since the contact solver of issue 9; see experiments/crosscheck_before.txt for
# what the old passes (impulses, then friction, then a position projection) got wrong.
FAILS_TODAY: dict[str, dict] = {"closed": {}, "pymunk": {}, "trial": {}}


def _params(kind: str) -> list:
    out = []
    for c in S.CHECKS:
        if (kind in ("closed", "reference") and c.closed is None) or (kind == "pymunk" and c.is_bound):
            continue
        reason = FAILS_TODAY.get(kind, {}).get(c.id)
        marks = [pytest.mark.xfail(strict=True, reason=reason)] if reason else []
        out.append(pytest.param(c, id=c.id, marks=marks))
    return out


def test_every_expected_failure_names_a_check():
    ids = {c.id for c in S.CHECKS}
    for kind in ("closed", "pymunk"):
        assert set(FAILS_TODAY[kind]) <= ids, set(FAILS_TODAY[kind]) - ids
    assert set(FAILS_TODAY["trial"]) <= set(S.weak_teams())


def _say(check, got, want, tol) -> str:
    return f"{check.id}: {got:.6g} {check.unit}, want {want:.6g} within {tol} ({check.why})"


@pytest.mark.parametrize("check", _params("closed"))
def test_swarmvec_against_closed_form(check):
    got = S.value(check, "swarmvec")
    assert check.meets_closed_form(got), _say(check, got, check.closed, check.tol)


@pytest.mark.parametrize("check", _params("pymunk"))
def test_swarmvec_against_pymunk(check):
    got, ref = S.value(check, "swarmvec"), S.value(check, "pymunk")
    assert check.meets_reference(got, ref), _say(check, got, ref, check.ref_tol)


@pytest.mark.parametrize("check", _params("reference"))
def test_pymunk_reference_against_closed_form(check):
    """The reference itself meets every closed form and bound: it is a fair judge."""
    got = S.value(check, "pymunk")
    assert check.meets_closed_form(got), _say(check, got, check.closed, check.tol)


# ---------------------------------------------------------------------------- the closed forms' inputs


def _drive_line(cfg) -> tuple[float, float]:
    """(A, B) of a robot's forward force A - B v (N) at speed v > 0, full voltage, from eq.
    2.2 and 2.5a written out by hand (not through swarmvec.motors): each wheel's torque G
    (c_t V / R - c_t c_e w / R - c_C - c_v w) at shaft speed w = G v / r_w, both wheels over
    r_w, less the linear damping b v. At v = 0 the Coulomb term sgn(w) c_C is 0."""
    r, m = cfg["robot"], cfg["robot"]["motor"]
    g, rw, res = m["gear_ratio"], r["wheel_radius_m"], m["resistance_ohm"]
    k = 2.0 * g / rw
    a = k * (m["torque_const_nmpa"] * m["voltage_max_v"] / res - m["coulomb_nm"])
    b = k * g / rw * (m["torque_const_nmpa"] * m["emf_const_vspr"] / res + m["viscous_nmspr"])
    return a, b + r["lin_damping_nspm"]


def _stall_push(cfg) -> float:
    m = cfg["robot"]["motor"]
    return (
        2.0
        * m["gear_ratio"]
        * m["torque_const_nmpa"]
        * m["voltage_max_v"]
        / (m["resistance_ohm"] * cfg["robot"]["wheel_radius_m"])
    )


def test_column_speed_solves_the_force_balance():
    """The columns' closed-form speed against the force balance solved by hand: n (A - B v)
    = mu m g, so v = (A - mu m g / n) / B; with no friction the free-running speed A / B."""
    import xcheck_harness as H

    cfg = S.config(("prey_mass=3",))
    a, b = _drive_line(cfg)
    for n in (2, 3, 5):
        v = S.column_speed(cfg, n)
        assert v == pytest.approx((a - S.friction_force(cfg) / n) / b, rel=1e-9)
        assert 0.0 < v < H.free_speed(cfg)
    assert S.column_speed(cfg, 1) == 0.0  # 23.3 N < 35.3 N: stalled
    assert S.stall_push(cfg) == pytest.approx(_stall_push(cfg), rel=1e-12)
    free = S.config(("prey_mass=3", "prey.friction_coeff=0"))
    assert S.column_speed(free, 2) == pytest.approx(a / b, rel=1e-9)
    assert H.free_speed(free) == pytest.approx(a / b, rel=1e-9)


def test_weak_teams_come_from_the_motor_constants():
    """The teams too weak to move a thesis prey, from the stall push written out by hand:
    those of n robots with n 2 G c_t V / (R r_w) < mu m g. conf/'s motors make the thesis's
    facts (3.3.3) true: one robot moves neither prey, the 3 kg one needs two, the 4.5 kg three."""
    want = []
    for mass in S.THESIS_MASSES:
        cfg = S.config((f"prey_mass={mass:g}",))
        f0 = cfg["prey"]["friction_coeff"] * mass * cfg["sim"]["gravity_mps2"]
        want += [(n, mass) for n in range(1, 10) if n * _stall_push(cfg) < f0]
    assert S.weak_teams() == want
    assert want == [(1, 3.0), (1, 4.5), (2, 4.5)]


def test_every_column_that_should_move_is_checked_for_its_speed():
    """The columns' steady-speed checks exist wherever the closed form moves the prey (a
    conf/ change that stalled them all would otherwise turn them into creep bounds)."""
    speed = {
        c.scenario for c in S.CHECKS if c.quantity == "steady prey speed" and c.scenario.startswith("column")
    }
    assert speed == {"column of 2 vs 3 kg", "column of 3 vs 3 kg", "column of 3 vs 4.5 kg"}


def test_harness_and_reference_agree_on_a_free_cruise():
    """A robot cruising at its steady voltage with nothing in its way: both engines hold its
    speed and move it v t along its heading, to round-off (the time conventions line up)."""
    import pymunk_ref
    import xcheck_harness as H

    cfg = S.config()
    v, phi, steps = 0.3, 0.4, 200
    u = H.steady_voltage(cfg, v)
    world = World(cfg, (Robot(3.0, 3.0, phi, speed=v, volt=(u, u)),), (*S.PREY_AT, 0.0, 0.0), steps)
    want = v * steps * world.dt * np.array([np.cos(phi), np.sin(phi)])
    for tr in (H.run(world), pymunk_ref.run(world)):
        assert tr.rob_speed[-1, 0] == pytest.approx(v, rel=1e-12)
        assert tr.rob_pos[-1, 0] - tr.rob_pos[0, 0] == pytest.approx(want, rel=1e-9)
        assert tr.rob_pos[1, 0] - tr.rob_pos[0, 0] == pytest.approx(want / steps, rel=1e-9)


def test_measures_see_what_they_measure():
    """The bound checks' measures on made-up trajectories: growing overlap, a prey in a
    wall and chattering velocities are reported at their true size."""
    cfg = S.config()
    rr = cfg["robot"]["radius_m"]
    world = World(cfg, (Robot(3.0, 3.0), Robot(3.0 + 2 * rr, 3.0)), (7.0, 5.0, 0.0, 0.0), 1000)
    tr = Trajectory.empty(world)
    t = tr.time
    tr.rob_pos[:, 0] = [3.0, 3.0]
    tr.rob_pos[:, 1, 0], tr.rob_pos[:, 1, 1] = 3.0 + 2 * rr - 1e-3 * t, 3.0  # 1 mm deeper a second
    tr.prey_pos[:] = [cfg["arena"]["width_m"] - cfg["prey"]["radius_m"] + 0.002, 5.0]  # 2 mm in
    tr.rob_vel[:, 0, 0] = 0.05 * (-1.0) ** np.arange(len(t))  # +-5 cm/s
    assert pair_overlap(world, tr)[-1] == pytest.approx(0.010)
    assert S._overlap_growth(world, tr) == pytest.approx(0.008, rel=0.02)
    assert wall_penetration(world, tr, prey_only=True) == pytest.approx(0.002)
    assert jitter(tr) == pytest.approx(0.1)
    assert jitter(tr, since=len(t) - 1) == 0.0


# ---------------------------------------------------------------------------- whole trials

TRIALS = 8  # seeds per team: a few seconds of engine time each


@pytest.mark.parametrize(
    "team",
    [
        pytest.param(
            t,
            id=f"{t[0]} robot(s) vs {t[1]:g} kg",
            marks=[pytest.mark.xfail(strict=True, reason=FAILS_TODAY["trial"][t])]
            if t in FAILS_TODAY["trial"]
            else [],
        )
        for t in S.weak_teams()
    ],
)
def test_a_team_weaker_than_floor_friction_cannot_move_the_prey(team):
    """Whole engine trials (the thesis controller, recruitment on) of a team whose summed
    stall push n F(0) is below mu m g: the prey never gets 5 cm from where it started."""
    n, mass = team
    far, path, trials = S.trial_displacements(n, mass, TRIALS, seed=0)
    # the team found the prey and pushed it: a prey never reached would pass the bound too
    assert trials["first_discovery_s"].notna().all(), trials["first_discovery_s"].tolist()
    assert (trials["mean_pushers"] > 0.1).all(), trials["mean_pushers"].tolist()
    assert far.max() < 0.05, (
        f"{n} robot(s) vs {mass:g} kg: the prey got {far.max():.3f} m from its "
        f"start (mean {far.mean():.3f} m, path {path.mean():.3f} m) "
        f"over {TRIALS} trials"
    )
