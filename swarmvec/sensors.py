"""The sense stage: every robot's IR sensors, bumpers and camera (thesis 2.2.3), read on
the world (world.py) and the neighbours' discs and LEDs, into `Readings`.

Each sensor is a kernel and a `reach`: the farthest centre-to-centre distance at which
another robot can change its reading. The neighbour lists (neighbours.py) are built to
cover the largest reach of all, so a sensor that declares its reach truthfully gets
bit-identical readings from the lists as from all robots (tests/test_neighbours.py
checks each reach). A new sensor is its kernel and reach (in its own module or here),
one call in `sense` and one term in `reach`.

The IR sensors add noise as eq. 2.1, S' = S N(1, sigma), and so do the camera's distances; its
bearings take additive noise (camera.py) and the bumpers none.
"""

from typing import NamedTuple

import numpy as np
from numba import njit

from . import camera
from . import world as W
from .jitflags import INTERNAL
from .neighbours import others
from .rng import STREAM_IR, normal_pair

INF = np.inf
N_IR_RAYS = 3
N_BUMPERS = 5


class Readings(NamedTuple):
    """What the robots of one trial sensed this step (scratch, rewritten every step)."""

    ir: np.ndarray  # (n, 2) noisy IR proximities, [:, 0] left (+offset), [:, 1] right
    bump: np.ndarray  # (n,) int64 bumper bits
    cam: np.ndarray  # (n, camera.N_CF) camera features (camera.CF_*)
    alpha: np.ndarray  # (n,) rad, fsm.alpha of the prey in view (0 when not in view)


@njit(cache=True, inline="always", **INTERNAL)
def sense(s, n, keys, x, y, phi, led, state, near, peers, w, nb, nb_cnt, p, rd):
    """Fill `rd` for robots 0..n-1 at step s: poses x, y, phi and LEDs `led` (the last
    step's), world `w`, neighbour lists nb[i, :nb_cnt[i]], point record `p`. The IR and
    bumpers only of robots whose FSM state (`state`) reads them (`near`, fsm.Tables.near):
    0 for the others, until fsm.decide reads them for a robot that changes state. What the
    camera sees of other robots in full only for states that read it (`peers`)."""
    cam = p.sensors.camera
    ctl = p.controller
    ir_out = rd.ir
    bump_out = rd.bump
    cam_out = rd.cam
    for i in range(n):
        nbi = nb[i]
        nbc = nb_cnt[i]
        if near[state[i]]:
            ir_out[i, 0], ir_out[i, 1], bump_out[i] = proximal(i, s, keys[i], x, y, phi, nbi, nbc, w, p)
        else:
            ir_out[i, 0] = 0.0
            ir_out[i, 1] = 0.0
            bump_out[i] = 0
        camera.look_nb(
            cam_out[i],
            i,
            keys[i],
            s,
            x,
            y,
            phi,
            led,
            nbi,
            nbc,
            w,
            p.arena.nest_x_m,
            p.arena.nest_y_m,
            p.arena.nest_radius_m,
            cam.range_m,
            cam.dist_noise_sigma,
            cam.bearing_noise_rad,
            ctl.recruitment.pair_dist_m,
            ctl.prepare.free_dist_m,
            ctl.prepare.free_angle_rad,
            peers[state[i]],
        )


@njit(cache=True, inline="always")
def proximal(i, s, key, x, y, phi, nb, n_nb, w, p):
    """Robot i's noisy IR proximities (left, right) and bumper bits at step s. Inlined in
    `sense`: as a call it cost the search phase 7 % more instructions (its arguments' reference
    counts, the world passed by value); fsm.decide, which needs it only on a transition, calls
    `proximal_call`."""
    rr = p.robot.radius_m
    ir = p.sensors.ir
    bumper = p.sensors.bumper
    gap = clearance_nb(i, x, y, nb, n_nb, rr, w)
    ir_l, ir_r = ir_pair(
        i, s, key, gap, x, y, phi, nb, n_nb, rr, w, ir.offset_rad, ir.opening_rad, ir.range_m, ir.noise_sigma
    )
    bump = 0
    if gap < 2.0 * bumper.size_m:  # a bumper reaches < 1.5 sides beyond the rim
        bump = bumpers_nb(i, N_BUMPERS, bumper.span_rad, bumper.size_m, x, y, phi, nb, n_nb, rr, w)
    return ir_l, ir_r, bump


@njit(cache=True)
def proximal_call(i, s, key, x, y, phi, nb, n_nb, w, p):
    """`proximal` as a call, for fsm.decide (a robot leaving a state that does not sense)."""
    return proximal(i, s, key, x, y, phi, nb, n_nb, w, p)


@njit(cache=True)
def reach(p):
    """Farthest centre-to-centre distance (m) at which a robot changes another's reading,
    over every sensor."""
    return max(max(ir_reach(p), bumper_reach(p)), camera.reach(p))


@njit(cache=True)
def ir_reach(p):
    """A ray of `range` from the mount on the rim hits a disc of radius r only if their
    centres are within range + 2 r; farther hits read 0 (`proximity`)."""
    return p.sensors.ir.range_m + 2.0 * p.robot.radius_m


@njit(cache=True)
def bumper_reach(p):
    """A bumper square reaches less than 1.5 sides beyond the rim; another disc must touch it."""
    return 2.0 * p.robot.radius_m + 1.5 * p.sensors.bumper.size_m


@njit(cache=True)
def proximity(dist, range_m):
    """IR reading before noise: 1 - d/range inside the range, 0 when nothing is in range."""
    if dist >= range_m:
        return 0.0
    return 1.0 - dist / range_m


@njit(cache=True, forceinline=True)
def ir_pair(i, s, key, gap, x, y, phi, nb, n_nb, robot_r, w, offset, opening, range_m, sigma):
    """Noisy proximities (left, right) of robot i's two IR sensors at +-offset; `gap` is its
    clearance (nothing within range: both 0, no rays cast)."""
    ir_l = 0.0
    ir_r = 0.0
    if gap < range_m:  # otherwise no ray can reach anything
        d_l = ir_distance_nb(i, offset, N_IR_RAYS, opening, x, y, phi, nb, n_nb, robot_r, w, range_m)
        d_r = ir_distance_nb(i, -offset, N_IR_RAYS, opening, x, y, phi, nb, n_nb, robot_r, w, range_m)
        ir_l = proximity(d_l, range_m)
        ir_r = proximity(d_r, range_m)
    if ir_l > 0.0 or ir_r > 0.0:
        n_l, n_r = normal_pair(key, s, STREAM_IR, 0)
        ir_l *= 1.0 + sigma * n_l  # eq. 2.1
        ir_r *= 1.0 + sigma * n_r
    return ir_l, ir_r


@njit(cache=True)
def ir_distance(i, sensor_angle, n_rays, opening, x, y, phi, n_robots, robot_r, w, range_m):
    """Nearest hit (m) over the sensor's rays, from its mount on robot i's rim."""
    nb = others(i, n_robots)
    return ir_distance_nb(i, sensor_angle, n_rays, opening, x, y, phi, nb, nb.shape[0], robot_r, w, range_m)


@njit(cache=True, forceinline=True)
def ir_distance_nb(i, sensor_angle, n_rays, opening, x, y, phi, nb, n_nb, robot_r, w, range_m):
    """ir_distance over the robots nb[:n_nb] only (neighbours.py).

    Shapes that no ray of range_m from the mount can reach are left out, and with none in
    reach no ray is cast (inf): their hits, at range_m or farther, would read as nothing
    (`proximity`), so this is a cull, not an approximation."""
    a0 = phi[i] + sensor_angle
    c0 = np.cos(a0)
    s0 = np.sin(a0)
    sx = x[i] + robot_r * c0
    sy = y[i] + robot_r * s0
    walls, prey, obst = W.near(w, sx, sy, range_m)
    lim2 = (range_m + robot_r + W.NEAR_EPS_M) ** 2
    robots = False
    for jj in range(n_nb):
        j = nb[jj]
        if (x[j] - sx) ** 2 + (y[j] - sy) ** 2 < lim2:
            robots = True
            break
    if not (walls or prey or obst or robots):
        return INF
    best = INF
    # the obstacles in rays of their own, so that the loop below is the one without
    # obstacles (in it, their code cost every call ~12 % more instructions); min is exact,
    # so best is the same (the robots' cull below only keeps more). Before it, not after:
    # there the arrays' reference counts were no longer pruned (see geometry.py)
    if obst:
        for k in range(n_rays):
            dx, dy = _ray(k, n_rays, opening, a0, c0, s0)
            best = min(best, W.ray_among(w, False, False, True, sx, sy, dx, dy))
    for k in range(n_rays):
        dx, dy = _ray(k, n_rays, opening, a0, c0, s0)
        d = W.ray_among(w, walls, prey, False, sx, sy, dx, dy)
        if robots:
            for jj in range(n_nb):
                j = nb[jj]
                e2 = (x[j] - sx) ** 2 + (y[j] - sy) ** 2
                # a disc no nearer than d + r cannot lower d: leave it out
                if e2 < lim2 and (d == INF or e2 < (d + robot_r) ** 2):
                    d = min(d, W.ray_circle(sx, sy, dx, dy, x[j], y[j], robot_r))
        best = min(best, d)
    return best


@njit(cache=True)
def _ray(k, n_rays, opening, a0, c0, s0):
    """Direction (unit vector) of ray k of n_rays spread over `opening` about the mount's
    direction a0 (cos c0, sin s0)."""
    a = a0 + opening * (k / (n_rays - 1) - 0.5) if n_rays > 1 else a0
    return _direction(a, a0, c0, s0)


@njit(cache=True)
def _direction(a, a0, c0, s0):
    """(cos a, sin a), given those of a0: the middle ray of an odd number runs along the
    mount's direction (a == a0 exactly), and sincos is a quarter of a transport step's
    instructions. Not at 0, where a0 may be -0 and a +0."""
    if a == a0 and a != 0.0:
        return c0, s0
    return np.cos(a), np.sin(a)


@njit(cache=True)
def bumpers(i, n_bump, span, size, x, y, phi, n_robots, robot_r, w):
    """Bit k set when bumper k (a size x size square on the front rim at angle
    -span..span) touches a wall, the prey, an obstacle or another robot."""
    nb = others(i, n_robots)
    return bumpers_nb(i, n_bump, span, size, x, y, phi, nb, nb.shape[0], robot_r, w)


@njit(cache=True, forceinline=True)
def bumpers_nb(i, n_bump, span, size, x, y, phi, nb, n_nb, robot_r, w):
    """bumpers over the robots nb[:n_nb] only. The squares lie within robot_r + 1.5 size of
    the centre: shapes farther than that are left out (a cull, not an approximation)."""
    reach = robot_r + 1.5 * size
    walls, prey, obst = W.near(w, x[i], y[i], reach)
    lim2 = (reach + robot_r + W.NEAR_EPS_M) ** 2
    robots = False
    for jj in range(n_nb):
        j = nb[jj]
        if (x[j] - x[i]) ** 2 + (y[j] - y[i]) ** 2 < lim2:
            robots = True
            break
    if not (walls or prey or obst or robots):
        return 0
    mask = 0
    half = 0.5 * size
    # the obstacles in a pass of their own, for the reason ir_distance_nb gives
    if obst:
        for k in range(n_bump):
            sx, sy, ux, uy = _bumper(k, n_bump, span, x[i], y[i], phi[i], robot_r + half)
            if W.square_hits_among(w, False, False, True, sx, sy, ux, uy, half):
                mask |= 1 << k
    for k in range(n_bump):
        sx, sy, ux, uy = _bumper(k, n_bump, span, x[i], y[i], phi[i], robot_r + half)
        hit = W.square_hits_among(w, walls, prey, False, sx, sy, ux, uy, half)
        jj = 0
        while robots and not hit and jj < n_nb:
            j = nb[jj]
            if (x[j] - x[i]) ** 2 + (y[j] - y[i]) ** 2 < lim2:
                hit = W.square_hits_circle(sx, sy, ux, uy, half, x[j], y[j], robot_r)
            jj += 1
        if hit:
            mask |= 1 << k
    return mask


@njit(cache=True)
def _bumper(k, n_bump, span, xi, yi, phi_i, r):
    """Bumper k of n_bump spread over -span..span about the heading phi_i: its square's
    centre, r from the robot's (xi, yi), and its outward direction (ux, uy)."""
    a = phi_i + span * (2.0 * k / (n_bump - 1) - 1.0) if n_bump > 1 else phi_i
    ux = np.cos(a)
    uy = np.sin(a)
    return xi + r * ux, yi + r * uy, ux, uy


# inline: with the obstacles' gap in it, LLVM no longer inlines it by itself, and the call
# (once per robot-step) cost more than the whole of it
@njit(cache=True, inline="always")
def clearance_nb(i, x, y, nb, n_nb, robot_r, w):
    """Smallest gap (m) between robot i's rim and a wall, the prey, an obstacle or another
    robot.

    A sensor that reaches no farther than this beyond the rim cannot see anything, so
    the sense stage skips its exact (and costlier) geometry: a cull, not an approximation."""
    gap = W.clearance(w, x[i], y[i], robot_r)
    best = INF
    for jj in range(n_nb):
        j = nb[jj]
        dx = x[j] - x[i]
        dy = y[j] - y[i]
        best = min(best, dx * dx + dy * dy)
    return min(gap, np.sqrt(best) - 2.0 * robot_r)
