"""The act stage: motor primitives of the behaviours (thesis 3.3), a normalised
(forward, turn) command in [-1, 1] from what the robot senses, its estimated pose and its
memory, turned into motor voltages. Which primitive runs is the state's `action`
(conf/strategy/; vocabulary.ACTIONS registers the primitives); the choice of state is the
FSM's (fsm.py), never made here. Every gain and speed is a config value (conf/controller/).
"""

import numpy as np
from numba import njit

from . import vocabulary as F
from .camera import CF_LEAD_B, CF_LEAD_D, CF_PREY_B, CF_PREY_D, CF_PREY_SEEN
from .jitflags import INTERNAL
from .motors import voltages
from .rng import STREAM_WALK, normal, uniform
from .world import wrap


@njit(cache=True)
def _steer(err, gain):
    return min(max(gain * err, -1.0), 1.0)


@njit(cache=True, inline="always", **INTERNAL)
def act(s, n, keys, rb, rd, tb, p, u_l, u_r):
    """The act stage for robots 0..n-1 at step s: each robot's state's primitive
    (Tables `tb`) on its readings `rd` and rows `rb` (state.Robots), as motor voltages
    u_l, u_r ((n,), V). The correlated random walk redraws its heading here."""
    walk = p.controller.walk
    walk_p = walk.turn_rate_hz * p.sim.dt_s  # Poisson heading changes per step
    u_max = p.robot.motor.voltage_max_v
    # the containers' arrays as locals (see engine.py)
    action_of, fsm_state, walk_heading = tb.action, rb.fsm_state, rb.walk_heading
    x_est, y_est, phi_est, turn_dir, circle_dir = rb.x_est, rb.y_est, rb.phi_est, rb.turn_dir, rb.circle_dir
    mem_px, mem_py, cams, ir, alphas = rb.mem_prey_x, rb.mem_prey_y, rd.cam, rd.ir, rd.alpha
    for i in range(n):
        action = action_of[fsm_state[i]]
        if action == F.A_WALK and uniform(keys[i], s, STREAM_WALK, 0) < walk_p:
            walk_heading[i] += walk.turn_sigma_rad * normal(keys[i], s, STREAM_WALK, 1)
        fwd, turn = command(
            action,
            cams[i],
            ir[i, 0],
            ir[i, 1],
            x_est[i],
            y_est[i],
            phi_est[i],
            walk_heading[i],
            turn_dir[i],
            circle_dir[i],
            mem_px[i],
            mem_py[i],
            alphas[i],
            p,
        )
        u_l[i], u_r[i] = voltages(fwd, turn, u_max)


@njit(cache=True, forceinline=True)
def command(
    action,
    cam,
    ir_left,
    ir_right,
    x_est,
    y_est,
    phi_est,
    walk_heading,
    turn_dir,
    circle_dir,
    mem_prey_x,
    mem_prey_y,
    alpha_rad,
    p,
):
    """(forward, turn) for one robot; turn > 0 turns left (counter-clockwise).
    p: the grid point's params.POINT record (its controller's gains and speeds)."""
    ctl = p.controller
    fwd = 0.0
    turn = 0.0
    if action == F.A_WALK:
        # correlated random walk: steer to the walk heading (odometry frame)
        err = wrap(walk_heading - phi_est)
        turn = _steer(err, ctl.walk.heading_gain)
        fwd = ctl.walk.speed * max(np.cos(err), 0.0)
    elif action == F.A_AVOID:
        # turn on the spot, away from the side whose IR chose the direction on entry
        av = ctl.avoid
        turn = av.turn * turn_dir
        fwd = -av.reverse_speed if max(ir_left, ir_right) > av.reverse_proximity else 0.0
    elif action == F.A_APPROACH:
        b = cam[CF_PREY_B]
        turn = _steer(b, ctl.approach.bearing_gain)
        fwd = ctl.approach.speed * max(np.cos(b), 0.0)
    elif action == F.A_FOLLOW:
        b = cam[CF_LEAD_B]
        fo = ctl.follow
        turn = _steer(b, fo.bearing_gain)
        fwd = fo.speed * max(np.cos(b), 0.0) if cam[CF_LEAD_D] > fo.min_dist_m else 0.0
    elif action == F.A_CIRCLE:
        # wall following on the prey: keep it abeam (left for circle_dir = +1, i.e.
        # counter-clockwise) at the target gap
        pr = ctl.prepare
        b = cam[CF_PREY_B]
        err = wrap(b - circle_dir * 0.5 * np.pi)
        gap_err = cam[CF_PREY_D] - p.robot.radius_m - pr.gap_m  # rim to rim
        turn = min(max(pr.bearing_gain * err + circle_dir * pr.gap_gain * gap_err, -1.0), 1.0)
        fwd = pr.circle_speed * max(np.cos(err), 0.0)
    elif action == F.A_WAIT:
        # hold the spot facing the prey
        turn = _steer(cam[CF_PREY_B], ctl.recruitment.wait_face_gain)
    elif action == F.A_PUSH:
        # face the prey and push; with slide_gain > 0 aim a little to the side of its
        # centre, so that the robot slides round the (frictionless) rim towards alpha = 0
        tr = ctl.transport
        lim = tr.slide_max_rad
        err = cam[CF_PREY_B] + min(max(tr.slide_gain * alpha_rad, -lim), lim)
        turn = _steer(err, tr.face_gain)
        fwd = tr.push_speed * max(np.cos(err), 0.0)
    elif action == F.A_BACK_OFF:
        # reverse straight away from the prey, still facing it (Kube & Bonabeau's
        # repositioning); with the prey out of view, reverse straight
        if cam[CF_PREY_SEEN] > 0.0:
            turn = _steer(cam[CF_PREY_B], ctl.approach.bearing_gain)
        fwd = -ctl.stagnation.back_off_speed
    elif action == F.A_TO_NEST or action == F.A_TO_PREY:
        rc = ctl.recruitment
        if action == F.A_TO_NEST:
            gx = p.arena.nest_x_m
            gy = p.arena.nest_y_m
        else:
            gx = mem_prey_x
            gy = mem_prey_y
        err = wrap(np.arctan2(gy - y_est, gx - x_est) - phi_est)
        # steer round obstacles seen by the IR sensors
        err += rc.ir_steer_gain * (ir_right - ir_left)
        turn = _steer(err, rc.heading_gain)
        fwd = rc.speed * max(np.cos(err), 0.0)
    return fwd, turn
