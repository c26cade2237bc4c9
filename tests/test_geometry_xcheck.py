"""Contacts with static obstacles cross-checked against pymunk (Chipmunk2D): robots and the
prey against wall segments, boxes and pillars, run through swarmvec's own physics step
(xcheck_harness.py) and through pymunk (pymunk_ref.py, obstacles as static Segments and
Circles), compared sample by sample; and the impact against eq. 2.8's closed form.

The prey is far from the robots' obstacles in the robot cases (xcheck_scenarios.PREY_AT),
and in the prey cases there is no robot. A prey that bounces is a free disc (no floor
friction), as in the wall bounces of xcheck_scenarios: swarmvec applies an impact once and
then friction, Chipmunk makes the rebound speed a target that friction cannot lower, and
the two differ by up to a step's friction impulse (mu g dt = 0.12 m/s); a prey that
slides into a wall under friction is inelastic, where the two agree.

What is compared: each body's velocity at the end (after the contacts, while it rests on,
slides along or has left the obstacle) to VEL_TOL_MPS, and its position to a step's travel
plus POS_TOL_M: the harness reports Chipmunk's positions less the first step's v0 dt
(pymunk_ref.py), exact in free flight, but a contact that stops a body absorbs that
offset, so after one the two positions may differ by up to |v0| dt.
"""

from __future__ import annotations

import math

import numpy as np
import pymunk_ref
import pytest
import xcheck_harness as H
from xcheck_scenarios import FREE_PREY, PREY_AT, config
from xcheck_world import Robot, World

from swarmvec import geometry, obstacles

POS_TOL_M = 1e-3
VEL_TOL_MPS = 5e-4


def _cruising(cfg, x, y, phi, v) -> Robot:
    u = H.steady_voltage(cfg, v)
    return Robot(x, y, phi, speed=v, volt=(u, u))


def _case(name):
    pillar = "scenario.discs=[[5.0,5.15,0.3]]"
    wall = "scenario.segments=[[5.0,3.0,5.0,8.0]]"
    if name == "robot off a pillar":
        cfg = config((pillar,))
        return World(cfg, (_cruising(cfg, 4.3, 5.0, 0.0, 0.4),), (*PREY_AT, 0.0, 0.0), 120)
    if name == "robot off a slanted wall":
        cfg = config(("scenario.segments=[[4.0,3.0,6.0,7.0]]",))
        return World(cfg, (_cruising(cfg, 4.7, 5.5, -0.3, 0.45),), (*PREY_AT, 0.0, 0.0), 120)
    if name == "robot sliding along a wall":
        # inelastic (robot e = 0), so that pymunk, which has no restitution threshold,
        # does not bounce the slow approach that swarmvec treats as inelastic
        cfg = config((wall, "robot.restitution=0"))
        return World(cfg, (_cruising(cfg, 4.5, 4.0, 0.5, 0.3),), (*PREY_AT, 0.0, 0.0), 300)
    if name == "robot into a box corner":
        cfg = config(("scenario.boxes=[[5.0,5.0,6.0,6.0]]",))
        return World(cfg, (_cruising(cfg, 4.6, 4.5, 0.85, 0.4),), (*PREY_AT, 0.0, 0.0), 200)
    if name == "free prey into a wall segment":
        cfg = config(FREE_PREY + ("prey_mass=4.5", "scenario.segments=[[8.4,2.0,8.4,8.0]]"))
        return World(cfg, (), (7.0, 5.0, 0.9, 0.3), 100)
    if name == "prey sliding into a wall segment":
        # inelastic (prey e = 0), under floor friction, solved with the contact in one solve
        # in both engines
        cfg = config(("prey_mass=3", "prey.restitution=0", "scenario.segments=[[8.03,2.0,8.03,8.0]]"))
        return World(cfg, (), (7.0, 5.0, 0.8, 0.6), 20)
    if name == "free prey off a pillar":
        cfg = config(FREE_PREY + ("prey_mass=3", "scenario.discs=[[8.6,5.5,0.3]]"))
        return World(cfg, (), (7.0, 5.0, 1.0, 0.0), 100)
    if name == "free prey off a box":
        cfg = config(FREE_PREY + ("prey_mass=3", "scenario.boxes=[[8.3,3.0,9.0,7.0]]"))
        return World(cfg, (), (7.0, 5.0, 0.6, -0.2), 100)
    raise KeyError(name)


CASES = [
    "robot off a pillar",
    "robot off a slanted wall",
    "robot sliding along a wall",
    "robot into a box corner",
    "free prey into a wall segment",
    "prey sliding into a wall segment",
    "free prey off a pillar",
    "free prey off a box",
]


@pytest.fixture(scope="module")
def runs():
    return {c: (_case(c), H.run(_case(c)), pymunk_ref.run(_case(c))) for c in CASES}


def _closest(world, tr) -> float:
    """The smallest gap (m) between any body and any obstacle over the run."""
    seg, disc = obstacles.arrays(world.cfg)
    bodies = [(tr.rob_pos[:, i], world.cfg["robot"]["radius_m"]) for i in range(world.n)]
    bodies.append((tr.prey_pos, world.cfg["prey"]["radius_m"]))
    return min(geometry.gap(seg, len(seg), disc, len(disc), x, y, r) for pos, r in bodies for x, y in pos)


def _moved(tr):
    return np.concatenate([tr.rob_vel.reshape(len(tr.rob_vel), -1), tr.prey_vel], axis=1)


@pytest.mark.parametrize("case", CASES)
def test_obstacle_contacts_match_pymunk(runs, case):
    world, sv, pm = runs[case]
    v0 = np.linalg.norm(_moved(sv)[0].reshape(-1, 2), axis=1).max()
    for tr in (sv, pm):  # the run does reach the obstacle, in both engines
        assert _closest(world, tr) < v0 * world.dt + POS_TOL_M, f"{case}: no contact in the run"
    v_sv, v_pm = _moved(sv)[-1], _moved(pm)[-1]
    assert np.abs(v_sv - v_pm).max() < VEL_TOL_MPS, (v_sv, v_pm)
    d = max(
        np.abs(sv.rob_pos[-1] - pm.rob_pos[-1]).max(initial=0.0),
        np.abs(sv.prey_pos[-1] - pm.prey_pos[-1]).max(),
    )
    assert d < v0 * world.dt + POS_TOL_M, d


def test_a_robot_bounces_off_the_pillar_by_eq_2_8(runs):
    """The cruising robot's velocity right after the impact: v - (1 + e)(v.n) n, n from its
    candidate position to the pillar's centre, e = min(e_robot, e_wall)."""
    world, sv, _ = runs["robot off a pillar"]
    cfg = world.cfg
    rr, dt, e = cfg["robot"]["radius_m"], cfg["sim"]["dt_s"], cfg["robot"]["restitution"]
    cx, cy, R = cfg["scenario"]["discs"][0]
    k = int(np.argmax(np.linalg.norm(np.diff(sv.rob_vel[:, 0], axis=0), axis=1) > 1e-6)) + 1
    v = sv.rob_vel[k - 1, 0]
    c = sv.rob_pos[k - 1, 0]
    n = np.array([cx, cy]) - (c + v * dt)
    n /= np.linalg.norm(n)
    assert np.linalg.norm(np.array([cx, cy]) - (c + v * dt)) < rr + R  # it would overlap
    want = v - (1.0 + min(e, cfg["arena"]["wall_restitution"])) * (v @ n) * n
    assert sv.rob_vel[k, 0] == pytest.approx(want, abs=1e-9)
    assert math.isclose(np.linalg.norm(sv.rob_vel[k, 0] - want), 0.0, abs_tol=1e-9)
