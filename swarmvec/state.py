"""Dynamic state of a batch: struct-of-arrays, batch first.

Robot fields are (n_trials, n_robots); prey and per-trial fields (n_trials,).
Trials of different swarm sizes share a batch: a trial uses robots [0, n_active).
"""

from __future__ import annotations

from typing import NamedTuple

import numba
import numpy as np
from numba import njit

from . import geometry as G
from . import params as P
from . import world as W
from .jitflags import INTERNAL
from .rng import STREAM_INIT, robot_key, uniform
from .shapes import POLYGON


class State(NamedTuple):
    # robots: true pose and velocities
    x: np.ndarray  # m
    y: np.ndarray  # m
    phi: np.ndarray  # rad, heading
    speed: np.ndarray  # m/s, forward (eq. 2.5a)
    lat_speed: np.ndarray  # m/s, sideways (to the left): a slide the wheels' grip has
    # not stopped yet (contacts.py)
    yaw_rate: np.ndarray  # rad/s (eq. 2.5b)
    # robots: what the brain knows and remembers
    x_est: np.ndarray  # m, odometry
    y_est: np.ndarray
    phi_est: np.ndarray
    walk_heading: np.ndarray  # rad, correlated random walk heading (odometry frame)
    mem_prey_x: np.ndarray  # m, last estimate of the prey's centre (odometry frame)
    mem_prey_y: np.ndarray
    fsm_state: np.ndarray  # int16
    t_in_state: np.ndarray  # int32, steps in the current state
    flags: np.ndarray  # int8, memory bits (fsm.F_*)
    led: np.ndarray  # int8, LED colour shown (sensors.LED_*)
    turn_dir: np.ndarray  # int8, avoidance turn chosen on entry (+1 left)
    circle_dir: np.ndarray  # int8, +1 circles the prey counter-clockwise
    prey_lost: np.ndarray  # int32, consecutive steps without the prey in view
    lead_lost: np.ndarray  # int32, consecutive steps without a leader in view
    anchor_x: np.ndarray  # m, odometry position at the last progress (stall events)
    anchor_y: np.ndarray
    still: np.ndarray  # int32, steps since the last progress (stall events)
    # prey
    prey_x: np.ndarray  # (n_trials,) m
    prey_y: np.ndarray
    prey_vx: np.ndarray  # m/s
    prey_vy: np.ndarray
    prey_th: np.ndarray  # rad, a polygon prey's orientation (a disc's stays 0)
    prey_om: np.ndarray  # rad/s, its angular velocity
    # trial bookkeeping
    step: np.ndarray  # int64, steps done
    done: np.ndarray  # bool
    status: np.ndarray  # int8: 0 ok, 1 non-finite state (engine.STATUS_*)
    transport_step: np.ndarray  # int64, step at which the prey reached the nest, -1 if not
    first_seen_step: np.ndarray  # int64, first step any robot saw the prey, -1 if none
    path_m: np.ndarray  # prey centroid path length, every step
    wall_gap_m: np.ndarray  # smallest gap between the prey's rim and a wall so far
    line_dev_m: np.ndarray  # largest distance of the prey's centre from the line
    # through its start and the nest, so far
    entries: np.ndarray  # (n_trials, n_states) int32, times each state was entered
    occupancy: np.ndarray  # (n_trials, n_states) int64, robot-steps in each state
    n_active: np.ndarray  # (n_trials,) int32, robots in this trial


class Robots(NamedTuple):
    """One trial's robot rows of State, (n_robots,) each: views, so the stages' writes go
    to the batch's arrays (fields as in State)."""

    x: np.ndarray
    y: np.ndarray
    phi: np.ndarray
    speed: np.ndarray
    lat_speed: np.ndarray
    yaw_rate: np.ndarray
    x_est: np.ndarray
    y_est: np.ndarray
    phi_est: np.ndarray
    walk_heading: np.ndarray
    mem_prey_x: np.ndarray
    mem_prey_y: np.ndarray
    fsm_state: np.ndarray
    t_in_state: np.ndarray
    flags: np.ndarray
    led: np.ndarray
    turn_dir: np.ndarray
    circle_dir: np.ndarray
    prey_lost: np.ndarray
    lead_lost: np.ndarray
    anchor_x: np.ndarray
    anchor_y: np.ndarray
    still: np.ndarray


@njit(cache=True, inline="always", **INTERNAL)
def robots(st, t):
    """The Robots views of trial t."""
    return Robots(
        st.x[t],
        st.y[t],
        st.phi[t],
        st.speed[t],
        st.lat_speed[t],
        st.yaw_rate[t],
        st.x_est[t],
        st.y_est[t],
        st.phi_est[t],
        st.walk_heading[t],
        st.mem_prey_x[t],
        st.mem_prey_y[t],
        st.fsm_state[t],
        st.t_in_state[t],
        st.flags[t],
        st.led[t],
        st.turn_dir[t],
        st.circle_dir[t],
        st.prey_lost[t],
        st.lead_lost[t],
        st.anchor_x[t],
        st.anchor_y[t],
        st.still[t],
    )


@njit(cache=True, **INTERNAL)
def copy_robots(dst, src):
    """Every field of Robots `src` into Robots `dst` (the same shapes), row to row. (A loop,
    not `dst.x[:] = src.x`: a slice assignment compiles NumPy's shape-mismatch message,
    string formatting and all, seconds of the cold compile.)"""
    for i in range(dst.x.shape[0]):
        dst.x[i] = src.x[i]
        dst.y[i] = src.y[i]
        dst.phi[i] = src.phi[i]
        dst.speed[i] = src.speed[i]
        dst.lat_speed[i] = src.lat_speed[i]
        dst.yaw_rate[i] = src.yaw_rate[i]
        dst.x_est[i] = src.x_est[i]
        dst.y_est[i] = src.y_est[i]
        dst.phi_est[i] = src.phi_est[i]
        dst.walk_heading[i] = src.walk_heading[i]
        dst.mem_prey_x[i] = src.mem_prey_x[i]
        dst.mem_prey_y[i] = src.mem_prey_y[i]
        dst.fsm_state[i] = src.fsm_state[i]
        dst.t_in_state[i] = src.t_in_state[i]
        dst.flags[i] = src.flags[i]
        dst.led[i] = src.led[i]
        dst.turn_dir[i] = src.turn_dir[i]
        dst.circle_dir[i] = src.circle_dir[i]
        dst.prey_lost[i] = src.prey_lost[i]
        dst.lead_lost[i] = src.lead_lost[i]
        dst.anchor_x[i] = src.anchor_x[i]
        dst.anchor_y[i] = src.anchor_y[i]
        dst.still[i] = src.still[i]


def robot_rows(n_robots: int) -> Robots:
    """Robots arrays of one trial's rows, not views of a State (an engine worker's own)."""
    one = allocate(1, n_robots, 1)
    return Robots(*(getattr(one, f)[0] for f in Robots._fields))


class Records(NamedTuple):
    """Decimated samples; sample k is at step k * record_every."""

    prey_x: np.ndarray  # (n_trials, n_rec)
    prey_y: np.ndarray
    prey_th: np.ndarray  # rad, State.prey_th (a disc's is not integrated: 0)
    prey_speed: np.ndarray
    pushers: np.ndarray  # (n_trials, n_rec) int16, robots in a pushing state
    robot_x: np.ndarray  # (n_trials, n_rec or 0, n_robots) float32
    robot_y: np.ndarray
    robot_phi: np.ndarray
    robot_state: np.ndarray  # int8
    robot_led: np.ndarray  # int8


def allocate(n_trials: int, n_robots: int, n_states: int) -> State:
    z = lambda dt=np.float64: np.zeros((n_trials, n_robots), dtype=dt)  # noqa: E731
    t = lambda dt=np.float64, fill=0: np.full(n_trials, fill, dtype=dt)  # noqa: E731
    return State(
        x=z(),
        y=z(),
        phi=z(),
        speed=z(),
        lat_speed=z(),
        yaw_rate=z(),
        x_est=z(),
        y_est=z(),
        phi_est=z(),
        walk_heading=z(),
        mem_prey_x=z(),
        mem_prey_y=z(),
        fsm_state=z(np.int16),
        t_in_state=z(np.int32),
        flags=z(np.int8),
        led=z(np.int8),
        turn_dir=z(np.int8),
        circle_dir=z(np.int8),
        prey_lost=z(np.int32),
        lead_lost=z(np.int32),
        anchor_x=z(),
        anchor_y=z(),
        still=z(np.int32),
        prey_x=t(),
        prey_y=t(),
        prey_vx=t(),
        prey_vy=t(),
        prey_th=t(),
        prey_om=t(),
        step=t(np.int64),
        done=t(np.bool_),
        status=t(np.int8),
        transport_step=t(np.int64, -1),
        first_seen_step=t(np.int64, -1),
        path_m=t(),
        wall_gap_m=t(fill=np.inf),
        line_dev_m=t(),
        entries=np.zeros((n_trials, n_states), np.int32),
        occupancy=np.zeros((n_trials, n_states), np.int64),
        n_active=t(np.int32),
    )


def allocate_records(n_trials: int, n_rec: int, n_robots: int, robots: bool) -> Records:
    nr = n_rec if robots else 0
    f = lambda: np.full((n_trials, n_rec), np.nan)  # noqa: E731
    g = lambda dt: np.zeros((n_trials, nr, n_robots), dtype=dt)  # noqa: E731
    return Records(
        prey_x=f(),
        prey_y=f(),
        prey_th=f(),
        prey_speed=f(),
        pushers=np.zeros((n_trials, n_rec), np.int16),
        robot_x=g(np.float32),
        robot_y=g(np.float32),
        robot_phi=g(np.float32),
        robot_state=g(np.int8),
        robot_led=g(np.int8),
    )


def outline(n: int = 1):
    """(n,) geometry.POLY records for a polygon prey's outline: a record array in plain
    Python (NUMBA_DISABLE_JIT), whose element takes attributes as a Numba record does (a
    plain array's np.void element does not)."""
    return np.rec.array(np.zeros(n, G.POLY)) if numba.config.DISABLE_JIT else np.zeros(n, G.POLY)


@njit(cache=True)
def _place(t, seed, n, p, x, y, phi, outline, marker):
    """Start poses of trial t (point record p): uniform in the start box without overlap
    with each other, the prey or an obstacle (rejection), heading uniform in [-h, h]
    (thesis Table 4.1). outline: a (1,) geometry.POLY array for the prey's outline, or None
    when no point has a polygon prey (world.polygon_of: then its code is not compiled);
    marker: None when no point has an obstacle (world.obstacles_of, likewise), else True.
    Returns False if they do not fit."""
    r = p.robot.radius_m
    a = p.arena
    o = W.obstacles_of(p, marker)
    polygon = p.prey_shape.kind == POLYGON
    q = W.polygon_of(outline)
    if polygon:  # at its start pose (its vertices give the orientation)
        W.place_polygon(q, p.prey_shape, p.prey.x_m, p.prey.y_m, 0.0)
    for i in range(n):
        key = robot_key(seed, i)
        placed = False
        for attempt in range(20000):
            cx = a.start_x_lo_m + (a.start_x_hi_m - a.start_x_lo_m) * uniform(key, attempt, STREAM_INIT, 0)
            cy = a.start_y_lo_m + (a.start_y_hi_m - a.start_y_lo_m) * uniform(key, attempt, STREAM_INIT, 1)
            # clear of the prey too (a prey moved over the start box)
            if polygon:
                ok = W.polygon_point(q, cx, cy)[0] >= r
            else:
                ok = (cx - p.prey.x_m) ** 2 + (cy - p.prey.y_m) ** 2 >= (p.prey.radius_m + r) ** 2
            # and obstacles: clear of their sides, and not inside a box (its sides far off)
            ok = ok and W.obstacle_gap(o, cx, cy, r) >= 0.0 and not W.obstacle_inside(o, cx, cy)
            for j in range(i):
                if (cx - x[t, j]) ** 2 + (cy - y[t, j]) ** 2 < (2.0 * r) ** 2:
                    ok = False
                    break
            if ok:
                x[t, i] = cx
                y[t, i] = cy
                phi[t, i] = a.start_heading_rad * (2.0 * uniform(key, 0, STREAM_INIT, 2) - 1.0)
                placed = True
                break
        if not placed:
            return False
    return True


def initial(
    points: np.ndarray, point: np.ndarray, seeds: np.ndarray, n_active: np.ndarray, n_states: int
) -> State:
    """The t = 0 state of every trial: robots at rest at their start poses, odometry exact
    (each robot knows its start pose and the nest's position), prey at rest.
    points: (n_points,) params.POINT records; point: (n_trials,) each trial's grid point;
    n_states: the FSM states of the batch's strategies (the most of any point)."""
    n_trials = len(point)
    st = allocate(n_trials, int(n_active.max()) if n_trials else 0, n_states)
    q = outline() if n_trials and (points["prey_shape"]["n"] > 0).any() else None
    obst = (
        True if n_trials and (points["scenario"]["n_seg"] + points["scenario"]["n_disc"]).max() > 0 else None
    )
    for t in range(n_trials):
        p = points[point[t]]
        n = int(n_active[t])
        if not _place(t, np.uint64(seeds[t]), n, p, st.x, st.y, st.phi, q, obst):
            raise P.ParamError(
                f"n_robots={n}: that many robots of radius {p['robot']['radius_m']} m do "
                f"not fit without overlap (with each other, the prey and the "
                f"obstacles) in the start box arena.start_x_m x arena.start_y_m"
            )
        st.prey_x[t] = p["prey"]["x_m"]
        st.prey_y[t] = p["prey"]["y_m"]
    st.x_est[:] = st.x
    st.y_est[:] = st.y
    st.phi_est[:] = st.phi
    st.walk_heading[:] = st.phi
    st.anchor_x[:] = st.x
    st.anchor_y[:] = st.y
    st.circle_dir[:] = 1
    st.turn_dir[:] = 1
    st.n_active[:] = n_active
    return st
