"""The behaviour FSM as data (thesis chapter 3, Figs. 3.1-3.4).

Each robot has an integer state. Every step its sensor readings become a bitmask
of integer events (`events`); the next state is `table[state, event]` for the
first active event, in priority order (lower event index = higher priority), that
has an entry (>= 0) in the state's row: a subsumption arbiter. A strategy is a
different table plus parameters (strategies.py), never new branches here.
"""
import numpy as np
from numba import njit

from . import params as P
from .camera import (
    CF_ASSIGNED,
    CF_LEAD_SEEN,
    CF_NEST_D,
    CF_NEST_SEEN,
    CF_OCCUPIED,
    CF_PREY_D,
    CF_PREY_SEEN,
    CF_PURPLE,
    CF_RECRUITER,
    CF_WHITE_NEAR,
)
from .sensors import wrap

# states
(S_WALK, S_AVOID, S_APPROACH, S_FOLLOW, S_CIRCLE, S_WAIT, S_RECRUIT_OUT, S_RECRUIT_BACK,
 S_PUSH, S_PUSH_FLAGGED, N_STATES) = range(11)
STATE_NAMES = ("walk", "avoid", "approach", "follow", "circle", "wait", "recruit_out",
               "recruit_back", "push", "push_flagged")

# events, in priority order
(EV_PREY_LOST, EV_TIMEOUT, EV_ALIGN_LOST, EV_SEE_RECRUITER, EV_BEHIND_ASSIGNED,
 EV_BEHIND_FREE_DONE, EV_BEHIND_PAIR, EV_BEHIND_FREE, EV_FOLLOWER_SEEN, EV_AT_NEST,
 EV_PREY_NEAR, EV_PREY_SEEN, EV_LEADER_SEEN, EV_OBSTACLE, EV_LEADER_LOST, N_EVENTS) = range(16)
EVENT_NAMES = ("prey_lost", "timeout", "align_lost", "see_recruiter", "behind_assigned",
               "behind_free_done", "behind_pair", "behind_free", "follower_seen", "at_nest",
               "prey_near", "prey_seen", "leader_seen", "obstacle", "leader_lost")

# motor primitives (behaviours.py)
(A_WALK, A_AVOID, A_APPROACH, A_FOLLOW, A_CIRCLE, A_WAIT, A_TO_NEST, A_TO_PREY, A_PUSH,
 N_ACTIONS) = range(10)

# memory bits
F_RECRUIT_DONE = 1     # went through the recruitment decision: never recruits again
F_FLAGGED = 2          # stayed behind while a partner recruits: shows the flagged colour
                       # in every prey state, so newcomers see recruitment is assigned


@njit(cache=True, inline="always")
def alpha(prey_bearing, x_est, y_est, phi_est, nest_x, nest_y):
    """Thesis Fig. 3.3a: angle between the camera's bearing to the prey and the
    odometry-estimated direction to the nest; 0 when the robot is right behind the prey."""
    to_nest = np.arctan2(nest_y - y_est, nest_x - x_est)
    return wrap(phi_est + prey_bearing - to_nest)


@njit(cache=True)
def events(cam, ir_left, ir_right, bump, flags, prey_lost_steps, lead_lost_steps, t_in_state,
           timeout_steps, x_est, y_est, alpha_rad, p):
    """Bitmask of active events for one robot (bit k = event k).

    cam: camera features (camera.look); ir_*: noisy IR proximities; bump: bumper
    bits; flags: memory bits; *_lost_steps: consecutive steps without prey/leader;
    x_est, y_est: odometry position; alpha_rad: `alpha` of the prey in view (computed
    once per step by the engine); p: the grid point's phys vector.
    """
    dt = p[P.DT]
    ev = 0
    if prey_lost_steps * dt >= p[P.PREY_LOST]:
        ev |= 1 << EV_PREY_LOST
    if timeout_steps > 0 and t_in_state >= timeout_steps:
        ev |= 1 << EV_TIMEOUT
    if cam[CF_PREY_SEEN] > 0.0:
        ev |= 1 << EV_PREY_SEEN
        if cam[CF_PREY_D] - p[P.ROBOT_R] < p[P.APPROACH_NEAR]:   # rim to rim
            ev |= 1 << EV_PREY_NEAR
        a = abs(alpha_rad)
        if a > p[P.ALPHA_REALIGN]:
            ev |= 1 << EV_ALIGN_LOST
        if a < p[P.ALPHA_BEHIND]:
            free = cam[CF_OCCUPIED] == 0.0
            done = (flags & F_RECRUIT_DONE) != 0
            if free and cam[CF_ASSIGNED] > 0.0:
                ev |= 1 << EV_BEHIND_ASSIGNED
            if free and done:
                ev |= 1 << EV_BEHIND_FREE_DONE
            # the robot that has waited longer recruits: breaks the tie between two
            # robots that see each other
            if cam[CF_WHITE_NEAR] > 0.0 and not done and t_in_state * dt >= p[P.PAIR_MIN_WAIT]:
                ev |= 1 << EV_BEHIND_PAIR
            if free:
                ev |= 1 << EV_BEHIND_FREE
    if cam[CF_RECRUITER] > 0.0:
        ev |= 1 << EV_SEE_RECRUITER
    if cam[CF_PURPLE] > 0.0:
        ev |= 1 << EV_FOLLOWER_SEEN
    nx = p[P.NEST_X] - x_est
    ny = p[P.NEST_Y] - y_est
    if (cam[CF_NEST_SEEN] > 0.0 and cam[CF_NEST_D] < p[P.NEST_REACHED]) or \
            nx * nx + ny * ny < p[P.NEST_REACHED] ** 2:
        ev |= 1 << EV_AT_NEST
    if cam[CF_LEAD_SEEN] > 0.0:
        ev |= 1 << EV_LEADER_SEEN
    if lead_lost_steps * dt >= p[P.FOLLOW_LOST]:
        ev |= 1 << EV_LEADER_LOST
    if max(ir_left, ir_right) > p[P.AVOID_THR] or bump != 0:
        ev |= 1 << EV_OBSTACLE
    return ev


@njit(cache=True, inline="always")
def transition(state, ev, table):
    """Subsumption arbitration: the first active event with an entry in the state's row."""
    for k in range(table.shape[1]):
        if (ev >> k) & 1:
            nxt = table[state, k]
            if nxt >= 0:
                return nxt
    return state


def check_table(table: np.ndarray, start: int = S_WALK) -> set:
    """States reachable from `start`; raises if a reachable state has no exit."""
    seen = {start}
    todo = [start]
    while todo:
        s = todo.pop()
        row = [int(t) for t in table[s] if t >= 0 and t != s]
        if not row:
            raise ValueError(f"state {STATE_NAMES[s]} has no exit")
        for t in row:
            if t not in seen:
                seen.add(t)
                todo.append(t)
    return seen
