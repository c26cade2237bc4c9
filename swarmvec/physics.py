"""One physics step of one trial's bodies (thesis 2.2.5, Fig. 2.1 steps 4-5): motors and
body dynamics, contacts, the prey's floor friction, positions. The engine calls `step`
once per time step after the robots have chosen their motor voltages; tests drive the
same function directly (tests/test_crosscheck.py), so what they check is what runs.

Bodies: robots 0..n-1 and the prey; the prey's state is passed as `prey` =
[x, y, vx, vy, angle, angular velocity] (m, m/s, rad, rad/s), in and out. A disc prey
(the thesis's) is solved by contacts.solve and never turns (its frictionless contacts push
through its centre; its last two entries are not read); a polygon prey (shapes.py) by
contacts.solve_polygon, with its rotation and the floor's friction torque.

Sideways motion of a robot (robot.sideways): the thesis's robots move along their
heading (eq. 2.6d-e) and its collision response may push them any way; `skid` keeps
that: the contacts are solved for free discs, the bodies move with the velocities the
solve left, and a robot then keeps only the speed along its heading (its motors see it
next step; the sideways slip ends with the step, as if its wheels damped it at once).
`grip` gives the wheels sideways Coulomb friction in the solve instead (contacts.py).

Positions are clamped to the arena afterwards: a guard only, the wall contacts keep
bodies inside to within the contact slop (and the obstacle contacts out of obstacles).
"""

import numpy as np
from numba import njit
from numba.extending import overload

from . import jitflags  # noqa: F401  (Numba's cache saved under a lock: cachelock.py)
from .contacts import solve, solve_polygon
from .dynamics import advance_velocity
from .params import SIDEWAYS_GRIP
from .shapes import POLYGON


@njit(cache=True, inline="always")
def step(
    x,
    y,
    phi,
    speed,
    lat,
    yaw,
    u_l,
    u_r,
    n,
    prey,
    bx,
    by,
    bvx,
    bvy,
    hx,
    hy,
    brad,
    binv,
    brest,
    nb,
    nb_cnt,
    cs,
    p,
    obst,
):
    """Advance robots 0..n-1 (pose x, y, phi; forward and sideways speed, yaw rate) under
    motor voltages u_l, u_r (V) and the prey (`prey`) by one step of p.sim.dt_s, in place.

    bx, by, bvx, bvy: (n+1,) and hx, hy: (n,) scratch; brad, binv, brest: (n+1,) radius, inverse mass and
    restitution of each body (the prey last); nb, nb_cnt: neighbour lists (neighbours.py);
    cs: contact scratch (contacts.scratch(n, number of obstacles, a polygon's vertices)); p: the grid point's
    params.POINT record; obst: its obstacles (p.scenario, obstacles.py), or None for a batch
    with none at any point (world.obstacles_of: then compiled without their contacts).
    Returns the number of contact passes the solve made (the engine's profile counts them).
    """
    dt = p.sim.dt_s
    rr = p.robot.radius_m
    width = p.arena.width_m
    height = p.arena.height_m
    prey_r = p.prey.radius_m
    rb = p.robot
    mo = p.robot.motor
    grip = rb.sideways == SIDEWAYS_GRIP  # else skid: the sideways slip ends with the step
    grip_budget = rb.wheel_grip_coeff * rb.mass_kg * p.sim.gravity_mps2 * dt if grip else 0.0
    # velocities (eq. 2.2, 2.5, 2.6a-b), then the bodies' velocity vectors (eq. 2.6d-e)
    for i in range(n):
        speed[i], yaw[i] = advance_velocity(
            speed[i],
            yaw[i],
            u_l[i],
            u_r[i],
            dt,
            rb.mass_kg,
            rb.inertia_kgm2,
            rb.lin_damping_nspm,
            rb.rot_damping_nms,
            rr,
            rb.wheel_radius_m,
            mo.torque_const_nmpa,
            mo.emf_const_vspr,
            mo.resistance_ohm,
            mo.coulomb_nm,
            mo.viscous_nmspr,
            mo.gear_ratio,
        )
        bx[i] = x[i]
        by[i] = y[i]
        hx[i] = np.cos(phi[i])
        hy[i] = np.sin(phi[i])
        bvx[i] = speed[i] * hx[i] - lat[i] * hy[i]
        bvy[i] = speed[i] * hy[i] + lat[i] * hx[i]
    bx[n] = prey[0]
    by[n] = prey[1]
    bvx[n] = prey[2]
    bvy[n] = prey[3]
    friction = p.prey.friction_coeff * p.prey.mass_kg * p.sim.gravity_mps2 * dt
    # fmt: off
    passes = polygon_step(
        x, y, phi, speed, lat, yaw, n, prey, bx, by, bvx, bvy, hx, hy,
        brad, binv, brest, nb, nb_cnt, grip_budget, grip, cs, p, friction,
    )
    # fmt: on
    if passes > 0:  # a polygon prey, solved and moved
        return passes
    # contacts (eq. 2.8), the prey's floor friction (eq. 2.7) and the wheels' sideways grip,
    # solved together
    passes = solve(
        bx,
        by,
        bvx,
        bvy,
        brad,
        binv,
        brest,
        n,
        nb,
        nb_cnt,
        width,
        height,
        p.arena.wall_restitution,
        p.sim.contact_iterations,
        dt,
        friction,
        p.sim.contact_slop_m,
        p.sim.contact_bias,
        p.sim.restitution_threshold_mps,
        hx,
        hy,
        grip_budget,
        cs[:N_DISC_SCRATCH],  # the disc's scratch (the rest, if any, is solve_polygon's)
        obst,
    )
    # positions with the velocities the solve left (eq. 2.6c-g); a robot keeps the speed along
    # its heading (which its motors see next step) and, with grip, its sideways slide
    for i in range(n + 1):
        bx[i] += bvx[i] * dt
        by[i] += bvy[i] * dt
    for i in range(n):
        x[i] = min(max(bx[i], rr), width - rr)
        y[i] = min(max(by[i], rr), height - rr)
        speed[i] = bvx[i] * hx[i] + bvy[i] * hy[i]
        lat[i] = -bvx[i] * hy[i] + bvy[i] * hx[i] if grip else 0.0
        phi[i] = phi[i] + yaw[i] * dt
    prey[2] = bvx[n]
    prey[3] = bvy[n]
    prey[0] = min(max(bx[n], prey_r), width - prey_r)
    prey[1] = min(max(by[n], prey_r), height - prey_r)
    return passes


N_DISC_SCRATCH = 12  # contacts.scratch's arrays a disc's solve reads; the rest are a polygon's


def polygon_step(*args):
    """`_polygon_step(*args)` when the contact scratch `cs` (args[CS_ARG]) has the polygon's
    arrays, else 0.

    Compiled by type (below): with a contact scratch of only the disc's arrays
    (engine.scratch, for a batch with no polygon prey) it is `return 0`, so a batch of
    discs never compiles the polygon's solver (about a quarter of the engine's compile)."""
    return _polygon_step(*args) if _with_scratch(args) else 0


CS_ARG = 21  # where the contact scratch stands in _polygon_step's arguments


def _with_scratch(args):
    """Whether the contact scratch in `args` (values, or their Numba types) has the
    polygon's arrays."""
    return len(args[CS_ARG]) != N_DISC_SCRATCH


def _no_polygon(*args):
    return 0


def _with_polygon(*args):
    return _polygon_step(*args)


@overload(polygon_step)
def _polygon_step_typed(*args):
    return _with_polygon if _with_scratch(args) else _no_polygon


# fmt: off
@njit(cache=True)
def _polygon_step(
    x, y, phi, speed, lat, yaw, n, prey, bx, by, bvx, bvy, hx, hy,
    brad, binv, brest, nb, nb_cnt, grip_budget, grip, cs, p, friction,
):
    # fmt: on
    """A polygon prey's solve and the robots' positions (as in `step`), when the grid
    point's prey is a polygon: returns the solve's contact passes (at least 1), else 0."""
    if p.prey_shape.kind != POLYGON:
        return 0
    passes = _polygon(
        bx, by, bvx, bvy, brad, binv, brest, n, nb, nb_cnt, hx, hy, grip_budget, cs, p, prey, friction
    )
    _move(x, y, phi, speed, lat, yaw, n, bx, by, bvx, bvy, hx, hy, grip, p)
    return passes


@njit(cache=True, inline="always")
def _move(x, y, phi, speed, lat, yaw, n, bx, by, bvx, bvy, hx, hy, grip, p):
    """The robots' positions after the solve (as in `step`)."""
    dt = p.sim.dt_s
    rr = p.robot.radius_m
    width = p.arena.width_m
    height = p.arena.height_m
    for i in range(n):
        bx[i] += bvx[i] * dt
        by[i] += bvy[i] * dt
        x[i] = min(max(bx[i], rr), width - rr)
        y[i] = min(max(by[i], rr), height - rr)
        speed[i] = bvx[i] * hx[i] + bvy[i] * hy[i]
        lat[i] = -bvx[i] * hy[i] + bvy[i] * hx[i] if grip else 0.0
        phi[i] = phi[i] + yaw[i] * dt


@njit(cache=True, inline="always")
def _polygon(bx, by, bvx, bvy, brad, binv, brest, n, nb, nb_cnt, hx, hy, grip_budget, cs, p, prey, friction):
    """The polygon prey's step: the solve with its rotation, then its pose (eq. 2.6c-g and
    the angle, th += om dt), clamped so that its outline stays in the arena. Returns the
    solve's contact passes."""
    dt = p.sim.dt_s
    body = p.prey_shape
    spin = friction * body.r_eff_m  # the floor's torque budget, mu m g r_eff dt
    passes, om = solve_polygon(
        bx,
        by,
        bvx,
        bvy,
        brad,
        binv,
        brest,
        n,
        nb,
        nb_cnt,
        p.arena.width_m,
        p.arena.height_m,
        p.arena.wall_restitution,
        p.sim.contact_iterations,
        dt,
        friction,
        p.sim.contact_slop_m,
        p.sim.contact_bias,
        p.sim.restitution_threshold_mps,
        hx,
        hy,
        grip_budget,
        cs,
        p.scenario,
        prey[4],
        prey[5],
        body,
        spin,
    )
    th = prey[4] + om * dt
    c = np.cos(th)
    s = np.sin(th)
    lo_x = 0.0  # the outline's extent about the centroid
    hi_x = 0.0
    lo_y = 0.0
    hi_y = 0.0
    for k in range(body.n):
        vx = c * body.v[k, 0] - s * body.v[k, 1]
        vy = s * body.v[k, 0] + c * body.v[k, 1]
        lo_x = min(lo_x, vx)
        hi_x = max(hi_x, vx)
        lo_y = min(lo_y, vy)
        hi_y = max(hi_y, vy)
    prey[0] = min(max(bx[n] + bvx[n] * dt, -lo_x), p.arena.width_m - hi_x)
    prey[1] = min(max(by[n] + bvy[n] * dt, -lo_y), p.arena.height_m - hi_y)
    prey[2] = bvx[n]
    prey[3] = bvy[n]
    prey[4] = th
    prey[5] = om
    return passes
