"""A convex polygon prey (shapes.py, prey.shape=polygon, scenario=polygon): its config and
checks, its closed forms (moment of inertia, the footprint's mean radius), its geometry
kernels against NumPy twins, its sensing, its physics against closed forms (a pure torque
spins it at tau / I, a push through the centroid does not turn it, the floor's friction
torque holds a torque below mu m g r_eff and not one above, an off-centre impact by
eq. 2.8 with the angular term) and against pymunk (a Poly of the same mass and moment,
floor friction as a pivot and a gear joint with max force mu m g and max torque
mu m g r_eff), and whole trials of scenario=polygon.

Tolerances: closed forms to round-off (1e-9 relative or absolute, the solver's settling
threshold is 1e-9 m/s) except where a quadrature is the reference (1e-3); pymunk to
VEL_TOL_MPS on velocities and OMEGA_TOL on angular velocities at the end of a run (pymunk
is run with 100 solver iterations, its slop 1e-4 m), its positions to a step's travel plus
POS_TOL_M (as tests/test_geometry_xcheck.py) and angles to ANGLE_TOL_RAD.
"""

from __future__ import annotations

import math

import numpy as np
import pymunk
import pymunk_ref
import pytest
import xcheck_harness as H
from xcheck_scenarios import config
from xcheck_world import Robot, World

from swarmvec import camera, geometry, shapes, world
from swarmvec import params as P
from swarmvec import sweep as sweep_cli

POLY = ("scenario=polygon",)
VEL_TOL_MPS = 5e-4
OMEGA_TOL = 5e-4  # rad/s: 0.6 mm/s at the rectangle's corners (1.22 m out)
POS_TOL_M = 2e-3  # the transient of a push solved in the thesis's 5 passes (pymunk: 100)
ANGLE_TOL_RAD = 1e-3  # Chipmunk also turns a body by its overlap's bias velocity

RECT = np.array([[-1.0, -0.7], [1.0, -0.7], [1.0, 0.7], [-1.0, 0.7]])  # conf/scenario/polygon.yaml


def _centred(v):
    v = np.asarray(v, float)
    a, b = v, np.roll(v, -1, axis=0)
    c = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    cx = ((a[:, 0] + b[:, 0]) * c).sum() / (3 * c.sum())
    cy = ((a[:, 1] + b[:, 1]) * c).sum() / (3 * c.sum())
    return v - [cx, cy]


def _random_polygon(rng, k=None):
    k = k or int(rng.integers(3, shapes.MAX_VERTICES + 1))
    ang = np.sort(rng.uniform(0, 2 * np.pi, k))
    while np.diff(np.append(ang, ang[0] + 2 * np.pi)).max() > 0.9 * np.pi:  # the centre inside
        ang = np.sort(rng.uniform(0, 2 * np.pi, k))
    a, b = rng.uniform(0.3, 1.5, 2)
    return _centred(np.stack([a * np.cos(ang), b * np.sin(ang)], axis=1))


TRIANGLE = _centred([[0.0, 0.0], [1.8, 0.2], [0.5, 1.3]])
HEXAGON = _centred([[np.cos(a), 0.8 * np.sin(a)] for a in np.arange(6) * np.pi / 3])


def _cfg(*extra):
    return config(POLY + tuple(extra))


# ---------------------------------------------------------------------------- closed forms


@pytest.mark.parametrize("v", [RECT, TRIANGLE, HEXAGON], ids=["rectangle", "triangle", "hexagon"])
def test_moment_of_inertia_is_the_uniform_plates(v):
    """I about the centroid (shapes.inertia) equals pymunk's moment_for_poly, and a
    rectangle's m (w^2 + h^2) / 12."""
    for m in (3.0, 4.5):
        assert shapes.inertia(v, m) == pytest.approx(
            pymunk.moment_for_poly(m, [tuple(p) for p in v]), rel=1e-12
        )
    assert shapes.inertia(RECT, 3.0) == pytest.approx(3.0 * (2.0**2 + 1.4**2) / 12.0, rel=1e-12)


def _quadrature_mean_radius(v, n=1500):
    """(1/A) int |r| dA by the midpoint rule on an n x n grid over the bounding box."""
    lo, hi = v.min(axis=0), v.max(axis=0)
    xs = lo[0] + (np.arange(n) + 0.5) * (hi[0] - lo[0]) / n
    ys = lo[1] + (np.arange(n) + 0.5) * (hi[1] - lo[1]) / n
    X, Y = np.meshgrid(xs, ys)
    inside = np.ones_like(X, bool)
    for a, b in zip(v, np.roll(v, -1, axis=0)):
        inside &= (b[0] - a[0]) * (Y - a[1]) - (b[1] - a[1]) * (X - a[0]) >= 0
    return float(np.hypot(X, Y)[inside].mean())


@pytest.mark.parametrize("v", [RECT, TRIANGLE, HEXAGON], ids=["rectangle", "triangle", "hexagon"])
def test_mean_radius_closed_form_against_quadrature(v):
    assert shapes.mean_radius(v) == pytest.approx(_quadrature_mean_radius(v), rel=1e-3)


def test_mean_radius_of_a_square_and_towards_a_disc():
    """A square of half side a: a (sqrt 2 + asinh 1) / 3; a regular 256-gon of
    circumradius R: the disc's 2R/3 within 0.01 %."""
    sq = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]) * 0.6
    assert shapes.mean_radius(sq) == pytest.approx(0.6 * (math.sqrt(2) + math.asinh(1)) / 3, rel=1e-12)
    a = np.arange(256) * 2 * np.pi / 256
    disc = np.stack([np.cos(a), np.sin(a)], axis=1)
    assert shapes.mean_radius(disc) == pytest.approx(2.0 / 3.0, rel=1e-4)


def test_the_polygon_scenario_packs_its_closed_forms():
    cfg = _cfg("prey_mass=4.5")
    p = P.build_point(cfg)
    b = p.prey_shape
    assert b.kind == shapes.POLYGON and b.n == 4
    assert np.array_equal(b.v[:4], RECT) and not b.v[4:].any()
    assert b.inertia_kgm2 == pytest.approx(4.5 * (4.0 + 1.96) / 12.0, rel=1e-12)
    assert b.r_eff_m == pytest.approx(shapes.mean_radius(RECT), rel=1e-15)
    assert b.bound_m == pytest.approx(math.hypot(1.0, 0.7))
    # the thesis's mass and about its disc's size
    assert shapes.area(RECT) == pytest.approx(math.pi, rel=0.15)
    d = P.build_point(config(("prey_mass=3",))).prey_shape
    assert d.kind == shapes.DISC and d.n == 0 and d.r_eff_m == pytest.approx(2.0 / 3.0)


# ---------------------------------------------------------------------------- config checks

BAD = {
    "clockwise": ("[[-1,-1],[-1,1],[1,1],[1,-1]]", "prey.vertices_m: must be a strictly convex polygon"),
    "not convex": (
        "[[-1,-1],[1,-1],[0.1,0],[1,1],[-1,1]]",
        "prey.vertices_m: must be a strictly convex polygon",
    ),
    "two vertices": ("[[-1,0],[1,0]]", "prey.vertices_m: 2 vertices; prey.shape=polygon needs 3 to 8"),
    "nine vertices": (
        "[" + ",".join(f"[{math.cos(a):.6f},{math.sin(a):.6f}]" for a in np.arange(9) * 2 * np.pi / 9) + "]",
        "prey.vertices_m: 9 vertices; prey.shape=polygon needs 3 to 8",
    ),
    "off centre": (
        "[[0,0],[2,0],[2,1],[0,1]]",
        "prey.vertices_m: its centroid is at (1, 0.5); must be at the origin",
    ),
    "malformed row": ("[[-1,-1],[1,-1],[1]]", "prey.vertices_m[2]=[1]: must be [x, y] in m"),
    "outside": ("[[-3,-3],[3,-3],[3,3],[-3,3]]", "the polygon must lie inside the 14.0 x 10.0 m arena"),
}


@pytest.mark.parametrize("case", list(BAD))
def test_a_bad_polygon_is_one_line_exit_2(case, tmp_path, capsys):
    verts, fragment = BAD[case]
    out = tmp_path / "o"
    rc = sweep_cli.main(
        ["scenario=polygon", f"prey.vertices_m={verts}", "trials=1", "quiet=true", f"out={out}"]
    )
    cap = capsys.readouterr()
    lines = cap.err.strip().splitlines()
    assert rc == 2 and len(lines) == 1, cap.err
    assert lines[0].startswith("swarmvec.sweep: error: ") and fragment in lines[0], lines[0]
    assert not out.exists()


def test_an_unknown_shape_names_the_allowed_ones(tmp_path, capsys):
    rc = sweep_cli.main(["prey.shape=square", "trials=1", "quiet=true", f"out={tmp_path / 'o'}"])
    err = capsys.readouterr().err.strip().splitlines()
    assert (
        rc == 2 and len(err) == 1 and "prey.shape" in err[0] and "disc" in err[0] and "polygon" in err[0]
    ), err


# ---------------------------------------------------------------------------- geometry twins


def _placed(v, x, y, th):
    q = np.rec.array(np.zeros(1, geometry.POLY))[0]
    body = np.rec.array(np.zeros(1, shapes.DTYPE))[0]
    body.n = len(v)
    body.v[: len(v)] = v
    geometry.place(q, body, x, y, th)
    c, s = math.cos(th), math.sin(th)
    world_v = np.stack([x + c * v[:, 0] - s * v[:, 1], y + s * v[:, 0] + c * v[:, 1]], axis=1)
    return q, world_v


def _inside(wv, p):
    return all(
        (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]) >= 0
        for a, b in zip(wv, np.roll(wv, -1, 0))
    )


def _naive_ray(wv, o, d):
    """Nearest crossing of the ray with an edge, by a 2 x 2 linear solve per edge; 0 from inside."""
    if _inside(wv, o):
        return 0.0
    best = math.inf
    for a, b in zip(wv, np.roll(wv, -1, 0)):
        m = np.array([d, a - b]).T
        if abs(np.linalg.det(m)) < 1e-14:
            continue
        t, u = np.linalg.solve(m, a - o)
        if t >= 0 and 0 <= u <= 1:
            best = min(best, t)
    return best


def _naive_distance(wv, p):
    """Distance from p to the boundary by sampling every edge at 20,001 points (signed: < 0 inside)."""
    s = np.linspace(0, 1, 20001)[:, None]
    pts = np.concatenate([a + s * (b - a) for a, b in zip(wv, np.roll(wv, -1, 0))])
    d = np.hypot(*(pts - p).T)
    k = int(np.argmin(d))
    return (-d[k] if _inside(wv, p) else d[k]), pts[k]


def test_polygon_kernels_against_numpy_twins(rng):
    for _ in range(40):
        v = _random_polygon(rng)
        x, y, th = rng.uniform(4, 8), rng.uniform(3, 6), rng.uniform(-np.pi, np.pi)
        q, wv = _placed(v, x, y, th)
        for _ in range(10):
            o = np.array([x, y]) + rng.uniform(-3, 3, 2)
            a = rng.uniform(-np.pi, np.pi)
            d = np.array([math.cos(a), math.sin(a)])
            got = geometry.ray_polygon(o[0], o[1], d[0], d[1], q)
            want = _naive_ray(wv, o, d)
            assert got == pytest.approx(want, abs=1e-9) or (got == want == math.inf)
            dist, nx, ny, cx, cy = geometry.point_polygon(o[0], o[1], q)
            wd, wp = _naive_distance(wv, o)
            assert dist == pytest.approx(wd, abs=2e-4)
            assert np.hypot(cx - wp[0], cy - wp[1]) < 2e-3 or dist < 0  # inside: the nearest edge's foot
            assert math.hypot(nx, ny) == pytest.approx(1.0)
            if dist > 0:  # the normal points from the polygon to the point
                assert (o - [cx, cy]) @ [nx, ny] == pytest.approx(dist, rel=1e-9)


def _inside_each(wv, pts):
    """_inside of every row of pts at once: the same arithmetic, element by element."""
    ok = np.ones(len(pts), bool)
    for a, b in zip(wv, np.roll(wv, -1, 0)):
        ok &= (b[0] - a[0]) * (pts[:, 1] - a[1]) - (b[1] - a[1]) * (pts[:, 0] - a[0]) >= 0
    return ok


def _naive_square_hits(wv, s, u, half):
    """Do the square and the polygon overlap? Polygon-polygon by dense sampling of both."""
    sq = np.array(
        [s + half * (i * u + j * np.array([-u[1], u[0]])) for i, j in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
    )
    t = np.linspace(0, 1, 400)[:, None]
    for A, B in ((sq, wv), (wv, sq)):
        for a, b in zip(A, np.roll(A, -1, 0)):
            pts = a + t * (b - a)
            for p in pts[_inside_each(B, pts)]:
                if min(abs(_naive_distance(B, p)[0]), 1) > 1e-6:
                    return True
    return False


def test_a_bumper_square_against_a_polygon(rng):
    n_hit = 0
    for _ in range(120):
        v = _random_polygon(rng)
        q, wv = _placed(v, 6.0, 5.0, rng.uniform(-np.pi, np.pi))
        s = np.array([6.0, 5.0]) + rng.uniform(-2, 2, 2)
        a = rng.uniform(-np.pi, np.pi)
        u = np.array([math.cos(a), math.sin(a)])
        half = rng.uniform(0.02, 0.3)
        got = geometry.square_hits_polygon(s[0], s[1], u[0], u[1], half, q)
        d = geometry.point_polygon(s[0], s[1], q)[0]
        if abs(d) < half * 1.5 and abs(d) > half * 1.41:  # grazing: leave the twin's sampling out
            continue
        assert got == _naive_square_hits(wv, s, u, half), (v, s, u, half)
        n_hit += got
    assert n_hit > 10


# ---------------------------------------------------------------------------- sensing


def _world_with(v, x, y, th, **kw):
    q, wv = _placed(v, x, y, th)
    bound = float(np.hypot(*v.T).max())
    return world.World(14.0, 10.0, x, y, bound, poly=q, **kw), wv


def test_the_world_sees_the_polygon(rng):
    """IR rays, bumpers and the clearance ask the polygon, not a disc; a disc world with the
    same centre and the circumscribed radius would see other things."""
    w, wv = _world_with(RECT, 7.0, 5.0, 0.3)
    for _ in range(200):
        o = np.array([7.0, 5.0]) + rng.uniform(-2.5, 2.5, 2)
        if _inside(wv, o):
            continue
        a = rng.uniform(-np.pi, np.pi)
        d = np.array([math.cos(a), math.sin(a)])
        want = min(_naive_ray(wv, o, d), world.ray_box(o[0], o[1], d[0], d[1], 14.0, 10.0))
        assert world.ray(w, o[0], o[1], d[0], d[1]) == pytest.approx(want, abs=1e-9)
        gap = world.clearance(w, o[0], o[1], 0.2)
        want = min(_naive_distance(wv, o)[0] - 0.2, o[0] - 0.2, o[1] - 0.2, 14 - o[0] - 0.2, 10 - o[1] - 0.2)
        assert gap == pytest.approx(want, abs=2e-4)
    # a point beside the short side, inside the circumscribed disc: the disc would be hit
    o = np.array(
        [7.0 + 1.1 * math.cos(0.3) + 0.3 * math.sin(0.3), 5.0 + 1.1 * math.sin(0.3) - 0.3 * math.cos(0.3)]
    )
    assert world.clearance(w, o[0], o[1], 0.0) > 0.0
    assert not world.square_hits(w, o[0], o[1], 1.0, 0.0, 0.05)


def test_the_camera_sees_the_rim_and_the_centroid():
    """CF_PREY_D is the distance to the outline's nearest point, CF_PREY_B the centroid's
    bearing, CF_PREY_R the centroid's distance less the rim's; an obstacle across the line
    to the nearest point hides the prey."""
    w, wv = _world_with(RECT, 7.0, 5.0, 0.0)
    x, y, phi = np.array([7.5, 0.0]), np.array([6.1, 0.0]), np.zeros(2)  # 0.4 m above the long side
    led = np.zeros(2, np.int8)
    out = np.zeros(camera.N_CF)
    args = (1.2, 1.2, 0.2, 1.0, 0.0, 0.0, 0.5, 0.5, 0.3)  # nest; range 1 m; no noise
    camera.look(out, 0, np.uint64(1), 0, x, y, phi, led, 1, w, *args)
    assert out[camera.CF_PREY_SEEN] == 1.0
    assert out[camera.CF_PREY_D] == pytest.approx(0.4, abs=1e-12)
    assert out[camera.CF_PREY_B] == pytest.approx(math.atan2(-1.1, -0.5), abs=1e-12)
    assert out[camera.CF_PREY_R] == pytest.approx(math.hypot(0.5, 1.1) - 0.4, abs=1e-12)
    from swarmvec import obstacles

    wall = obstacles.record(segs=[(7.0, 5.9, 8.0, 5.9)])  # between the robot and the long side
    w2, _ = _world_with(RECT, 7.0, 5.0, 0.0, obst=wall)
    camera.look(out, 0, np.uint64(1), 0, x, y, phi, led, 1, w2, *args)
    assert out[camera.CF_PREY_SEEN] == 0.0


# ---------------------------------------------------------------------------- physics: closed forms

PREY_AT = (7.0, 5.0)


def _free(*extra):
    return _cfg("prey.friction_coeff=0", *extra)


def test_a_pure_torque_spins_it_up_at_tau_over_i():
    cfg = _free("prey_mass=3")
    inertia = P.build_point(cfg).prey_shape.inertia_kgm2
    tau, steps = 2.0, 150
    tr = H.run(World(cfg, (), (*PREY_AT, 0.0, 0.0), steps, prey_torque=tau))
    t = np.arange(steps + 1) * tr.dt
    assert tr.prey_omega == pytest.approx(tau / inertia * t, rel=1e-9, abs=1e-12)
    # Euler (eq. 2.6): th_k = sum of om_j dt
    assert tr.prey_angle[-1] == pytest.approx(tau / inertia * tr.dt**2 * steps * (steps + 1) / 2, rel=1e-9)
    assert np.abs(tr.prey_pos - PREY_AT).max() < 1e-12 and np.abs(tr.prey_vel).max() < 1e-12


@pytest.mark.parametrize("mass", [3.0, 4.5])
def test_the_floor_holds_a_torque_below_mu_m_g_r_eff_and_not_one_above(mass):
    cfg = _cfg(f"prey_mass={mass:g}")
    p = P.build_point(cfg)
    limit = p.prey.friction_coeff * mass * p.sim.gravity_mps2 * p.prey_shape.r_eff_m
    steps = 200
    for share in (0.5, 0.9, 0.99):
        tr = H.run(World(cfg, (), (*PREY_AT, 0.0, 0.0), steps, prey_torque=share * limit))
        assert np.abs(tr.prey_omega).max() == 0.0 and tr.prey_angle[-1] == 0.0
    tr = H.run(World(cfg, (), (*PREY_AT, 0.0, 0.0), steps, prey_torque=1.5 * limit))
    t = np.arange(steps + 1) * tr.dt
    assert tr.prey_omega == pytest.approx(0.5 * limit / p.prey_shape.inertia_kgm2 * t, rel=1e-9)
    # alone, a spinning prey stops in I om / (mu m g r_eff) seconds
    om0 = 2.0
    tr = H.run(World(cfg, (), (*PREY_AT, 0.0, 0.0), steps, prey_spin=(0.0, om0)))
    stop = p.prey_shape.inertia_kgm2 * om0 / limit
    k = int(np.argmax(tr.prey_omega == 0.0))
    assert abs(k * tr.dt - stop) <= tr.dt
    assert tr.prey_omega[: k - 1] == pytest.approx(
        om0 - limit / p.prey_shape.inertia_kgm2 * t[: k - 1], rel=1e-9
    )


def test_a_push_through_the_centroid_does_not_turn_it():
    """A force through the centroid above mu m g: a = (F - mu m g) / m, no rotation; the
    same force at an off-centre point of its line of action turns it not at all either."""
    cfg = _cfg("prey_mass=3")
    p = P.build_point(cfg)
    fric = p.prey.friction_coeff * 3.0 * p.sim.gravity_mps2
    F, steps = 1.5 * fric, 100
    for at in (None, (0.8, 0.0), (-0.6, 0.0)):
        tr = H.run(World(cfg, (), (*PREY_AT, 0.0, 0.0), steps, prey_force=(F, 0.0), force_at=at))
        t = np.arange(steps + 1) * tr.dt
        assert tr.prey_vel[:, 0] == pytest.approx((F - fric) / 3.0 * t, rel=1e-9, abs=1e-12)
        assert np.abs(tr.prey_omega).max() == 0.0 and np.abs(tr.prey_vel[:, 1]).max() == 0.0


def test_an_off_centre_push_turns_it():
    """The same force 0.5 m off the centroid, perpendicular: torque 0.5 F > mu m g r_eff, so
    it translates at (F - mu m g)/m and spins up at (0.5 F - mu m g r_eff)/I (the floor's
    two budgets are decoupled)."""
    cfg = _cfg("prey_mass=3")
    p = P.build_point(cfg)
    fric = p.prey.friction_coeff * 3.0 * p.sim.gravity_mps2
    F, steps = 1.5 * fric, 3
    tr = H.run(World(cfg, (), (*PREY_AT, 0.0, 0.0), steps, prey_force=(0.0, F), force_at=(0.5, 0.0)))
    om1 = (0.5 * F - fric * p.prey_shape.r_eff_m) / p.prey_shape.inertia_kgm2 * tr.dt
    assert tr.prey_omega[1] == pytest.approx(om1, rel=1e-9)
    assert tr.prey_vel[1] == pytest.approx([0.0, (F - fric) / 3.0 * tr.dt], rel=1e-9, abs=1e-12)


def _cruising(cfg, x, y, phi, v) -> Robot:
    u = H.steady_voltage(cfg, v)
    return Robot(x, y, phi, speed=v, volt=(u, u))


def _impact_world(offset, v=0.4, steps=40, *extra):
    """A robot cruising up at v into the free rectangle's long side, `offset` m right of its
    centre; the rectangle 2 cm away."""
    cfg = _free("prey_mass=3", *extra)
    rr = cfg["robot"]["radius_m"]
    rob = _cruising(cfg, PREY_AT[0] + offset, PREY_AT[1] - 0.7 - rr - 0.02, math.pi / 2, v)
    return World(cfg, (rob,), (*PREY_AT, 0.0, 0.0), steps)


@pytest.mark.parametrize("offset", [0.0, 0.3, 0.8])
def test_an_off_centre_impact_by_eq_2_8_with_the_angular_term(offset):
    """The impact step: j = (1 + e) v / (1/m_r + 1/m_p + l^2 / I), the prey's velocity j/m_p
    along the normal and its spin j l / I (counter-clockwise, positive, for a push right of the centre from
    below), the robot's v - j/m_r; straight through the centroid (l = 0) no spin at all."""
    world_ = _impact_world(offset)
    cfg = world_.cfg
    tr = H.run(world_)
    k = int(np.argmax(np.abs(tr.prey_vel[:, 1]) > 0))  # the impact step
    p = P.build_point(cfg)
    m_r, m_p, inertia = p.robot.mass_kg, p.prey.mass_kg, p.prey_shape.inertia_kgm2
    e = min(p.robot.restitution, p.prey.restitution)
    v = tr.rob_vel[k - 1, 0, 1]
    j = (1 + e) * v / (1 / m_r + 1 / m_p + offset**2 / inertia)
    assert tr.prey_vel[k] == pytest.approx([0.0, j / m_p], abs=1e-9)
    # r x n with r = (l, -0.7), n = (0, 1): l; the contact pushes up, right of the centre
    assert tr.prey_omega[k] == pytest.approx(j * offset / inertia, abs=1e-9)
    assert tr.rob_vel[k, 0, 1] == pytest.approx(v - j / m_r, abs=1e-9)
    if offset == 0.0:
        assert np.abs(tr.prey_omega).max() == 0.0


# ---------------------------------------------------------------------------- pymunk


def _compare(world_, sv, pm, pos=True):
    v_sv = np.concatenate([sv.rob_vel[-1].ravel(), sv.prey_vel[-1]])
    v_pm = np.concatenate([pm.rob_vel[-1].ravel(), pm.prey_vel[-1]])
    assert np.abs(v_sv - v_pm).max() < VEL_TOL_MPS, (v_sv, v_pm)
    assert abs(sv.prey_omega[-1] - pm.prey_omega[-1]) < OMEGA_TOL, (sv.prey_omega[-1], pm.prey_omega[-1])
    assert abs(sv.prey_angle[-1] - pm.prey_angle[-1]) < ANGLE_TOL_RAD, (sv.prey_angle[-1], pm.prey_angle[-1])
    if pos:
        v0 = max(np.abs(sv.rob_vel[0]).max(initial=0.0), np.abs(sv.prey_vel[0]).max()) * math.sqrt(2)
        d = max(
            np.abs(sv.rob_pos[-1] - pm.rob_pos[-1]).max(initial=0.0),
            np.abs(sv.prey_pos[-1] - pm.prey_pos[-1]).max(),
        )
        assert d < v0 * world_.dt + POS_TOL_M, d


def _pymunk_case(name):
    if name.startswith("off-centre impact"):
        # until just before the driving robot catches up again (pymunk, without a
        # restitution threshold, would bounce that slow second contact)
        return _impact_world(float(name.split()[-1]), 0.4, 20)
    cfg = _cfg("prey_mass=3")
    fric = cfg["prey"]["friction_coeff"] * 3.0 * cfg["sim"]["gravity_mps2"]
    if name == "off-centre force against friction":
        # at a corner, in a world-fixed direction: it turns and swings like a pendulum
        return World(cfg, (), (*PREY_AT, 0.0, 0.0), 150, prey_force=(0.0, 1.1 * fric), force_at=(0.9, -0.7))
    if name == "spinning and sliding, stopped by friction":
        # compared while it still slides and spins (it stops in 0.18 s and 0.26 s)
        return World(cfg, (), (*PREY_AT, 2.0, -0.8), 15, prey_spin=(0.2, 4.0))
    if name == "two robots pushing off centre":
        rr = cfg["robot"]["radius_m"]
        u = cfg["robot"]["motor"]["voltage_max_v"]
        # touching (1e-6 m deep), right of the centre: their stall torque 1.5 x 23.5 N m
        # beats the floor's 23.2 N m, their push 47 N its 35 N
        y0 = PREY_AT[1] - 0.7 - rr + 1e-6
        robots = tuple(Robot(PREY_AT[0] + dx, y0, math.pi / 2, volt=(u, u)) for dx in (0.55, 0.95))
        return World(cfg, robots, (*PREY_AT, 0.0, 0.0), 300)
    free = _free("prey_mass=3")
    if name == "free polygon turning into a wall":
        return World(free, (), (12.6, 5.0, 0.6, 0.1), 100, prey_spin=(0.4, 0.8))
    if name == "free polygon into a pillar":
        return World(_free("prey_mass=3", "scenario.discs=[[9.0,5.4,0.3]]"), (), (7.0, 5.0, 0.8, 0.0), 100)
    if name == "free polygon into a slanted segment":
        seg = "scenario.segments=[[9.0,3.0,9.6,7.0]]"
        return World(_free("prey_mass=3", seg), (), (7.6, 5.0, 0.7, 0.1), 100, prey_spin=(0.1, 0.0))
    raise KeyError(name)


PYMUNK = [
    "off-centre impact 0.3",
    "off-centre impact 0.8",
    "off-centre force against friction",
    "spinning and sliding, stopped by friction",
    "two robots pushing off centre",
    "free polygon turning into a wall",
    "free polygon into a pillar",
    "free polygon into a slanted segment",
]


@pytest.mark.parametrize("case", PYMUNK)
def test_polygon_against_pymunk(case):
    world_ = _pymunk_case(case)
    sv, pm = H.run(world_), pymunk_ref.run(world_)
    # something acted on the prey in the run (a contact, friction or the force), in both
    for tr in (sv, pm):
        acted = (
            np.abs(np.diff(tr.prey_vel, axis=0)).max() > 1e-3 or np.abs(np.diff(tr.prey_omega)).max() > 1e-3
        )
        assert acted, f"{case}: nothing acted on the prey"
    _compare(world_, sv, pm)


# ---------------------------------------------------------------------------- whole trials


@pytest.mark.slow
def test_polygon_trials_rotate_and_transport():
    """scenario=polygon end to end: finite, the prey turns in some trials (its recorded
    angle; the 2.0 x 1.4 m rectangle's floor friction torque holds it straight in most), and
    the swarm transports it in a reasonable share of them (measured in docs/scenarios.md)."""
    from conftest import PREV_FIT_CONSTANTS

    from swarmvec import batch
    from swarmvec import config as C

    # the constants these figures were measured with: with conf/'s, fitted for the disc, the
    # rectangle is rarely transported (docs/scenarios.md)
    plan = C.expand(["scenario=polygon", "prey_mass=3", *PREV_FIT_CONSTANTS])
    b = batch.make_batch([p.config for p in plan.points], 10, 1)
    batch.run(b)
    st = b.state
    assert (st.status == 0).all()
    turned = np.nanmax(np.abs(b.rec.prey_th), axis=1)
    assert (turned > np.radians(1)).any() and (turned > 0).sum() >= 3, np.degrees(turned)
    assert (st.transport_step >= 0).sum() >= 4
