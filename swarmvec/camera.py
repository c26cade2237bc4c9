"""The omni-directional camera (thesis 2.2.3, Table 4.2): at the robot's centre, range
1 m; it sees the prey, the nest and robots whose LED is on, with colour, noisy
distance (multiplicative, eq. 2.1) and noisy bearing; an object is seen when its
noisy distance falls in range (thesis: "after adding noise to the distance") and no
static obstacle (geometry.py) cuts the line of sight to it: to the nearest point of the
prey's or the nest's rim (on the line to its centre), to a robot's LED (its centre). Not
in the thesis (its arena has no obstacles); robots and the prey occlude nothing, as there.

A polygon prey is seen the same way: the distance to the nearest point of its outline
(for a disc that point is on the line to the centre), the bearing of its centroid, and
CF_PREY_R, the centroid's distance less the rim's (a disc's radius), which the controller
adds to the rim distance to place the prey's centre (fsm.decide).

`look` fills a feature vector (indices CF_*) that event derivation reads. Each object's
distance and bearing noise are the two halves of one normal pair: draw k of the camera
stream, k = 0 prey, 1 nest, 2 + j robot j.
"""

import numpy as np
from numba import njit

from . import jitflags  # noqa: F401  (Numba's cache saved under a lock: cachelock.py)
from .neighbours import others
from .rng import STREAM_CAM, normal_pair
from .vocabulary import LED_FLAGGED, LED_OFF, LED_PURPLE, LED_RECRUITER, LED_WHITE, N_LED  # noqa: F401
from .world import has_polygon, prey_distance, sight_blocked, wrap

(
    CF_PREY_SEEN,
    CF_PREY_D,
    CF_PREY_B,
    CF_NEST_SEEN,
    CF_NEST_D,
    CF_NEST_B,
    CF_LEAD_SEEN,
    CF_LEAD_D,
    CF_LEAD_B,
    CF_WHITE_NEAR,
    CF_ASSIGNED,
    CF_RECRUITER,
    CF_PURPLE,
    CF_OCCUPIED,
    CF_PREY_R,
    N_CF,
) = range(16)

# noise is drawn only for robots within this many sigmas of the range (box cull): the
# camera model truncates the distance noise there
N_SIGMA_CULL = 4.0
# no normal of rng.normal_pair exceeds sqrt(-2 ln 2^-33) = 6.764 in size (its u1 >= 2^-33):
# a robot nearer than range / (1 + NOISE_MAX sigma) is in range whatever its draw
NOISE_MAX = 6.8


@njit(cache=True)
def reach(p):
    """Farthest centre-to-centre distance (m) at which the camera can see a robot: the
    corner of its cull box (see look_nb)."""
    cam = p.sensors.camera
    return cam.range_m * (1.0 + N_SIGMA_CULL * cam.dist_noise_sigma) * np.sqrt(2.0)


@njit(cache=True)
def look(
    out,
    i,
    key,
    step,
    x,
    y,
    phi,
    led,
    n_robots,
    w,
    nest_x,
    nest_y,
    nest_r,
    cam_range,
    d_sigma,
    b_sigma,
    pair_dist,
    free_dist,
    free_angle,
):
    """look over every other robot (see look_nb)."""
    nb = others(i, n_robots)
    look_nb(
        out,
        i,
        key,
        step,
        x,
        y,
        phi,
        led,
        nb,
        nb.shape[0],
        w,
        nest_x,
        nest_y,
        nest_r,
        cam_range,
        d_sigma,
        b_sigma,
        pair_dist,
        free_dist,
        free_angle,
        True,
    )


@njit(cache=True, forceinline=True)
def look_nb(
    out,
    i,
    key,
    step,
    x,
    y,
    phi,
    led,
    nb,
    n_nb,
    w,
    nest_x,
    nest_y,
    nest_r,
    cam_range,
    d_sigma,
    b_sigma,
    pair_dist,
    free_dist,
    free_angle,
    peers,
):
    """Fill out[:N_CF] with what robot i's camera sees (world w: the prey).

    Distances are to the prey's and nest's rims and to other robots' centres (their
    LED). The 'leader' is the nearest robot showing that it has found the prey
    (white, recruiter or flagged); 'occupied' is a robot within free_dist and within
    free_angle of the prey's bearing (thesis Fig. 3.3b). With `peers` False (a state that
    reads nothing else of other robots, fsm.Tables.peers) only CF_LEAD_SEEN of the robot
    features is filled: it is the same as with peers, and a leader surely in range despite
    the noise (NOISE_MAX) needs no draw.
    """
    out[:] = 0.0
    xi = x[i]
    yi = y[i]
    ph = phi[i]
    # prey
    dx = w.prey_x - xi
    dy = w.prey_y - yi
    if has_polygon(w.poly):  # its outline's nearest point: the rim's distance and the sight line
        d, tx, ty = prey_distance(w, xi, yi)
        rho = np.sqrt(dx * dx + dy * dy) - d
    else:
        d = np.sqrt(dx * dx + dy * dy) - w.prey_r
        tx = w.prey_x
        ty = w.prey_y
        rho = w.prey_r
    if d - N_SIGMA_CULL * d_sigma * abs(d) <= cam_range:  # draw noise only when it can matter
        n_d, n_b = normal_pair(key, step, STREAM_CAM, 0)
        d0 = d
        d = d * (1.0 + d_sigma * n_d)
        if d <= cam_range and not sight_blocked(w, xi, yi, tx, ty, d0):
            out[CF_PREY_SEEN] = 1.0
            out[CF_PREY_D] = max(d, 0.0)
            out[CF_PREY_B] = wrap(np.arctan2(dy, dx) - ph + b_sigma * n_b)
            out[CF_PREY_R] = rho
    # nest
    dx = nest_x - xi
    dy = nest_y - yi
    d = np.sqrt(dx * dx + dy * dy) - nest_r
    if d - N_SIGMA_CULL * d_sigma * abs(d) <= cam_range:
        n_d, n_b = normal_pair(key, step, STREAM_CAM, 1)
        d0 = d
        d = d * (1.0 + d_sigma * n_d)
        if d <= cam_range and not sight_blocked(w, xi, yi, nest_x, nest_y, d0):
            out[CF_NEST_SEEN] = 1.0
            out[CF_NEST_D] = max(d, 0.0)
            out[CF_NEST_B] = wrap(np.arctan2(dy, dx) - ph + b_sigma * n_b)
    # robots with their LED on
    lead_d = np.inf
    reach = cam_range * (1.0 + N_SIGMA_CULL * d_sigma)
    for jj in range(n_nb):
        j = nb[jj]
        c = led[j]
        if c == LED_OFF:
            continue
        dx = x[j] - xi
        dy = y[j] - yi
        if abs(dx) > reach or abs(dy) > reach:
            continue
        if not peers:
            if c == LED_WHITE or c == LED_RECRUITER or c == LED_FLAGGED:
                d0 = np.sqrt(dx * dx + dy * dy)
                if d0 * (1.0 + abs(d_sigma) * NOISE_MAX) > cam_range:  # the draw decides, as below
                    n_d, _ = normal_pair(key, step, STREAM_CAM, 2 + j)
                    if d0 * (1.0 + d_sigma * n_d) > cam_range:
                        continue
                if not sight_blocked(w, xi, yi, x[j], y[j], d0):
                    out[CF_LEAD_SEEN] = 1.0
                    break  # all the lean path fills
            continue
        n_d, n_b = normal_pair(key, step, STREAM_CAM, 2 + j)
        d0 = np.sqrt(dx * dx + dy * dy)
        d = d0 * (1.0 + d_sigma * n_d)
        if d > cam_range or sight_blocked(w, xi, yi, x[j], y[j], d0):
            continue
        lead = (c == LED_WHITE or c == LED_RECRUITER or c == LED_FLAGGED) and d < lead_d
        spot = out[CF_PREY_SEEN] > 0.0 and d < free_dist
        if lead or spot:  # the bearing only where a feature reads it
            b = wrap(np.arctan2(dy, dx) - ph + b_sigma * n_b)
            if lead:
                lead_d = d
                out[CF_LEAD_SEEN] = 1.0
                out[CF_LEAD_D] = d
                out[CF_LEAD_B] = b
            if spot and abs(wrap(b - out[CF_PREY_B])) < free_angle:
                out[CF_OCCUPIED] = 1.0
        if c == LED_WHITE and d < pair_dist:
            out[CF_WHITE_NEAR] = 1.0
        if c == LED_RECRUITER or c == LED_FLAGGED:
            out[CF_ASSIGNED] = 1.0
        if c == LED_RECRUITER:
            out[CF_RECRUITER] = 1.0
        if c == LED_PURPLE:
            out[CF_PURPLE] = 1.0
