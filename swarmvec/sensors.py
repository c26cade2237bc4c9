"""Ray-cast IR sensors, bumpers and the omni-directional camera (thesis 2.2.3).

Geometry helpers are exact for the world's shapes (circles and the arena box);
the sensor models add noise as eq. 2.1, S' = S N(1, sigma).
"""
import numpy as np
from numba import njit

from .neighbours import others

INF = np.inf

# LED colours (thesis 3.3); OFF robots are invisible to cameras
LED_OFF, LED_WHITE, LED_PURPLE, LED_RECRUITER, LED_FLAGGED = 0, 1, 2, 3, 4
N_LED = 5


@njit(cache=True, inline="always")
def wrap(a):
    """Angle wrapped to [-pi, pi)."""
    return (a + np.pi) % (2.0 * np.pi) - np.pi


@njit(cache=True, inline="always")
def ray_circle(ox, oy, dx, dy, cx, cy, r):
    """Distance along the unit ray (o, d) to the circle (c, r); 0 from inside; inf if missed."""
    fx = ox - cx
    fy = oy - cy
    b = fx * dx + fy * dy
    c = fx * fx + fy * fy - r * r
    if c <= 0.0:
        return 0.0
    disc = b * b - c
    if disc < 0.0 or b > 0.0:
        return INF
    return -b - np.sqrt(disc)


@njit(cache=True, inline="always")
def ray_box(ox, oy, dx, dy, width, height):
    """Distance along the unit ray from inside the box [0, W] x [0, H] to its walls."""
    tx = INF
    ty = INF
    if dx > 0.0:
        tx = (width - ox) / dx
    elif dx < 0.0:
        tx = -ox / dx
    if dy > 0.0:
        ty = (height - oy) / dy
    elif dy < 0.0:
        ty = -oy / dy
    return max(min(tx, ty), 0.0)


@njit(cache=True, inline="always")
def proximity(dist, range_m):
    """IR reading before noise: 1 - d/range inside the range, 0 when nothing is in range."""
    if dist >= range_m:
        return 0.0
    return 1.0 - dist / range_m


@njit(cache=True)
def ir_distance(i, sensor_angle, n_rays, opening, x, y, phi, n_robots, robot_r, prey_x, prey_y,
                prey_r, width, height, range_m):
    """Nearest hit (m) over the sensor's rays, from its mount on robot i's rim."""
    nb = others(i, n_robots)
    return ir_distance_nb(i, sensor_angle, n_rays, opening, x, y, phi, nb, nb.shape[0], robot_r,
                          prey_x, prey_y, prey_r, width, height, range_m)


@njit(cache=True)
def ir_distance_nb(i, sensor_angle, n_rays, opening, x, y, phi, nb, n_nb, robot_r, prey_x, prey_y,
                   prey_r, width, height, range_m):
    """ir_distance over the robots nb[:n_nb] only (neighbours.py)."""
    a0 = phi[i] + sensor_angle
    sx = x[i] + robot_r * np.cos(a0)
    sy = y[i] + robot_r * np.sin(a0)
    best = INF
    reach = range_m + 2.0 * robot_r
    for k in range(n_rays):
        a = a0 + opening * (k / (n_rays - 1) - 0.5) if n_rays > 1 else a0
        dx = np.cos(a)
        dy = np.sin(a)
        d = ray_box(sx, sy, dx, dy, width, height)
        d = min(d, ray_circle(sx, sy, dx, dy, prey_x, prey_y, prey_r))
        for jj in range(n_nb):
            j = nb[jj]
            ex = x[j] - sx
            ey = y[j] - sy
            if abs(ex) > reach or abs(ey) > reach:    # cheap cull before the exact test
                continue
            d = min(d, ray_circle(sx, sy, dx, dy, x[j], y[j], robot_r))
        best = min(best, d)
    return best


@njit(cache=True, inline="always")
def square_hits_circle(sx, sy, ux, uy, half, cx, cy, r):
    """Does the square (centre s, axis u, half side) overlap the circle (c, r)?"""
    dx = cx - sx
    dy = cy - sy
    a = dx * ux + dy * uy
    b = -dx * uy + dy * ux
    ca = min(max(a, -half), half)
    cb = min(max(b, -half), half)
    return (a - ca) ** 2 + (b - cb) ** 2 < r * r


@njit(cache=True)
def bumpers(i, n_bump, span, size, x, y, phi, n_robots, robot_r, prey_x, prey_y, prey_r,
            width, height):
    """Bit k set when bumper k (a size x size square on the front rim at angle
    -span..span) touches a wall, the prey or another robot."""
    nb = others(i, n_robots)
    return bumpers_nb(i, n_bump, span, size, x, y, phi, nb, nb.shape[0], robot_r, prey_x, prey_y,
                      prey_r, width, height)


@njit(cache=True)
def bumpers_nb(i, n_bump, span, size, x, y, phi, nb, n_nb, robot_r, prey_x, prey_y, prey_r,
               width, height):
    """bumpers over the robots nb[:n_nb] only."""
    mask = 0
    half = 0.5 * size
    for k in range(n_bump):
        a = phi[i] + span * (2.0 * k / (n_bump - 1) - 1.0) if n_bump > 1 else phi[i]
        ux = np.cos(a)
        uy = np.sin(a)
        sx = x[i] + (robot_r + half) * ux
        sy = y[i] + (robot_r + half) * uy
        ext = half * (abs(ux) + abs(uy))     # half extent of the turned square on each axis
        hit = sx - ext < 0.0 or sx + ext > width or sy - ext < 0.0 or sy + ext > height
        if not hit:
            hit = square_hits_circle(sx, sy, ux, uy, half, prey_x, prey_y, prey_r)
        jj = 0
        while not hit and jj < n_nb:
            j = nb[jj]
            hit = square_hits_circle(sx, sy, ux, uy, half, x[j], y[j], robot_r)
            jj += 1
        if hit:
            mask |= 1 << k
    return mask


@njit(cache=True)
def clearance_nb(i, x, y, nb, n_nb, robot_r, prey_x, prey_y, prey_r, width, height):
    """Smallest gap (m) between robot i's rim and a wall, the prey or another robot.

    A sensor that reaches no farther than this beyond the rim cannot see anything, so
    the engine skips its exact (and costlier) geometry: a cull, not an approximation."""
    gap = min(min(x[i], width - x[i]), min(y[i], height - y[i])) - robot_r
    dx = prey_x - x[i]
    dy = prey_y - y[i]
    gap = min(gap, np.sqrt(dx * dx + dy * dy) - prey_r - robot_r)
    best = INF
    for jj in range(n_nb):
        j = nb[jj]
        dx = x[j] - x[i]
        dy = y[j] - y[i]
        best = min(best, dx * dx + dy * dy)
    return min(gap, np.sqrt(best) - 2.0 * robot_r)
