"""Closed-form physics: collisions (eq. 2.8), friction (eq. 2.7), the motor's steady
speed (eq. 2.2 + 2.5), IR ranges (2.2.3), with the thesis's constants from conf/."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import compose

from swarmvec import batch, contacts, dynamics, sensors
from swarmvec.world import World

WIDTH, HEIGHT = 14.0, 10.0


def bodies(*specs):
    """Arrays for contacts.solve_all from (x, y, vx, vy, radius, mass, restitution) tuples;
    the last body is the prey (floor friction acts on it when the budget is > 0)."""
    cols = list(zip(*specs, strict=True))
    px, py, vx, vy, rad, m, e = (np.array(c, dtype=float) for c in cols)
    return px, py, vx, vy, rad, 1.0 / m, e


def solve(
    phys, px, py, vx, vy, rad, inv_m, rest, budget=0.0, width=WIDTH, height=HEIGHT, heading=None, grip=0.0
):
    """One step's contact solve with the thesis's settings; budget: the prey's floor
    friction impulse (0: a free body); heading: the robots' headings (rad), grip: their
    wheels' sideways impulse budget (0: none, a robot is a free disc)."""
    a = np.zeros(len(px)) if heading is None else np.asarray(heading, float)
    sim = phys.sim
    return contacts.solve_all(
        px,
        py,
        vx,
        vy,
        rad,
        inv_m,
        rest,
        len(px),
        width,
        height,
        phys.arena.wall_restitution,
        int(sim.contact_iterations),
        sim.dt_s,
        budget,
        sim.contact_slop_m,
        sim.contact_bias,
        sim.restitution_threshold_mps,
        np.cos(a),
        np.sin(a),
        grip,
    )


# ---------------------------------------------------------------------------- collisions, eq. 2.8


@pytest.mark.parametrize("who", ["robot-robot", "robot-prey"])
@pytest.mark.parametrize("va,vb", [(0.5, -0.3), (0.4, 0.0), (0.45, 0.1)])
def test_head_on_collision_conserves_momentum_and_applies_restitution(phys, who, va, vb):
    r, m, e = phys.robot.radius_m, phys.robot.mass_kg, phys.robot.restitution
    pr = phys.prey
    rb, mb, eb = (r, m, e) if who == "robot-robot" else (pr.radius_m, pr.mass_kg, pr.restitution)
    dt = phys.sim.dt_s
    gap = 0.5 * (va - vb) * dt  # they would overlap after this step
    b = bodies((5.0, 5.0, va, 0.0, r, m, e), (5.0 + r + rb + gap, 5.0, vb, 0.0, rb, mb, eb))
    vx, vy = b[2], b[3]
    solve(phys, *b)
    assert m * vx[0] + mb * vx[1] == pytest.approx(m * va + mb * vb, rel=1e-12)
    e_pair = min(e, eb)  # eq. 2.8: the smaller restitution
    assert vx[1] - vx[0] == pytest.approx(-e_pair * (vb - va), rel=1e-12)
    assert vy[0] == 0.0 and vy[1] == 0.0


def test_oblique_collision_keeps_tangential_velocity(phys):
    """The impulse acts along the contact normal only (contacts are frictionless); the
    normal is the one between the predicted positions (thesis 2.2.5: detection at the
    candidate positions)."""
    r, m, e, dt = phys.robot.radius_m, phys.robot.mass_kg, phys.robot.restitution, phys.sim.dt_s
    n0 = np.array([np.cos(0.6), np.sin(0.6)])
    pa = np.array([5.0, 5.0])
    pb = pa + n0 * (2 * r + 0.001)
    va = 0.4 * n0 + 0.2 * np.array([-n0[1], n0[0]])
    vb = -0.1 * n0 - 0.3 * np.array([-n0[1], n0[0]])
    gap = (pb + vb * dt) - (pa + va * dt)
    n = gap / np.linalg.norm(gap)
    t = np.array([-n[1], n[0]])
    b = bodies((*pa, *va, r, m, e), (*pb, *vb, r, m, e))
    solve(phys, *b)
    v_after = np.stack([b[2], b[3]], axis=1)
    assert v_after[0] @ t == pytest.approx(va @ t, rel=1e-12)
    assert v_after[1] @ t == pytest.approx(vb @ t, rel=1e-12)
    assert (v_after[1] - v_after[0]) @ n == pytest.approx(-e * (vb - va) @ n, rel=1e-12)
    assert m * v_after.sum(axis=0) == pytest.approx(m * (va + vb), rel=1e-12)


def test_separating_bodies_get_no_impulse(phys):
    r, m, e = phys.robot.radius_m, phys.robot.mass_kg, phys.robot.restitution
    overlap = phys.sim.contact_slop_m  # within the slop: nothing to push out
    b = bodies((5.0, 5.0, -0.1, 0.0, r, m, e), (5.0 + 2 * r - overlap, 5.0, 0.1, 0.0, r, m, e))
    solve(phys, *b)
    assert (b[2][0], b[2][1]) == (-0.1, 0.1)


def test_slow_approach_is_inelastic_and_stops_at_contact(phys):
    """Below the restitution threshold an approach does not rebound: the pair ends the
    step just touching (the speculative contact closes the gap, no more)."""
    r, m, e, dt = phys.robot.radius_m, phys.robot.mass_kg, phys.robot.restitution, phys.sim.dt_s
    v = 0.5 * phys.sim.restitution_threshold_mps
    gap = 0.25 * v * dt
    b = bodies((5.0, 5.0, v, 0.0, r, m, e), (5.0 + 2 * r + gap, 5.0, 0.0, 0.0, r, m, e))
    px, vx = b[0], b[2]
    solve(phys, *b)
    assert m * vx.sum() == pytest.approx(m * v, rel=1e-12)
    assert (px[1] + vx[1] * dt) - (px[0] + vx[0] * dt) == pytest.approx(2 * r, abs=1e-12)


@pytest.mark.parametrize("wall", ["left", "right", "bottom", "top"])
def test_robot_bounces_off_a_wall(phys, wall):
    r, m, e = phys.robot.radius_m, phys.robot.mass_kg, phys.robot.restitution
    v = 0.4
    pos, vel = {
        "left": ((r + 0.001, 5.0), (-v, 0.1)),
        "right": ((WIDTH - r - 0.001, 5.0), (v, 0.1)),
        "bottom": ((5.0, r + 0.001), (0.1, -v)),
        "top": ((5.0, HEIGHT - r - 0.001), (0.1, v)),
    }[wall]
    b = bodies((*pos, *vel, r, m, e))
    solve(phys, *b)
    e_wall = min(e, phys.arena.wall_restitution)
    normal_axis = 0 if wall in ("left", "right") else 1
    after = (b[2][0], b[3][0])
    assert after[normal_axis] == pytest.approx(-e_wall * vel[normal_axis], rel=1e-12)  # v -> -e v
    assert after[1 - normal_axis] == vel[1 - normal_axis]  # no friction


def test_robot_bounces_out_of_a_corner(phys):
    r = phys.robot.radius_m
    b = bodies((r + 0.001, r + 0.001, -0.3, -0.25, r, 3.0, 0.5))
    solve(phys, *b)
    assert (b[2][0], b[3][0]) == pytest.approx((0.15, 0.125))


# ---------------------------------------------------------------------------- friction, eq. 2.7


@pytest.mark.parametrize("v0", [0.3, 1.0, 2.5])
def test_sliding_prey_stopping_time_and_distance(phys, v0):
    """Eq. 2.7 takes mu g dt off the speed each step: the prey stops after v0/(mu g) s,
    having slid v0^2/(2 mu g) m, up to the Euler error (one step's worth)."""
    mu, g, dt, m = phys.prey.friction_coeff, phys.sim.gravity_mps2, phys.sim.dt_s, phys.prey.mass_kg
    heading = np.array([0.8, -0.6])
    v = v0 * heading
    pos = np.array([7.0, 5.0])
    start = pos.copy()
    steps = 0
    while np.hypot(*v) > 0.0:
        b = bodies((*pos, *v, phys.prey.radius_m, m, phys.prey.restitution))
        solve(phys, *b, budget=mu * m * g * dt)
        v = np.array([b[2][0], b[3][0]])
        pos += v * dt  # positions advance after friction (2.2.5, step 5)
        steps += 1
        assert steps < 10_000
    assert steps * dt == pytest.approx(v0 / (mu * g), abs=dt)
    assert np.linalg.norm(pos - start) == pytest.approx(v0**2 / (2 * mu * g), abs=v0 * dt)
    assert (pos - start) / np.linalg.norm(pos - start) == pytest.approx(heading)  # straight line


@pytest.mark.parametrize("passes", [5, 40])
def test_friction_holds_a_prey_pushed_below_mu_m_g(phys, passes):
    """A robot driving into a prey at rest, with less than mu m g dt of momentum to give,
    leaves the prey exactly at rest and itself all but stopped against it (no rebound,
    no creep). Each pass halves what is left of its approach (Gauss-Seidel on the contact
    and the friction): with the thesis's five passes 1/32 is left, which the contact
    slop absorbs; with 40 nothing."""
    r, m, e, dt = phys.robot.radius_m, phys.robot.mass_kg, phys.robot.restitution, phys.sim.dt_s
    mp, mu, g = phys.prey.mass_kg, phys.prey.friction_coeff, phys.sim.gravity_mps2
    v = 0.9 * mu * mp * g * dt / m  # 90 % of the budget, below the rebound speed
    assert v < phys.sim.restitution_threshold_mps
    b = bodies(
        (5.0, 5.0, v, 0.0, r, m, e),
        (5.0 + r + phys.prey.radius_m, 5.0, 0.0, 0.0, phys.prey.radius_m, mp, phys.prey.restitution),
    )
    p = phys.copy()
    p.sim.contact_iterations = passes
    solve(p, *b, budget=mu * mp * g * dt)
    assert b[2][1] == 0.0 and b[3][1] == 0.0  # the prey did not move
    # the robot all but stopped (the passes end once nothing changes by contacts.SETTLED)
    assert 0.0 <= b[2][0] <= max(v * 0.5**passes * (1 + 1e-6), contacts.SETTLED)


def test_sliding_prey_in_the_engine():
    """The same through the whole engine: a prey launched at 2 m/s, far from robots
    and walls, stops where eq. 2.7 says, and the trial's path length says so too."""
    cfg = compose("strategy=random_walk", "n_robots=1", "sim.max_steps=60", "record_every_s=0.01")
    b = batch.make_batch([cfg], 1, 0)
    v0 = 2.0
    b.state.prey_vx[:] = -v0  # towards the nest side, 10 m of floor ahead
    batch.run(b)
    mu, g, dt = cfg["prey"]["friction_coeff"], cfg["sim"]["gravity_mps2"], cfg["sim"]["dt_s"]
    x0 = cfg["prey"]["x_m"]
    slid = x0 - b.state.prey_x[0]
    assert slid == pytest.approx(v0**2 / (2 * mu * g), abs=v0 * dt)
    assert b.state.path_m[0] == pytest.approx(slid, rel=1e-12)
    assert b.state.prey_y[0] == cfg["prey"]["y_m"]
    speed = b.rec.prey_speed[0]
    stop = int(np.argmax(speed == 0.0))
    assert stop * dt == pytest.approx(v0 / (mu * g), abs=dt)
    assert np.all(np.diff(speed[1 : stop + 1]) < 0) and np.all(speed[stop:] == 0.0)


def test_straightness_metrics_in_the_engine():
    """The trials table's straightness columns: a prey sliding along -x strays from the
    start-nest line by the slide times the sine of the angle between them; one launched
    hard enough at the top wall touches it (its rim reaches the wall), a slower one does
    not, and its closest gap is what the arena says."""
    from swarmvec.columns import WALL_TOUCH_M

    cfg = compose("strategy=random_walk", "n_robots=1", "sim.max_steps=150")
    x0, y0 = cfg["prey"]["x_m"], cfg["prey"]["y_m"]
    r, h = cfg["prey"]["radius_m"], cfg["arena"]["height_m"]
    nest = np.array([cfg["arena"]["nest_x_m"], cfg["arena"]["nest_y_m"]])
    u = (nest - [x0, y0]) / np.linalg.norm(nest - [x0, y0])
    b = batch.make_batch([cfg], 2, 0)
    b.state.prey_vx[0] = -2.0  # along -x
    b.state.prey_vy[1] = 2.0  # at the top wall, too slow to reach it
    batch.run(b)
    slid = x0 - b.state.prey_x[0]
    assert b.state.line_dev_m[0] == pytest.approx(slid * abs(u[1]), rel=1e-9)
    assert b.state.wall_gap_m[0] == pytest.approx(min(h - y0 - r, 14.0 - x0 - r))
    mu, g = cfg["prey"]["friction_coeff"], cfg["sim"]["gravity_mps2"]
    assert b.state.wall_gap_m[1] == pytest.approx(h - y0 - r - 4.0 / (2 * mu * g), abs=0.03)
    assert b.state.wall_gap_m[1] > WALL_TOUCH_M
    # on a frictionless floor, slower than the restitution threshold: it reaches the wall
    free = compose("strategy=random_walk", "n_robots=1", "sim.max_steps=2000", "prey.friction_coeff=0")
    b = batch.make_batch([free], 1, 0)
    b.state.prey_vy[0] = 0.5 * free["sim"]["restitution_threshold_mps"]
    batch.run(b)
    assert (
        0.0 <= -b.state.wall_gap_m[0] <= free["sim"]["contact_slop_m"]
        or 0.0 <= b.state.wall_gap_m[0] <= WALL_TOUCH_M
    )


# ---------------------------------------------------------------------------- motor steady state


@pytest.mark.parametrize("volt", [3.0, 6.0, 12.0, -8.0])
@pytest.mark.parametrize("gear", [None, 10.0, 30.0])
def test_constant_voltage_reaches_steady_speed(phys, volt, gear):
    rb, mo = phys.robot, phys.robot.motor
    motor = (
        mo.torque_const_nmpa,
        mo.emf_const_vspr,
        mo.resistance_ohm,
        mo.coulomb_nm,
        mo.viscous_nmspr,
        mo.gear_ratio if gear is None else gear,
    )
    v, w = 0.0, 0.0
    for _ in range(20_000):  # 200 s: many time constants
        v, w = dynamics.advance_velocity(
            v,
            w,
            volt,
            volt,
            phys.sim.dt_s,
            rb.mass_kg,
            rb.inertia_kgm2,
            rb.lin_damping_nspm,
            rb.rot_damping_nms,
            rb.radius_m,
            rb.wheel_radius_m,
            *motor,
        )
    want = math.copysign(
        dynamics.steady_speed(abs(volt), rb.mass_kg, rb.lin_damping_nspm, rb.wheel_radius_m, *motor), volt
    )
    assert v == pytest.approx(want, rel=1e-9)
    assert w == 0.0


def test_thesis_motor_constants_are_physical(phys):
    """The motor's design targets (docs/physics.md): top speed of the order of 0.5 m/s,
    stall push of the order of 30 N, and one robot alone cannot move the light prey (mu m g = 35 N)."""
    rb, mo = phys.robot, phys.robot.motor
    motor = (
        mo.torque_const_nmpa,
        mo.emf_const_vspr,
        mo.resistance_ohm,
        mo.coulomb_nm,
        mo.viscous_nmspr,
        mo.gear_ratio,
    )
    top = dynamics.steady_speed(mo.voltage_max_v, rb.mass_kg, rb.lin_damping_nspm, rb.wheel_radius_m, *motor)
    assert 0.25 < top < 1.0
    stall_push = (
        2 * mo.gear_ratio * mo.torque_const_nmpa * mo.voltage_max_v / mo.resistance_ohm / rb.wheel_radius_m
    )
    assert 15.0 < stall_push < 60.0
    assert stall_push < phys.prey.friction_coeff * phys.prey.mass_kg * phys.sim.gravity_mps2


# ---------------------------------------------------------------------------- IR rays

RANGE = 0.8


def ir(i, angle, n_rays, x, y, phi, prey=(50.0, 50.0, 1.0), width=WIDTH, height=HEIGHT, robot_r=0.2):
    d = sensors.ir_distance(
        i,
        angle,
        n_rays,
        np.pi / 3,
        np.asarray(x, float),
        np.asarray(y, float),
        np.asarray(phi, float),
        len(x),
        robot_r,
        World(width, height, *prey),
        RANGE,
    )
    return d, sensors.proximity(d, RANGE)


@pytest.mark.parametrize("d", [0.05, 0.3, 0.5, 0.79])
def test_ir_straight_ray_against_a_wall(d):
    """A ray along the heading from the rim reads 1 - d/range for a wall d m ahead."""
    x = WIDTH - 0.2 - d
    dist, prox = ir(0, 0.0, 1, [x], [5.0], [0.0])
    assert dist == pytest.approx(d, rel=1e-12)
    assert prox == pytest.approx(1 - d / RANGE, rel=1e-12)


@pytest.mark.parametrize("d", [0.1, 0.4, 0.7])
def test_ir_thesis_sensor_against_a_wall(d):
    """The thesis's sensor at +pi/4 with rays at +-pi/6 around it: facing a wall, the ray
    nearest the normal (at pi/4 - pi/6 = 15 deg) hits first, at d/cos(15 deg)."""
    r = 0.2
    sx_to_wall = d * np.cos(np.pi / 12)  # so that the hit is d along the ray
    x = WIDTH - sx_to_wall - r * np.cos(np.pi / 4)
    dist, prox = ir(0, np.pi / 4, 3, [x], [5.0], [0.0])
    assert dist == pytest.approx(d, rel=1e-12)
    assert prox == pytest.approx(1 - d / RANGE, rel=1e-12)
    # the sensor at -pi/4 sees the same wall the same way (mirror image)
    assert ir(0, -np.pi / 4, 3, [x], [5.0], [0.0])[0] == pytest.approx(d, rel=1e-12)


@pytest.mark.parametrize("d", [0.05, 0.35, 0.75])
@pytest.mark.parametrize("target", ["prey", "robot"])
def test_ir_against_a_circle(d, target):
    """The middle ray aimed at a circle's centre hits its rim at |c - s| - radius; the
    rays at +-30 deg meet it farther away."""
    r, heading = 0.2, 0.7
    a0 = heading + np.pi / 4
    s = np.array([5.0 + r * np.cos(a0), 4.0 + r * np.sin(a0)])
    radius = 1.0 if target == "prey" else r
    c = s + (d + radius) * np.array([np.cos(a0), np.sin(a0)])
    if target == "prey":
        dist, prox = ir(0, np.pi / 4, 3, [5.0], [4.0], [heading], prey=(*c, 1.0))
    else:
        dist, prox = ir(0, np.pi / 4, 3, [5.0, c[0]], [4.0, c[1]], [heading, 0.0])
    assert dist == pytest.approx(d, rel=1e-9)
    assert prox == pytest.approx(1 - d / RANGE, rel=1e-9)


def test_ir_reads_zero_when_nothing_is_in_range():
    dist, prox = ir(0, np.pi / 4, 3, [7.0], [5.0], [0.0])
    assert dist > RANGE and prox == 0.0
    # just out of range: still 0
    x = WIDTH - 0.2 - 0.8001
    assert ir(0, 0.0, 1, [x], [5.0], [0.0])[1] == 0.0


def test_the_polygon_dispatch_reads_the_contact_scratch_argument():
    """physics.polygon_step picks its compiled version by the contact scratch's length,
    found at CS_ARG among its arguments: that must be `cs`."""
    import inspect

    from swarmvec import physics

    fn = getattr(physics._polygon_step, "py_func", physics._polygon_step)
    assert list(inspect.signature(fn).parameters).index("cs") == physics.CS_ARG
