"""The batch engine: one jitted call advances every trial of a batch up to a step
limit, `prange` over trials, the time loop inside, each trial stopping on its own.

One step of a trial (thesis 2.3, Fig. 2.1, 2.2.5):
  1. every robot senses (IR, bumpers, camera, odometry) with the LEDs of the last
     step, derives events, takes its FSM transition and picks its motor voltages;
  2-5. physics.step: velocities advance (eq. 2.2, 2.5, 2.6a-b); contacts at
     predicted positions (eq. 2.8) and the prey's floor friction (eq. 2.7) are solved
     together with the wheels' sideways grip (contacts.py); positions advance
     (eq. 2.6c-g);
  6. odometry integrates the wheels (2.2.3); metrics, records, termination.
Everything a trial computes depends only on its own arrays and its seed, so a trial
is bit-identical alone, in any batch, on any number of threads.
"""
import numpy as np
from numba import njit, prange

from . import fsm as F
from . import params as P
from .behaviours import command
from .camera import CF_LEAD_SEEN, CF_PREY_B, CF_PREY_D, CF_PREY_SEEN, N_CF, look_nb
from .contacts import scratch
from .motors import voltages, wheel_speeds
from .neighbours import full, grid
from .odometry import integrate
from .physics import step as physics_step
from .rng import STREAM_FSM, STREAM_IR, STREAM_ODO, STREAM_WALK, normal, normal_pair, robot_key, uniform
from .sensors import bumpers_nb, clearance_nb, ir_distance_nb, proximity

N_IR_RAYS = 3
N_BUMPERS = 5
STATUS_OK, STATUS_NONFINITE = 0, 1
MAX_NEIGHBOURS = 192     # neighbour list width (a 1.75 m disc holds < 80 robots)


@njit(parallel=True, cache=True)
def advance(prm, st, rec, point, seeds, step_limit):
    """Advance every unfinished trial until it is done or has made `step_limit` steps.

    prm: params.Params; st: state.State; rec: state.Records (all modified in place);
    point: (n_trials,) grid point of each trial; seeds: (n_trials,) uint64 trial seeds.
    """
    for t in prange(point.shape[0]):
        _trial(t, prm, st, rec, point[t], seeds[t], step_limit)


@njit(cache=True)
def _trial(t, prm, st, rec, g, seed, step_limit):
    p = prm.phys[g]
    table = prm.table[g]
    action_of = prm.action[g]
    led_of = prm.led[g]
    timeout_s = prm.timeout[g]
    enter_flags = prm.enter_flags[g]
    pusher = prm.pusher[g]
    # this trial's rows (views: writes go to the batch arrays)
    x = st.x[t]
    y = st.y[t]
    phi = st.phi[t]
    speed = st.speed[t]
    lat = st.lat_speed[t]
    yaw = st.yaw_rate[t]
    x_est = st.x_est[t]
    y_est = st.y_est[t]
    phi_est = st.phi_est[t]
    walk_heading = st.walk_heading[t]
    mem_px = st.mem_prey_x[t]
    mem_py = st.mem_prey_y[t]
    fsm_state = st.fsm_state[t]
    t_in_state = st.t_in_state[t]
    flags = st.flags[t]
    led = st.led[t]
    turn_dir = st.turn_dir[t]
    circle_dir = st.circle_dir[t]
    prey_lost = st.prey_lost[t]
    lead_lost = st.lead_lost[t]
    occupancy = st.occupancy[t]
    entries = st.entries[t]
    n = st.n_active[t]

    dt = p[P.DT]
    rr = p[P.ROBOT_R]
    width = p[P.ARENA_W]
    height = p[P.ARENA_H]
    prey_r = p[P.PREY_R]
    max_steps = int(p[P.MAX_STEPS])
    rec_every = int(p[P.RECORD_EVERY])
    record_robots = rec.robot_x.shape[1] > 0
    timeout_steps = np.empty(timeout_s.shape[0], np.int64)
    for s_ in range(timeout_s.shape[0]):
        timeout_steps[s_] = int(round(timeout_s[s_] / dt))

    keys = np.empty(n, np.uint64)
    for i in range(n):
        keys[i] = robot_key(seed, i)
    cam = np.zeros(N_CF)
    new_led = np.empty(n, np.int8)
    u_l = np.empty(n)
    u_r = np.empty(n)
    bx = np.empty(n + 1)
    by = np.empty(n + 1)
    bvx = np.empty(n + 1)
    bvy = np.empty(n + 1)
    prey = np.empty(4)
    hx = np.empty(n)
    hy = np.empty(n)
    cs = scratch(n)
    brad = np.full(n + 1, rr)
    binv = np.full(n + 1, 1.0 / p[P.ROBOT_M])
    brest = np.full(n + 1, p[P.ROBOT_E])
    brad[n] = prey_r
    binv[n] = 1.0 / p[P.PREY_M]
    brest[n] = p[P.PREY_E]
    walk_p = p[P.WALK_TURN_RATE] * dt          # Poisson heading changes per step
    # neighbour lists: reach of every robot-robot interaction (the camera's box cull
    # at its 4-sigma range, the IR rays, contacts), so culling them changes nothing
    nb_radius = max(p[P.CAM_RANGE] * (1.0 + 4.0 * p[P.CAM_DSIGMA]) * np.sqrt(2.0),
                    p[P.IR_RANGE] + 3.0 * rr) + 0.05
    use_grid = n >= p[P.GRID_MIN]
    # with the grid, lists hold the robots within nb_radius: discs of radius r packed at
    # most hexagonally, far fewer than MAX_NEIGHBOURS, however large the swarm
    width_nb = min(n - 1, MAX_NEIGHBOURS) if use_grid else n - 1
    nb = np.zeros((n, max(width_nb, 1)), np.int64)
    nb_cnt = np.zeros(n, np.int64)
    n_cells = int(np.ceil(width / nb_radius)) * int(np.ceil(height / nb_radius))
    cell_start = np.zeros(n_cells + 1, np.int64)
    cell_items = np.zeros(n, np.int64)
    cell_of = np.zeros(n, np.int64)
    if not use_grid:
        full(n, nb, nb_cnt)

    line_ux = p[P.NEST_X] - p[P.PREY_X0]         # unit vector from the prey's start to the nest
    line_uy = p[P.NEST_Y] - p[P.PREY_Y0]
    line_len = np.sqrt(line_ux * line_ux + line_uy * line_uy)
    if line_len > 0.0:
        line_ux /= line_len
        line_uy /= line_len

    s = st.step[t]
    if s == 0:
        gx = min(st.prey_x[t], width - st.prey_x[t])
        gy = min(st.prey_y[t], height - st.prey_y[t])
        st.wall_gap_m[t] = min(gx, gy) - prey_r
        _record(t, 0, st, rec, n, record_robots, pusher)
    while s < step_limit and not st.done[t]:
        if use_grid:
            grid(x, y, n, nb_radius, width, height, nb, nb_cnt, cell_start, cell_items, cell_of)
        # 1. sense and decide, all robots on the LEDs of the last step
        any_seen = False
        for i in range(n):
            key = keys[i]
            nbi = nb[i]
            nbc = nb_cnt[i]
            gap = clearance_nb(i, x, y, nbi, nbc, rr, st.prey_x[t], st.prey_y[t], prey_r, width, height)
            ir_l = 0.0
            ir_r = 0.0
            if gap < p[P.IR_RANGE]:     # otherwise no ray can reach anything
                d_l = ir_distance_nb(i, p[P.IR_OFFSET], N_IR_RAYS, p[P.IR_OPEN], x, y, phi, nbi, nbc,
                                     rr, st.prey_x[t], st.prey_y[t], prey_r, width, height,
                                     p[P.IR_RANGE])
                d_r = ir_distance_nb(i, -p[P.IR_OFFSET], N_IR_RAYS, p[P.IR_OPEN], x, y, phi, nbi, nbc,
                                     rr, st.prey_x[t], st.prey_y[t], prey_r, width, height,
                                     p[P.IR_RANGE])
                ir_l = proximity(d_l, p[P.IR_RANGE])
                ir_r = proximity(d_r, p[P.IR_RANGE])
            if ir_l > 0.0 or ir_r > 0.0:
                n_l, n_r = normal_pair(key, s, STREAM_IR, 0)
                ir_l *= 1.0 + p[P.IR_SIGMA] * n_l   # eq. 2.1
                ir_r *= 1.0 + p[P.IR_SIGMA] * n_r
            bump = 0
            if gap < 2.0 * p[P.BUMP_SIZE]:   # a bumper reaches < 1.5 sides beyond the rim
                bump = bumpers_nb(i, N_BUMPERS, p[P.BUMP_SPAN], p[P.BUMP_SIZE], x, y, phi, nbi, nbc,
                                  rr, st.prey_x[t], st.prey_y[t], prey_r, width, height)
            look_nb(cam, i, key, s, x, y, phi, led, nbi, nbc, st.prey_x[t], st.prey_y[t], prey_r,
                 p[P.NEST_X], p[P.NEST_Y], p[P.NEST_R], p[P.CAM_RANGE], p[P.CAM_DSIGMA],
                 p[P.CAM_BSIGMA], p[P.PAIR_DIST], p[P.FREE_DIST], p[P.FREE_ANGLE])
            prey_seen = cam[CF_PREY_SEEN] > 0.0
            if prey_seen:
                any_seen = True
                prey_lost[i] = 0
                a = phi_est[i] + cam[CF_PREY_B]
                reach = cam[CF_PREY_D] + prey_r      # camera to rim, plus the radius
                mem_px[i] = x_est[i] + reach * np.cos(a)
                mem_py[i] = y_est[i] + reach * np.sin(a)
            else:
                prey_lost[i] += 1
            if cam[CF_LEAD_SEEN] > 0.0:
                lead_lost[i] = 0
            else:
                lead_lost[i] += 1
            al = 0.0
            if prey_seen:
                al = F.alpha(cam[CF_PREY_B], x_est[i], y_est[i], phi_est[i], p[P.NEST_X], p[P.NEST_Y])
            cur = fsm_state[i]
            ev = F.events(cam, ir_l, ir_r, bump, flags[i], prey_lost[i], lead_lost[i],
                          t_in_state[i], timeout_steps[cur], x_est[i], y_est[i], al, p)
            nxt = F.transition(cur, ev, table)
            if nxt != cur:
                # generic entry: reset the state clock, set the state's memory bits, and
                # choose turning sides from what is sensed now
                fsm_state[i] = nxt
                t_in_state[i] = 0
                flags[i] |= enter_flags[nxt]
                entries[nxt] += 1
                if ir_l > ir_r:
                    turn_dir[i] = -1
                elif ir_r > ir_l:
                    turn_dir[i] = 1
                else:
                    turn_dir[i] = 1 if uniform(key, s, STREAM_FSM, 0) < 0.5 else -1
                if prey_seen:
                    circle_dir[i] = -1 if al > 0.0 else 1
                walk_heading[i] = phi_est[i]
            else:
                t_in_state[i] += 1
            if prey_seen and abs(al) > p[P.ALPHA_REALIGN]:
                circle_dir[i] = -1 if al > 0.0 else 1   # head for the back arc the short way
            act = action_of[nxt]
            if act == F.A_WALK and uniform(key, s, STREAM_WALK, 0) < walk_p:
                walk_heading[i] += p[P.WALK_TURN_SIGMA] * normal(key, s, STREAM_WALK, 1)
            fwd, turn = command(act, cam, ir_l, ir_r, x_est[i], y_est[i], phi_est[i],
                                walk_heading[i], turn_dir[i], circle_dir[i], mem_px[i], mem_py[i],
                                al, p)
            u_l[i], u_r[i] = voltages(fwd, turn, p[P.U_MAX])
            new_led[i] = led_of[nxt, 1 if flags[i] & F.F_FLAGGED else 0]
            occupancy[nxt] += 1
        for i in range(n):
            led[i] = new_led[i]
        if any_seen and st.first_seen_step[t] < 0:
            st.first_seen_step[t] = s

        # 2-5. motors, contacts (eq. 2.8), floor friction (eq. 2.7), positions (physics.py)
        ox = st.prey_x[t]
        oy = st.prey_y[t]
        prey[0] = ox
        prey[1] = oy
        prey[2] = st.prey_vx[t]
        prey[3] = st.prey_vy[t]
        physics_step(x, y, phi, speed, lat, yaw, u_l, u_r, n, prey, bx, by, bvx, bvy, hx, hy, brad,
                     binv, brest, nb, nb_cnt, cs, p)
        st.prey_x[t] = prey[0]
        st.prey_y[t] = prey[1]
        st.prey_vx[t] = prey[2]
        st.prey_vy[t] = prey[3]
        # 6. odometry from the wheels' rotation this step
        for i in range(n):
            v_l, v_r = wheel_speeds(speed[i], yaw[i], rr)
            n_l, n_r = normal_pair(keys[i], s, STREAM_ODO, 0)
            x_est[i], y_est[i], phi_est[i] = integrate(
                x_est[i], y_est[i], phi_est[i], v_l, v_r, rr, dt, n_l, n_r, p[P.ODO_SIGMA])
        st.path_m[t] += np.sqrt((st.prey_x[t] - ox) ** 2 + (st.prey_y[t] - oy) ** 2)
        # straightness (thesis Fig. 4.1): closest approach of the prey to a wall and its
        # largest distance from the straight start-nest line
        gx = min(st.prey_x[t], width - st.prey_x[t])
        gy = min(st.prey_y[t], height - st.prey_y[t])
        st.wall_gap_m[t] = min(st.wall_gap_m[t], min(gx, gy) - prey_r)
        dev = abs((st.prey_x[t] - p[P.PREY_X0]) * line_uy - (st.prey_y[t] - p[P.PREY_Y0]) * line_ux)
        st.line_dev_m[t] = max(st.line_dev_m[t], dev)
        s += 1

        if s % rec_every == 0:
            _record(t, s // rec_every, st, rec, n, record_robots, pusher)
        dnx = st.prey_x[t] - p[P.NEST_X]
        dny = st.prey_y[t] - p[P.NEST_Y]
        if dnx * dnx + dny * dny < p[P.SUCCESS_DIST] ** 2:
            st.transport_step[t] = s
            st.done[t] = True
        elif s >= max_steps:
            st.done[t] = True
        # velocities too: the arena clamp turns an infinite position back into a finite one
        finite = (np.isfinite(st.prey_x[t]) and np.isfinite(st.prey_y[t])
                  and np.isfinite(st.prey_vx[t]) and np.isfinite(st.prey_vy[t]))
        for i in range(n):
            finite = (finite and np.isfinite(x[i]) and np.isfinite(y[i]) and np.isfinite(phi[i])
                      and np.isfinite(lat[i])
                      and np.isfinite(speed[i]) and np.isfinite(yaw[i]))
        if not finite:
            st.status[t] = STATUS_NONFINITE
            st.done[t] = True
    st.step[t] = s


@njit(cache=True)
def _record(t, k, st, rec, n, robots, pusher):
    if k >= rec.prey_x.shape[1]:
        return
    rec.prey_x[t, k] = st.prey_x[t]
    rec.prey_y[t, k] = st.prey_y[t]
    rec.prey_speed[t, k] = np.sqrt(st.prey_vx[t] ** 2 + st.prey_vy[t] ** 2)
    c = 0
    for i in range(n):
        if pusher[st.fsm_state[t, i]]:
            c += 1
    rec.pushers[t, k] = c
    if robots:
        for i in range(n):
            rec.robot_x[t, k, i] = st.x[t, i]
            rec.robot_y[t, k, i] = st.y[t, i]
            rec.robot_phi[t, k, i] = st.phi[t, i]
            rec.robot_state[t, k, i] = st.fsm_state[t, i]
            rec.robot_led[t, k, i] = st.led[t, i]
