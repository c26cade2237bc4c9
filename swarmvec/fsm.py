"""The behaviour FSM as data (thesis chapter 3, Figs. 3.1-3.4).

Each robot has an integer state. Every step its sensor readings become a bitmask
of integer events (`events`; vocabulary.EVENTS names them); the next state is the
first of the state's transitions, in the order its strategy file lists them, whose
event is active: a subsumption arbiter. A strategy is a different table plus parameters
(conf/strategy/, compiled by strategies.py), never new branches here.

`decide` is the engine's decide stage: percepts (prey memory, lost counters, alpha),
events, transitions with their entry effects, and the LEDs every robot shows next step.
"""

from typing import NamedTuple

import numpy as np
from numba import njit

from .camera import (
    CF_ASSIGNED,
    CF_LEAD_SEEN,
    CF_NEST_D,
    CF_NEST_SEEN,
    CF_OCCUPIED,
    CF_PREY_B,
    CF_PREY_D,
    CF_PREY_R,
    CF_PREY_SEEN,
    CF_PURPLE,
    CF_RECRUITER,
    CF_WHITE_NEAR,
)
from .jitflags import INTERNAL
from .params import ALPHA_FROM_PREY
from .rng import STREAM_FSM, STREAM_GOAL, normal_pair, uniform
from .sensors import proximal_call
from .shapes import POLYGON
from .vocabulary import (
    ALPHA_BEACON,
    EV_ALIGN_LOST,
    EV_AT_NEST,
    EV_BEHIND_ASSIGNED,
    EV_BEHIND_FREE,
    EV_BEHIND_FREE_DONE,
    EV_BEHIND_PAIR,
    EV_FOLLOWER_SEEN,
    EV_GOAL_OCCLUDED,
    EV_GOAL_VISIBLE,
    EV_LEADER_LOST,
    EV_LEADER_SEEN,
    EV_OBSTACLE,
    EV_PREY_LOST,
    EV_PREY_NEAR,
    EV_PREY_SEEN,
    EV_SEE_RECRUITER,
    EV_STALLED,
    EV_STALLED_ALONE,
    EV_TIMEOUT,
    F_FLAGGED,
    F_RECRUIT_DONE,
    NEED_PROGRESS,
)
from .world import wrap


class Tables(NamedTuple):
    """A strategy as data, for one grid point (strategies.py compiles a strategy file;
    params.Params holds the tables stacked over the grid points).

    trans_event, trans_next: (n_states, n_events) int16, state s's transitions in priority
    order (event, next state), -1 after the last; action: (n_states,) int8 motor primitive;
    led: (n_states, 2) int8 colour, [:, 1] with F_FLAGGED; timeout_steps: (n_states,) int64
    steps before EV_TIMEOUT (0 = never); enter_flags: (n_states,) int8 memory bits set on
    entry; pusher: (n_states,) bool, counts as pushing the prey; alpha_source: where alpha
    comes from (vocabulary.ALPHA_*); needs: vocabulary.NEED_* bits (work only some
    strategies' events need); near: (n_states,) bool, the state reads the IR or the bumpers
    (strategies.senses_near): only then are they sensed, or on a transition out of it;
    peers: (n_states,) bool, the state reads what the camera sees of other robots beyond
    whether a leader is in view (strategies.sees_peers; camera.look_nb)."""

    trans_event: np.ndarray
    trans_next: np.ndarray
    action: np.ndarray
    led: np.ndarray
    timeout_steps: np.ndarray
    enter_flags: np.ndarray
    pusher: np.ndarray
    alpha_source: np.ndarray
    needs: np.ndarray
    near: np.ndarray
    peers: np.ndarray


@njit(cache=True, inline="always", **INTERNAL)
def tables(prm, g):
    """The Tables of grid point g of params.Params `prm` (views; alpha_source and needs
    as numbers)."""
    tb = prm.tables
    return Tables(
        tb.trans_event[g],
        tb.trans_next[g],
        tb.action[g],
        tb.led[g],
        tb.timeout_steps[g],
        tb.enter_flags[g],
        tb.pusher[g],
        tb.alpha_source[g],
        tb.needs[g],
        tb.near[g],
        tb.peers[g],
    )


@njit(cache=True)
def alpha(prey_bearing, x_est, y_est, phi_est, nest_x, nest_y):
    """Thesis Fig. 3.3a: angle between the camera's bearing to the prey and the
    odometry-estimated direction to the nest from (x_est, y_est); 0 when the robot is right
    behind the prey. From the robot's own position (the thesis, 3.3.2) it shrinks as the prey
    nears the nest: with the prey's centre 1.5 m from it, a robot touching the prey (1.2 m
    from its centre) and pushing 60 deg off the prey-nest line reads 34 deg, and 87 deg only
    at 140 deg off. From the prey's estimated centre (controller.prepare.alpha_from=prey) it
    is the push's angle off that line at any range."""
    to_nest = np.arctan2(nest_y - y_est, nest_x - x_est)
    return wrap(phi_est + prey_bearing - to_nest)


@njit(cache=True)
def goal_bearing(key, step, x, y, phi, nest_x, nest_y, sigma):
    """The goal beacon (Chen et al. 2015: a goal the camera sees from anywhere in the arena):
    the nest centre's bearing from the robot's true pose, with the camera's bearing noise
    (rad, relative to the heading). Drawn from its own stream: strategies that do not use
    it keep every other draw."""
    n_b, _ = normal_pair(key, step, STREAM_GOAL, 0)
    return wrap(np.arctan2(nest_y - y, nest_x - x) - phi + sigma * n_b)


@njit(cache=True, forceinline=True)
def events(
    cam,
    ir_left,
    ir_right,
    bump,
    flags,
    prey_lost_steps,
    lead_lost_steps,
    t_in_state,
    timeout_steps,
    x_est,
    y_est,
    alpha_rad,
    occl_half,
    still_steps,
    p,
):
    """Bitmask of active events for one robot (bit k = event k; vocabulary.EVENTS).

    cam: camera features (camera.look); ir_*: noisy IR proximities; bump: bumper
    bits; flags: memory bits; *_lost_steps: consecutive steps without prey/leader;
    x_est, y_est: odometry position; alpha_rad: `alpha` of the prey in view (computed
    once per step by the decide stage); occl_half: rad, |alpha| below which the prey hides
    the goal (< 0: not computed, no occlusion events); still_steps: steps without progress
    (< 0: not tracked, no stall events); p: the grid point's params.POINT record.
    """
    ctl = p.controller
    dt = p.sim.dt_s
    ev = 0
    if prey_lost_steps * dt >= ctl.transport.prey_lost_s:
        ev |= 1 << EV_PREY_LOST
    if timeout_steps > 0 and t_in_state >= timeout_steps:
        ev |= 1 << EV_TIMEOUT
    if cam[CF_PREY_SEEN] > 0.0:
        ev |= 1 << EV_PREY_SEEN
        if cam[CF_PREY_D] - p.robot.radius_m < ctl.approach.near_m:  # rim to rim
            ev |= 1 << EV_PREY_NEAR
        a = abs(alpha_rad)
        if a > ctl.transport.alpha_realign_rad:
            ev |= 1 << EV_ALIGN_LOST
        if a < ctl.prepare.alpha_behind_rad:
            free = cam[CF_OCCUPIED] == 0.0
            done = (flags & F_RECRUIT_DONE) != 0
            if free and cam[CF_ASSIGNED] > 0.0:
                ev |= 1 << EV_BEHIND_ASSIGNED
            if free and done:
                ev |= 1 << EV_BEHIND_FREE_DONE
            # the robot that has waited longer recruits: breaks the tie between two
            # robots that see each other
            if cam[CF_WHITE_NEAR] > 0.0 and not done and t_in_state * dt >= ctl.recruitment.pair_min_wait_s:
                ev |= 1 << EV_BEHIND_PAIR
            if free:
                ev |= 1 << EV_BEHIND_FREE
        if occl_half >= 0.0:
            if a < occl_half:
                ev |= 1 << EV_GOAL_OCCLUDED
            else:
                ev |= 1 << EV_GOAL_VISIBLE
    if cam[CF_RECRUITER] > 0.0:
        ev |= 1 << EV_SEE_RECRUITER
    if cam[CF_PURPLE] > 0.0:
        ev |= 1 << EV_FOLLOWER_SEEN
    nx = p.arena.nest_x_m - x_est
    ny = p.arena.nest_y_m - y_est
    if (
        cam[CF_NEST_SEEN] > 0.0 and cam[CF_NEST_D] < ctl.recruitment.nest_reached_m
    ) or nx * nx + ny * ny < ctl.recruitment.nest_reached_m**2:
        ev |= 1 << EV_AT_NEST
    if cam[CF_LEAD_SEEN] > 0.0:
        ev |= 1 << EV_LEADER_SEEN
    if lead_lost_steps * dt >= ctl.follow.lost_s:
        ev |= 1 << EV_LEADER_LOST
    if max(ir_left, ir_right) > ctl.avoid.ir_threshold or bump != 0:
        ev |= 1 << EV_OBSTACLE
    if still_steps >= 0 and still_steps * dt >= ctl.stagnation.stall_s:
        ev |= 1 << EV_STALLED
        if cam[CF_WHITE_NEAR] == 0.0:
            ev |= 1 << EV_STALLED_ALONE
    return ev


@njit(cache=True, inline="always")
def transition(state, ev, trans_event, trans_next):
    """Subsumption arbitration: the first of the state's transitions, in its strategy's
    order, whose event is active."""
    for j in range(trans_event.shape[1]):
        e = trans_event[state, j]
        if e < 0:
            break
        if (ev >> np.int64(e)) & 1:  # int64: the int16 table entry would overflow
            return trans_next[state, j]  # the shift in plain Python (NUMBA_DISABLE_JIT)
    return state


@njit(cache=True, inline="always", **INTERNAL)
def decide(s, n, keys, rb, rd, tb, p, occupancy, entries, w, nb, nb_cnt):
    """The decide stage for robots 0..n-1 at step s, in place on the robots' rows `rb`
    (state.Robots): what the brain keeps of the readings `rd` (prey memory, lost
    counters, rd.alpha, progress), events, the FSM transition of Tables `tb` with its entry
    effects, and the LED each robot shows from now on. Counts state entries and robot-steps
    per state into `entries`, `occupancy` ((n_states,)). Returns whether any robot saw the
    prey. A robot that leaves a state which does not read the IR (tb.near) senses it here,
    on world `w` and its neighbours nb[i, :nb_cnt[i]], for the turning side it chooses.
    """
    prey_r = p.prey.radius_m
    # a polygon's centre lies CF_PREY_R beyond the rim seen (a disc's: its radius)
    polygon = p.prey_shape.kind == POLYGON
    nest_x = p.arena.nest_x_m
    nest_y = p.arena.nest_y_m
    realign = p.controller.transport.alpha_realign_rad
    beacon = tb.alpha_source == ALPHA_BEACON
    from_prey = p.controller.prepare.alpha_from == ALPHA_FROM_PREY
    progress = (tb.needs & NEED_PROGRESS) != 0
    progress2 = p.controller.stagnation.progress_m**2
    margin = p.controller.occlusion.margin_rad
    b_sigma = p.sensors.camera.bearing_noise_rad
    # the containers' arrays as locals (see engine.py)
    x, y, phi = rb.x, rb.y, rb.phi
    x_est, y_est, phi_est = rb.x_est, rb.y_est, rb.phi_est
    mem_px, mem_py, prey_lost, lead_lost = rb.mem_prey_x, rb.mem_prey_y, rb.prey_lost, rb.lead_lost
    fsm_state, t_in_state, flags, led = rb.fsm_state, rb.t_in_state, rb.flags, rb.led
    turn_dir, circle_dir, walk_heading = rb.turn_dir, rb.circle_dir, rb.walk_heading
    anchor_x, anchor_y, still = rb.anchor_x, rb.anchor_y, rb.still
    ir, bump, cams, alphas = rd.ir, rd.bump, rd.cam, rd.alpha
    trans_event, trans_next = tb.trans_event, tb.trans_next
    timeout_steps, enter_flags, led_of, near = tb.timeout_steps, tb.enter_flags, tb.led, tb.near
    any_seen = False
    for i in range(n):
        cam = cams[i]
        ir_l = ir[i, 0]
        ir_r = ir[i, 1]
        prey_seen = cam[CF_PREY_SEEN] > 0.0
        rho = cam[CF_PREY_R] if polygon else prey_r
        if prey_seen:
            any_seen = True
            prey_lost[i] = 0
            a = phi_est[i] + cam[CF_PREY_B]
            reach = cam[CF_PREY_D] + rho  # camera to rim, plus the radius
            mem_px[i] = x_est[i] + reach * np.cos(a)
            mem_py[i] = y_est[i] + reach * np.sin(a)
        else:
            prey_lost[i] += 1
        if cam[CF_LEAD_SEEN] > 0.0:
            lead_lost[i] = 0
        else:
            lead_lost[i] += 1
        al = 0.0
        occl_half = -1.0
        if prey_seen:
            if beacon:
                al = wrap(
                    cam[CF_PREY_B] - goal_bearing(keys[i], s, x[i], y[i], phi[i], nest_x, nest_y, b_sigma)
                )
                # the prey's angular half-width seen from the camera, less the margin
                occl_half = max(np.arcsin(min(rho / (cam[CF_PREY_D] + rho), 1.0)) - margin, 0.0)
            elif from_prey:  # the nest's direction from the prey's estimated centre (not the thesis)
                al = alpha(cam[CF_PREY_B], mem_px[i], mem_py[i], phi_est[i], nest_x, nest_y)
            else:
                al = alpha(cam[CF_PREY_B], x_est[i], y_est[i], phi_est[i], nest_x, nest_y)
        alphas[i] = al
        still_i = -1
        if progress:
            dx = x_est[i] - anchor_x[i]
            dy = y_est[i] - anchor_y[i]
            if dx * dx + dy * dy > progress2:
                anchor_x[i] = x_est[i]
                anchor_y[i] = y_est[i]
                still[i] = 0
            else:
                still[i] += 1
            still_i = still[i]
        cur = fsm_state[i]
        ev = events(
            cam,
            ir_l,
            ir_r,
            bump[i],
            flags[i],
            prey_lost[i],
            lead_lost[i],
            t_in_state[i],
            timeout_steps[cur],
            x_est[i],
            y_est[i],
            al,
            occl_half,
            still_i,
            p,
        )
        nxt = transition(cur, ev, trans_event, trans_next)
        if nxt != cur:
            # generic entry: reset the state clock, set the state's memory bits, and
            # choose turning sides from what is sensed now
            fsm_state[i] = nxt
            t_in_state[i] = 0
            flags[i] |= enter_flags[nxt]
            entries[nxt] += 1
            if not near[cur]:  # not sensed this step (sensors.sense): positions are unchanged
                ir_l, ir_r, b = proximal_call(i, s, keys[i], x, y, phi, nb[i], nb_cnt[i], w, p)
                ir[i, 0] = ir_l
                ir[i, 1] = ir_r
                bump[i] = b
            if ir_l > ir_r:
                turn_dir[i] = -1
            elif ir_r > ir_l:
                turn_dir[i] = 1
            else:
                turn_dir[i] = 1 if uniform(keys[i], s, STREAM_FSM, 0) < 0.5 else -1
            if prey_seen:
                circle_dir[i] = -1 if al > 0.0 else 1
            walk_heading[i] = phi_est[i]
            if progress:
                anchor_x[i] = x_est[i]
                anchor_y[i] = y_est[i]
                still[i] = 0
        else:
            t_in_state[i] += 1
        if prey_seen and abs(al) > realign:
            circle_dir[i] = -1 if al > 0.0 else 1  # head for the back arc the short way
        # every robot sensed before any decided: the new colour is seen from the next step
        led[i] = led_of[nxt, 1 if flags[i] & F_FLAGGED else 0]
        occupancy[nxt] += 1
    return any_seen
