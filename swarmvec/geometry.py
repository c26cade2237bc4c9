"""The exact geometry of static obstacles (segments and discs, obstacles.py) for the
kernels: ray casts, the nearest point, a bumper square's overlap, the line of sight, the
gap around a disc. The IR sensors, bumpers, camera (world.py) and contacts (contacts.py)
use them exactly as they use the arena's walls and the prey.

Obstacles are passed as seg (k, 4) rows x0, y0, x1, y1 and disc (l, 3) rows x, y, r (m),
of which the first n_seg and n_disc are used.

Every kernel here is inline="always" and cannot raise: a call to a jitted function (its
error status checked after it) in a sensor kernel keeps Numba from pruning the reference
counts of that kernel's arrays, an atomic increment and decrement per array per call,
with obstacles or without.
"""

import numpy as np
from numba import njit

INF = np.inf


# ---- the exact primitives (kernels) -----------------------------------------------------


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
def square_hits_circle(sx, sy, ux, uy, half, cx, cy, r):
    """Does the square (centre s, axis u, half side) overlap the circle (c, r)?"""
    dx = cx - sx
    dy = cy - sy
    a = dx * ux + dy * uy
    b = -dx * uy + dy * ux
    ca = min(max(a, -half), half)
    cb = min(max(b, -half), half)
    return (a - ca) ** 2 + (b - cb) ** 2 < r * r


@njit(cache=True, inline="always")
def closest_on_segment(px, py, x0, y0, x1, y1):
    """The point of the segment (x0, y0)-(x1, y1) nearest to (px, py)."""
    ex = x1 - x0
    ey = y1 - y0
    l2 = ex * ex + ey * ey
    # segments have length (obstacles.check): the guard only spares the callers a raise path
    t = ((px - x0) * ex + (py - y0) * ey) / l2 if l2 > 0.0 else 0.0
    t = min(max(t, 0.0), 1.0)
    return x0 + t * ex, y0 + t * ey


@njit(cache=True, inline="always")
def ray_segment(ox, oy, dx, dy, x0, y0, x1, y1):
    """Distance along the unit ray (o, d) to the segment; inf if missed (or parallel)."""
    ex = x1 - x0
    ey = y1 - y0
    den = dx * ey - dy * ex  # d x e
    if den == 0.0:
        return INF
    wx = x0 - ox
    wy = y0 - oy
    t = (wx * ey - wy * ex) / den  # o + t d = p0 + u e
    u = (wx * dy - wy * dx) / den
    if t < 0.0 or u < 0.0 or u > 1.0:
        return INF
    return t


@njit(cache=True, inline="always")
def square_hits_segment(sx, sy, ux, uy, half, x0, y0, x1, y1):
    """Does the square (centre s, axis u, half side) overlap the segment? (Separating
    axes: the square's two axes and the segment's normal.)"""
    ax = (x0 - sx) * ux + (y0 - sy) * uy  # end points in the square's frame
    ay = -(x0 - sx) * uy + (y0 - sy) * ux
    bx = (x1 - sx) * ux + (y1 - sy) * uy
    by = -(x1 - sx) * uy + (y1 - sy) * ux
    if max(ax, bx) <= -half or min(ax, bx) >= half or max(ay, by) <= -half or min(ay, by) >= half:
        return False
    nx = -(by - ay)
    ny = bx - ax
    return abs(nx * ax + ny * ay) < half * (abs(nx) + abs(ny))


@njit(cache=True, inline="always")
def ray(seg, n_seg, disc, n_disc, ox, oy, dx, dy):
    """Distance (m) along the unit ray (o, d) to the nearest obstacle; inf if none is hit."""
    d = INF
    for k in range(n_seg):
        d = min(d, ray_segment(ox, oy, dx, dy, seg[k, 0], seg[k, 1], seg[k, 2], seg[k, 3]))
    for k in range(n_disc):
        d = min(d, ray_circle(ox, oy, dx, dy, disc[k, 0], disc[k, 1], disc[k, 2]))
    return d


@njit(cache=True, inline="always")
def blocked(seg, n_seg, disc, n_disc, ox, oy, tx, ty, dist):
    """Is the line of sight from (ox, oy) towards (tx, ty) blocked by an obstacle nearer
    than `dist` (m) along it?"""
    if n_seg == 0 and n_disc == 0:
        return False
    dx = tx - ox
    dy = ty - oy
    L = np.sqrt(dx * dx + dy * dy)
    if L == 0.0:
        return False
    return ray(seg, n_seg, disc, n_disc, ox, oy, dx / L, dy / L) < dist


@njit(cache=True, inline="always")
def gap(seg, n_seg, disc, n_disc, x, y, r):
    """Smallest gap (m) between the disc (x, y, r) and an obstacle (inf: none)."""
    best = INF
    for k in range(n_seg):
        qx, qy = closest_on_segment(x, y, seg[k, 0], seg[k, 1], seg[k, 2], seg[k, 3])
        best = min(best, np.sqrt((qx - x) ** 2 + (qy - y) ** 2) - r)
    for k in range(n_disc):
        best = min(best, np.sqrt((disc[k, 0] - x) ** 2 + (disc[k, 1] - y) ** 2) - disc[k, 2] - r)
    return best


@njit(cache=True, inline="always")
def square_hits(seg, n_seg, disc, n_disc, sx, sy, ux, uy, half):
    """Does the square (centre s, axis u, half side) touch an obstacle?"""
    for k in range(n_seg):
        if square_hits_segment(sx, sy, ux, uy, half, seg[k, 0], seg[k, 1], seg[k, 2], seg[k, 3]):
            return True
    for k in range(n_disc):
        if square_hits_circle(sx, sy, ux, uy, half, disc[k, 0], disc[k, 1], disc[k, 2]):
            return True
    return False
