"""Static obstacles (geometry.py) against closed forms and NumPy twins: ray casts, the
bumper squares, clearance, the camera's line of sight, contacts (a bounce off a pillar
and off a wall segment, a slide along a segment) and the start placement. The pymunk
cross-check of the same contacts is tests/test_geometry_xcheck.py."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import compose

from swarmvec import camera, contacts, geometry, obstacles, sensors, state
from swarmvec import params as P
from swarmvec.world import World, clearance

W, H = 14.0, 10.0
FAR_PREY = (13.0, 9.0, 0.5)  # a prey out of the way: (x, y, r)


def world(segs=(), discs=(), prey=FAR_PREY) -> World:
    return World(W, H, *prey, obstacles.record(segs, discs))


# ---------------------------------------------------------------------------- primitives


def test_ray_segment_matches_a_linear_solve(rng):
    """o + t d = p0 + u (p1 - p0) solved by numpy.linalg: a hit iff t >= 0 and 0 <= u <= 1."""
    hits = 0
    for _ in range(2000):
        o, p0, p1 = rng.uniform(0, 10, 2), rng.uniform(0, 10, 2), rng.uniform(0, 10, 2)
        a = rng.uniform(-math.pi, math.pi)
        d = np.array([math.cos(a), math.sin(a)])
        t, u = np.linalg.solve(np.column_stack([d, p0 - p1]), p0 - o)
        want = t if t >= 0.0 and 0.0 <= u <= 1.0 else math.inf
        if 1e-9 < abs(u) and abs(u - 1.0) > 1e-9:  # not grazing an end point
            got = geometry.ray_segment(*o, *d, *p0, *p1)
            assert got == pytest.approx(want, rel=1e-9, abs=1e-12)
            hits += math.isfinite(want)
    assert hits > 200


@pytest.mark.parametrize("b", [0.0, 0.1, 0.29, 0.31, -0.2])
def test_ray_to_a_pillar_is_the_chord_closed_form(b):
    """A ray along +x at height b meets a pillar of radius R at distance c - sqrt(R^2 - b^2)."""
    R, c = 0.3, 5.0
    disc = np.array([[c, 0.0, R]])
    got = geometry.ray(np.zeros((0, 4)), 0, disc, 1, 0.0, b, 1.0, 0.0)
    want = c - math.sqrt(R * R - b * b) if abs(b) < R else math.inf
    assert got == pytest.approx(want, rel=1e-12)


def _clip_hits(ax, ay, bx, by, h):
    """Liang-Barsky: does the segment a-b cross the open square (-h, h)^2? (A twin of
    geometry.square_hits_segment by another method.)"""
    t0, t1 = 0.0, 1.0
    for p, q in ((-(bx - ax), ax + h), (bx - ax, h - ax), (-(by - ay), ay + h), (by - ay, h - ay)):
        if p == 0.0:
            if q <= 0.0:
                return False
            continue
        r = q / p
        if p < 0.0:
            t0 = max(t0, r)
        else:
            t1 = min(t1, r)
    return t0 < t1


def test_bumper_square_against_segment_matches_clipping(rng):
    n_hit = 0
    for _ in range(4000):
        s = rng.uniform(4, 6, 2)
        a = rng.uniform(-math.pi, math.pi)
        u = np.array([math.cos(a), math.sin(a)])
        half = rng.uniform(0.02, 0.3)
        p0, p1 = rng.uniform(3.5, 6.5, 2), rng.uniform(3.5, 6.5, 2)
        # the end points in the square's frame, for the twin
        rot = np.array([[u[0], u[1]], [-u[1], u[0]]])
        (ax, ay), (bx, by) = rot @ (p0 - s), rot @ (p1 - s)
        want = _clip_hits(ax, ay, bx, by, half)
        got = geometry.square_hits_segment(*s, *u, half, *p0, *p1)
        assert got == want, (s, u, half, p0, p1)
        n_hit += want
    assert 200 < n_hit < 3800


# ---------------------------------------------------------------------------- sensors


def test_ir_ranges_a_wall_segment_and_a_pillar(phys):
    """Robot at (5, 5) heading +x, one ray straight ahead from its rim: the distance to a wall
    segment at x = 5.6 is 0.6 - r; to a pillar of radius R centred at x = 5.7, 0.7 - R - r."""
    r, rng_m = phys.robot.radius_m, phys.sensors.ir.range_m
    x, y, phi = np.array([5.0]), np.array([5.0]), np.array([0.0])
    wall = world(segs=[(5.6, 3.0, 5.6, 7.0)])
    pillar = world(discs=[(5.7, 5.0, 0.15)])
    assert sensors.ir_distance(0, 0.0, 1, 0.0, x, y, phi, 1, r, wall, rng_m) == pytest.approx(0.6 - r)
    assert sensors.ir_distance(0, 0.0, 1, 0.0, x, y, phi, 1, r, pillar, rng_m) == pytest.approx(
        0.7 - 0.15 - r
    )
    # facing away, nothing in range
    back = np.array([math.pi])
    assert sensors.ir_distance(0, 0.0, 1, 0.0, x, y, back, 1, r, wall, rng_m) == math.inf


def test_bumpers_touch_an_obstacle_only_within_their_square(phys):
    """Bumper squares span the rim to rim + size: a wall 2 cm ahead sets the middle bumper
    (heading), one 6 cm ahead (size 5 cm) sets none."""
    b, r = phys.sensors.bumper, phys.robot.radius_m
    x, y, phi = np.array([5.0]), np.array([5.0]), np.array([0.0])
    args = (0, sensors.N_BUMPERS, b.span_rad, b.size_m, x, y, phi, 1, r)
    near = sensors.bumpers(*args, world(segs=[(5.0 + r + 0.02, 4.0, 5.0 + r + 0.02, 6.0)]))
    assert near & (1 << (sensors.N_BUMPERS // 2))
    assert sensors.bumpers(*args, world(segs=[(5.0 + r + 0.06, 4.0, 5.0 + r + 0.06, 6.0)])) == 0
    assert sensors.bumpers(*args, world(discs=[(5.0 + r + 0.1 + 0.02, 5.0, 0.1)])) & 4


def test_clearance_counts_obstacles():
    w = world(segs=[(6.0, 0.0, 6.0, 10.0)], discs=[(3.0, 8.0, 0.5)])
    assert clearance(w, 5.0, 5.0, 0.2) == pytest.approx(0.8)
    assert clearance(w, 3.0, 7.0, 0.2) == pytest.approx(0.3)


def _look(w, xs, ys, leds, phys, nest=(1.2, 1.2, 0.2)):
    out = np.zeros(camera.N_CF)
    x, y = np.array(xs, float), np.array(ys, float)
    cam, ctl = phys.sensors.camera, phys.controller
    camera.look(
        out,
        0,
        np.uint64(7),
        0,
        x,
        y,
        np.zeros(len(x)),
        np.array(leds, np.int64),
        len(x),
        w,
        *nest,
        cam.range_m,
        0.0,
        0.0,
        ctl.recruitment.pair_dist_m,
        ctl.prepare.free_dist_m,
        ctl.prepare.free_angle_rad,
    )
    return out


@pytest.mark.parametrize("target", ["prey", "nest", "robot"])
def test_camera_does_not_see_through_an_obstacle(phys, target):
    """A robot at (5, 5) sees the prey's rim, the nest's rim and a white robot 0.6 m ahead;
    a wall across the line of sight hides it, the same wall moved aside does not."""
    prey = (5.0 + 0.6 + 0.5, 5.0, 0.5) if target == "prey" else FAR_PREY
    nest = (5.0 + 0.6 + 0.2, 5.0, 0.2) if target == "nest" else (1.2, 1.2, 0.2)
    xs, ys, leds = (
        ([5.0, 5.6], [5.0, 5.0], [0, camera.LED_WHITE]) if target == "robot" else ([5.0], [5.0], [0])
    )
    seen = {"prey": camera.CF_PREY_SEEN, "nest": camera.CF_NEST_SEEN, "robot": camera.CF_LEAD_SEEN}
    k = seen[target]
    across = [(5.3, 4.5, 5.3, 5.5)]
    aside = [(5.3, 5.2, 5.3, 6.0)]
    assert _look(world(prey=prey), xs, ys, leds, phys, nest)[k] == 1.0
    assert _look(world(segs=aside, prey=prey), xs, ys, leds, phys, nest)[k] == 1.0
    assert _look(world(segs=across, prey=prey), xs, ys, leds, phys, nest)[k] == 0.0
    assert _look(world(discs=[(5.3, 5.0, 0.1)], prey=prey), xs, ys, leds, phys, nest)[k] == 0.0


# ---------------------------------------------------------------------------- contacts


def _solve_one(phys, x, y, vx, vy, r, m, e, segs=(), discs=()):
    """One contact solve of a free body (the 'prey' slot, no floor friction) among obstacles."""
    px, py = np.array([x]), np.array([y])
    v = np.array([vx]), np.array([vy])
    sim = phys.sim
    contacts.solve_all(
        px,
        py,
        v[0],
        v[1],
        np.array([r]),
        np.array([1.0 / m]),
        np.array([e]),
        1,
        W,
        H,
        phys.arena.wall_restitution,
        int(sim.contact_iterations),
        sim.dt_s,
        0.0,
        sim.contact_slop_m,
        sim.contact_bias,
        sim.restitution_threshold_mps,
        np.zeros(0),
        np.zeros(0),
        0.0,
        obstacles.record(segs, discs),
    )
    return v[0][0], v[1][0]


@pytest.mark.parametrize("offset", [0.0, 0.15, -0.25])
def test_a_body_bounces_off_a_pillar_by_eq_2_8(phys, offset):
    """A robot at 0.5 m/s meets a pillar off-centre by `offset`: v' = v - (1 + e)(v.n) n,
    n the unit vector from its predicted centre (thesis 2.2.5: detection at the candidate
    positions) to the pillar's, e = min(e_robot, e_wall)."""
    r, m, e = phys.robot.radius_m, phys.robot.mass_kg, phys.robot.restitution
    R = 0.3
    d = r + R + 0.002
    cx, cy = 5.0 + math.sqrt(d * d - offset * offset), 5.0 + offset
    v = np.array([0.5, 0.0])
    n = np.array([cx - 5.0 - v[0] * phys.sim.dt_s, cy - 5.0])
    n /= np.linalg.norm(n)
    got = _solve_one(phys, 5.0, 5.0, *v, r, m, e, discs=[(cx, cy, R)])
    e_pair = min(e, phys.arena.wall_restitution)
    want = v - (1.0 + e_pair) * (v @ n) * n
    assert got == pytest.approx(tuple(want), abs=1e-12)


def test_a_body_bounces_off_a_slanted_wall_segment(phys):
    """Off a wall segment along the diagonal: the normal part reverses with e, the part
    along the wall stays."""
    r, m, e = phys.robot.radius_m, phys.robot.mass_kg, phys.robot.restitution
    t = np.array([1.0, 1.0]) / math.sqrt(2.0)  # the wall's direction
    n = np.array([1.0, -1.0]) / math.sqrt(2.0)  # from the body towards the wall
    c = np.array([6.0, 5.0])
    foot = c + (r + 0.003) * n  # the wall passes 3 mm from the rim
    a, b = foot - 2.0 * t, foot + 2.0 * t
    v = 0.6 * n + 0.2 * t
    got = _solve_one(phys, *c, *v, r, m, e, segs=[(*a, *b)])
    want = v - (1.0 + min(e, phys.arena.wall_restitution)) * (v @ n) * n
    assert got == pytest.approx(tuple(want), abs=1e-12)


def test_a_slow_body_slides_along_a_wall_segment(phys):
    """Approaching slower than the restitution threshold, a body stops at the wall (its rim
    on it, to round-off) and slides on with the part of its velocity along the wall."""
    r, m, e = phys.robot.radius_m, phys.robot.mass_kg, phys.robot.restitution
    dt = phys.sim.dt_s
    t = np.array([math.cos(0.5), math.sin(0.5)])
    n = np.array([t[1], -t[0]])
    a = np.array([3.0, 6.0])
    seg = (*(a - 4.0 * t), *(a + 4.0 * t))
    p = a - (r + 0.05) * n  # 5 cm off the wall
    v0 = 0.1 * n + 0.3 * t  # 0.1 m/s into it: below the threshold
    assert 0.1 < phys.sim.restitution_threshold_mps
    px, py, vx, vy = np.array([p[0]]), np.array([p[1]]), np.array([v0[0]]), np.array([v0[1]])
    sim = phys.sim
    touched = 0
    for _ in range(200):
        contacts.solve_all(
            px,
            py,
            vx,
            vy,
            np.array([r]),
            np.array([1.0 / m]),
            np.array([e]),
            1,
            W,
            H,
            phys.arena.wall_restitution,
            int(sim.contact_iterations),
            dt,
            0.0,
            sim.contact_slop_m,
            sim.contact_bias,
            sim.restitution_threshold_mps,
            np.zeros(0),
            np.zeros(0),
            0.0,
            obstacles.record([seg]),
        )
        px += vx * dt
        py += vy * dt
        gap = (a - np.array([px[0], py[0]])) @ n - r
        assert gap > -1e-12  # never into the wall
        if gap < 1e-9:
            if touched:  # the step that closed the gap moved it the gap's width
                assert (vx[0], vy[0]) == pytest.approx(tuple(0.3 * t), abs=1e-12)
            touched += 1
    assert touched > 150


def test_the_start_placement_keeps_robots_off_obstacles():
    """A pillar over most of the start box: every robot starts clear of it."""
    cfg = compose("scenario.discs=[[4.0,3.0,1.6]]", "n_robots=12")
    p = np.rec.array(np.array([P.build_point(cfg)], P.POINT))
    st = state.initial(
        p, np.zeros(8, np.int64), np.arange(8, dtype=np.uint64) + 11, np.full(8, 12, np.int32), 10
    )
    r = cfg["robot"]["radius_m"]
    d = np.hypot(st.x - 4.0, st.y - 3.0)
    assert (d >= 1.6 + r).all()
