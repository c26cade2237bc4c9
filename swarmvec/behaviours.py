"""Motor primitives of the behaviours (thesis 3.3): a normalised (forward, turn)
command in [-1, 1] from what the robot senses, its estimated pose and its memory.
Which primitive runs is the state's `action` (strategies.py); the choice of state
is the FSM's (fsm.py), never made here.
"""
import numpy as np
from numba import njit

from . import fsm as F
from . import params as P
from .camera import CF_LEAD_B, CF_LEAD_D, CF_PREY_B, CF_PREY_D
from .sensors import wrap


@njit(cache=True, inline="always")
def _steer(err, gain):
    return min(max(gain * err, -1.0), 1.0)


@njit(cache=True)
def command(action, cam, ir_left, ir_right, x_est, y_est, phi_est, walk_heading, turn_dir,
            circle_dir, mem_prey_x, mem_prey_y, alpha_rad, p):
    """(forward, turn) for one robot; turn > 0 turns left (counter-clockwise)."""
    fwd = 0.0
    turn = 0.0
    if action == F.A_WALK:
        # correlated random walk: steer to the walk heading (odometry frame)
        err = wrap(walk_heading - phi_est)
        turn = _steer(err, p[P.WALK_GAIN])
        fwd = p[P.WALK_SPEED] * max(np.cos(err), 0.0)
    elif action == F.A_AVOID:
        # turn on the spot, away from the side whose IR chose the direction on entry
        turn = 0.8 * turn_dir
        fwd = -0.2 if max(ir_left, ir_right) > 0.8 else 0.0
    elif action == F.A_APPROACH:
        b = cam[CF_PREY_B]
        turn = _steer(b, 2.0)
        fwd = p[P.APPROACH_SPEED] * max(np.cos(b), 0.0)
    elif action == F.A_FOLLOW:
        b = cam[CF_LEAD_B]
        turn = _steer(b, 2.0)
        fwd = p[P.FOLLOW_SPEED] * max(np.cos(b), 0.0) if cam[CF_LEAD_D] > p[P.FOLLOW_MIN] else 0.0
    elif action == F.A_CIRCLE:
        # wall following on the prey: keep it abeam (left for circle_dir = +1, i.e.
        # counter-clockwise) at the target gap
        b = cam[CF_PREY_B]
        err = wrap(b - circle_dir * 0.5 * np.pi)
        gap_err = cam[CF_PREY_D] - p[P.ROBOT_R] - p[P.CIRCLE_GAP]   # rim to rim
        turn = min(max(2.0 * err + circle_dir * p[P.CIRCLE_GAIN] * gap_err, -1.0), 1.0)
        fwd = p[P.CIRCLE_SPEED] * max(np.cos(err), 0.0)
    elif action == F.A_WAIT:
        # hold the spot facing the prey
        turn = _steer(cam[CF_PREY_B], 1.5)
    elif action == F.A_PUSH:
        # face the prey and push; with slide_gain > 0 aim a little to the side of its
        # centre, so that the robot slides round the (frictionless) rim towards alpha = 0
        lim = p[P.SLIDE_MAX]
        err = cam[CF_PREY_B] + min(max(p[P.SLIDE_GAIN] * alpha_rad, -lim), lim)
        turn = _steer(err, p[P.FACE_GAIN])
        fwd = p[P.PUSH_SPEED] * max(np.cos(err), 0.0)
    elif action == F.A_TO_NEST or action == F.A_TO_PREY:
        if action == F.A_TO_NEST:
            gx = p[P.NEST_X]
            gy = p[P.NEST_Y]
        else:
            gx = mem_prey_x
            gy = mem_prey_y
        err = wrap(np.arctan2(gy - y_est, gx - x_est) - phi_est)
        # steer round obstacles seen by the IR sensors
        err += 1.5 * (ir_right - ir_left)
        turn = _steer(err, 1.5)
        fwd = p[P.RECRUIT_SPEED] * max(np.cos(err), 0.0)
    return fwd, turn
