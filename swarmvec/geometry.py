"""The exact geometry of static obstacles (segments and discs, obstacles.py) and of a
polygon prey (shapes.py) for the kernels: ray casts, the nearest point, a bumper square's
overlap, the line of sight, the gap around a disc. The IR sensors, bumpers, camera
(world.py) and contacts (contacts.py) use them exactly as they use the arena's walls and
the prey.

Obstacles are passed as seg (k, 4) rows x0, y0, x1, y1 and disc (l, 3) rows x, y, r (m),
of which the first n_seg and n_disc are used. A polygon prey is a POLY record: its convex
outline placed in the world (`place`), vertices counter-clockwise with each edge's outward
unit normal; the one representation its sensing and its contacts read.

No kernel here can raise (divisions guarded). The obstacle kernels are inline="always": a
call to a jitted function (its error status checked after it) in a sensor kernel keeps Numba
from pruning the reference counts of that kernel's arrays, an atomic increment and decrement
per array per call, with obstacles or without. The polygon's kernels are calls, not inlined:
the disc prey's sensor loops never run them, and inlined they made those loops slower
(sidebyside 0.95 against 0.98 not inlined, in the search phase).
"""

import numpy as np
from numba import njit

from . import jitflags  # noqa: F401  (Numba's cache saved under a lock: cachelock.py)
from .shapes import MAX_VERTICES

INF = np.inf

# a convex polygon in the world: n vertices v (counter-clockwise), edge k from v[k] to
# v[k + 1] with outward unit normal nrm[k], its centroid (x, y) and orientation (c, s)
POLY = np.dtype(
    [
        ("n", np.int64),
        ("x", np.float64),
        ("y", np.float64),
        ("c", np.float64),
        ("s", np.float64),
        ("v", np.float64, (MAX_VERTICES, 2)),
        ("nrm", np.float64, (MAX_VERTICES, 2)),
    ]
)


@njit(cache=True)
def place(q, body, x, y, th):
    """Write into the POLY record q the polygon of the shapes.DTYPE record `body` at pose
    (x, y, th): centroid (x, y), turned by th (rad)."""
    c = np.cos(th)
    s = np.sin(th)
    n = body.n
    q.n = n
    q.x = x
    q.y = y
    q.c = c
    q.s = s
    bv = body.v
    v = q.v
    for k in range(n):
        v[k, 0] = x + c * bv[k, 0] - s * bv[k, 1]
        v[k, 1] = y + s * bv[k, 0] + c * bv[k, 1]
    nrm = q.nrm
    for k in range(n):
        k1 = k + 1 if k + 1 < n else 0
        ex = v[k1, 0] - v[k, 0]
        ey = v[k1, 1] - v[k, 1]
        L = np.sqrt(ex * ex + ey * ey)
        L = 1.0 / L if L > 0.0 else 0.0  # (edges have length: shapes.vertices)
        nrm[k, 0] = ey * L  # the right-hand normal of a counter-clockwise edge points out
        nrm[k, 1] = -ex * L


@njit(cache=True)
def ray_polygon(ox, oy, dx, dy, q):
    """Distance along the unit ray (o, d) to the convex polygon q (POLY); 0 from inside;
    inf if missed (Cyrus-Beck: the ray clipped by each edge's half-plane)."""
    t_in = 0.0
    t_out = INF
    v = q.v
    nrm = q.nrm
    for k in range(q.n):
        nx = nrm[k, 0]
        ny = nrm[k, 1]
        num = (v[k, 0] - ox) * nx + (v[k, 1] - oy) * ny  # > 0: o inside this half-plane
        den = dx * nx + dy * ny
        if den < 0.0:
            t_in = max(t_in, num / den)
        elif den > 0.0:
            t_out = min(t_out, num / den)
        elif num < 0.0:  # parallel to the edge, outside its half-plane
            return INF
    if t_in > t_out:
        return INF
    return t_in


@njit(cache=True)
def point_polygon(px, py, q):
    """(d, nx, ny, cx, cy): the signed distance (m) from the point p to the convex polygon
    q's boundary (< 0 inside), the outward unit normal there (from q towards p), and q's
    boundary point c nearest to p. Inside, the nearest edge is the one p is least deep
    behind, and c is p's projection on it."""
    v = q.v
    nrm = q.nrm
    n = q.n
    best = -INF
    kb = 0
    for k in range(n):
        sep = (px - v[k, 0]) * nrm[k, 0] + (py - v[k, 1]) * nrm[k, 1]
        if sep > best:
            best = sep
            kb = k
    if best <= 0.0:  # inside (or on the boundary)
        nx = nrm[kb, 0]
        ny = nrm[kb, 1]
        return best, nx, ny, px - best * nx, py - best * ny
    d2 = INF
    cx = 0.0
    cy = 0.0
    for k in range(n):
        k1 = k + 1 if k + 1 < n else 0
        ax, ay = closest_on_segment(px, py, v[k, 0], v[k, 1], v[k1, 0], v[k1, 1])
        e2 = (px - ax) ** 2 + (py - ay) ** 2
        if e2 < d2:
            d2 = e2
            cx = ax
            cy = ay
    d = np.sqrt(d2)
    if d > 0.0:
        return d, (px - cx) / d, (py - cy) / d, cx, cy
    return 0.0, nrm[kb, 0], nrm[kb, 1], cx, cy


@njit(cache=True)
def square_hits_polygon(sx, sy, ux, uy, half, q):
    """Does the square (centre s, axis u, half side) overlap the convex polygon q?
    (Separating axes: the square's two axes and the polygon's edge normals.)"""
    v = q.v
    lo_a = INF
    hi_a = -INF
    lo_b = INF
    hi_b = -INF
    for k in range(q.n):
        wx = v[k, 0] - sx
        wy = v[k, 1] - sy
        a = wx * ux + wy * uy
        b = -wx * uy + wy * ux
        lo_a = min(lo_a, a)
        hi_a = max(hi_a, a)
        lo_b = min(lo_b, b)
        hi_b = max(hi_b, b)
    if hi_a <= -half or lo_a >= half or hi_b <= -half or lo_b >= half:
        return False
    nrm = q.nrm
    for k in range(q.n):
        nx = nrm[k, 0]
        ny = nrm[k, 1]
        ext = half * (abs(ux * nx + uy * ny) + abs(-uy * nx + ux * ny))
        if (sx - v[k, 0]) * nx + (sy - v[k, 1]) * ny >= ext:
            return False
    return True


# ---- the exact primitives (kernels) -----------------------------------------------------


@njit(cache=True)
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


@njit(cache=True)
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
def closest_on_segment(px, py, x0, y0, x1, y1):
    """The point of the segment (x0, y0)-(x1, y1) nearest to (px, py)."""
    ex = x1 - x0
    ey = y1 - y0
    l2 = ex * ex + ey * ey
    # segments have length (obstacles.check): the guard only spares the callers a raise path
    t = ((px - x0) * ex + (py - y0) * ey) / l2 if l2 > 0.0 else 0.0
    t = min(max(t, 0.0), 1.0)
    return x0 + t * ex, y0 + t * ey


@njit(cache=True)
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


@njit(cache=True)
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


@njit(cache=True)
def inside_closed(seg, n_seg, x, y):
    """Whether (x, y) lies inside a closed chain of segments: consecutive rows each ending
    where the next begins, the last where the first began (a box's four sides, as
    obstacles.shapes packs them). An open wall encloses nothing. Even-odd crossings of the
    ray from (x, y) towards +x."""
    s0 = 0
    for k in range(n_seg):
        last = k + 1 == n_seg or seg[k, 2] != seg[k + 1, 0] or seg[k, 3] != seg[k + 1, 1]
        if not last:
            continue
        if seg[k, 2] == seg[s0, 0] and seg[k, 3] == seg[s0, 1] and k > s0:  # closed
            inside = False
            for j in range(s0, k + 1):
                x0, y0, x1, y1 = seg[j, 0], seg[j, 1], seg[j, 2], seg[j, 3]
                if (y0 > y) != (y1 > y) and x < x0 + (y - y0) * (x1 - x0) / (y1 - y0):
                    inside = not inside
            if inside:
                return True
        s0 = k + 1
    return False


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
