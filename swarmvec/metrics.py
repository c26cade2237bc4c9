"""The metrics stage: each step's prey path length, the decimated records, and the end of
a trial (transported, out of steps, or a non-finite state). Per-trial metrics come from
these per-step counters, not from the decimated samples (tables.py)."""

import numpy as np
from numba import njit
from numba.extending import overload

from .jitflags import INTERNAL
from .shapes import POLYGON
from .world import none_type

STATUS_OK, STATUS_NONFINITE = 0, 1
# how a step ended, as bits (a trial can reach the nest in a step that also went non-finite)
RUNNING, TRANSPORTED, OUT_OF_STEPS, NONFINITE = 0, 1, 2, 4


@njit(cache=True, inline="always", **INTERNAL)
def wall_gap(prey, p, poly):
    """Gap (m) between the prey's rim (`prey` = [x, y, vx, vy, angle, ...]) and the nearest
    wall (a polygon's: its nearest vertex's). poly: the trial's outline (world.polygon_of),
    None in a batch of discs, which then compiles no polygon code."""
    if p.prey_shape.kind == POLYGON:
        return polygon_wall_gap(poly, prey, p)
    gx = min(prey[0], p.arena.width_m - prey[0])
    gy = min(prey[1], p.arena.height_m - prey[1])
    return min(gx, gy) - p.prey.radius_m


def polygon_wall_gap(poly, prey, p):
    """`_polygon_wall_gap`; compiled for a batch of discs (poly None), the constant inf:
    never reached, no point has a polygon prey."""
    return np.inf if poly is None else _polygon_wall_gap(prey, p)


@overload(polygon_wall_gap)
def _polygon_wall_gap_typed(poly, prey, p):
    if none_type(poly):
        return lambda poly, prey, p: np.inf
    return lambda poly, prey, p: _polygon_wall_gap(prey, p)


@njit(cache=True)
def _polygon_wall_gap(prey, p):
    body = p.prey_shape
    c = np.cos(prey[4])
    s = np.sin(prey[4])
    gap = np.inf
    for k in range(body.n):
        x = prey[0] + c * body.v[k, 0] - s * body.v[k, 1]
        y = prey[1] + s * body.v[k, 0] + c * body.v[k, 1]
        gap = min(gap, min(min(x, p.arena.width_m - x), min(y, p.arena.height_m - y)))
    return gap


@njit(cache=True, inline="always", **INTERNAL)
def start_line(p):
    """Unit vector (ux, uy) from the prey's start to the nest (straightness, Fig. 4.1)."""
    ux = p.arena.nest_x_m - p.prey.x_m
    uy = p.arena.nest_y_m - p.prey.y_m
    length = np.sqrt(ux * ux + uy * uy)
    if length > 0.0:
        ux /= length
        uy /= length
    return ux, uy


@njit(cache=True, inline="always", **INTERNAL)
def step(s, prey, ox, oy, rb, n, p, line, poly):
    """After a trial's step s - 1 -> s, in which the prey (`prey` = [x, y, vx, vy, angle,
    angular velocity]) moved
    from (ox, oy): (the distance it travelled, m; its rim's gap to the nearest wall, m; its
    centre's distance from the start-nest `line` (start_line), m; how the step ended:
    RUNNING or the bits TRANSPORTED, OUT_OF_STEPS, NONFINITE). rb: the trial's state.Robots;
    poly: its outline (wall_gap)."""
    travelled = np.sqrt((prey[0] - ox) ** 2 + (prey[1] - oy) ** 2)
    # straightness (thesis Fig. 4.1): closest approach to a wall, largest distance from the line
    gap = wall_gap(prey, p, poly)
    dev = abs((prey[0] - p.prey.x_m) * line[1] - (prey[1] - p.prey.y_m) * line[0])
    end = RUNNING
    dnx = prey[0] - p.arena.nest_x_m
    dny = prey[1] - p.arena.nest_y_m
    if dnx * dnx + dny * dny < p.sim.success_dist_m**2:
        end = TRANSPORTED
    elif s >= p.sim.max_steps:
        end = OUT_OF_STEPS
    # velocities too: the arena clamp turns an infinite position back into a finite one
    finite = np.isfinite(prey[0]) and np.isfinite(prey[1]) and np.isfinite(prey[2]) and np.isfinite(prey[3])
    if p.prey_shape.kind == POLYGON:
        finite = finite and np.isfinite(prey[4]) and np.isfinite(prey[5])
    x = rb.x
    y = rb.y
    phi = rb.phi
    speed = rb.speed
    lat = rb.lat_speed
    yaw = rb.yaw_rate
    for i in range(n):
        finite = (
            finite
            and np.isfinite(x[i])
            and np.isfinite(y[i])
            and np.isfinite(phi[i])
            and np.isfinite(lat[i])
            and np.isfinite(speed[i])
            and np.isfinite(yaw[i])
        )
    if not finite:
        end |= NONFINITE
    return travelled, gap, dev, end


@njit(cache=True, inline="always", **INTERNAL)
def finish(st, t, s, end):
    """Write how trial t ended at step s into State `st` (done, status, transport_step)."""
    if end & TRANSPORTED:
        st.transport_step[t] = s
    if end & NONFINITE:
        st.status[t] = STATUS_NONFINITE
    if end != RUNNING:
        st.done[t] = True


@njit(cache=True, inline="always", **INTERNAL)
def record(t, k, rec, prey, rb, n, pusher):
    """Sample k of trial t (nothing past the records' end): the prey (`prey` = [x, y, vx,
    vy, th, om]), the robots in a pushing state (`pusher`: (n_states,) bool), robots if kept."""
    prey_x = rec.prey_x
    prey_y = rec.prey_y
    prey_th = rec.prey_th
    prey_speed = rec.prey_speed
    pushers = rec.pushers
    robot_x = rec.robot_x
    robot_y = rec.robot_y
    robot_phi = rec.robot_phi
    robot_state = rec.robot_state
    robot_led = rec.robot_led
    x = rb.x
    y = rb.y
    phi = rb.phi
    fsm_state = rb.fsm_state
    led = rb.led
    if k >= prey_x.shape[1]:
        return
    prey_x[t, k] = prey[0]
    prey_y[t, k] = prey[1]
    prey_th[t, k] = prey[4]
    prey_speed[t, k] = np.sqrt(prey[2] ** 2 + prey[3] ** 2)
    c = 0
    for i in range(n):
        if pusher[fsm_state[i]]:
            c += 1
    pushers[t, k] = c
    if robot_x.shape[1] > 0:
        for i in range(n):
            robot_x[t, k, i] = x[i]
            robot_y[t, k, i] = y[i]
            robot_phi[t, k, i] = phi[i]
            robot_state[t, k, i] = fsm_state[i]
            robot_led[t, k, i] = led[i]
