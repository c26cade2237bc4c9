"""Static obstacles: line segments (a box is its four sides) and discs, of infinite mass,
that take part in the IR ray casts, the bumpers, the camera's line of sight and the
contacts, exactly as the arena's walls and the prey do (world.py, contacts.py).

A scenario's obstacles come from the config (`scenario.segments`, `scenario.boxes`,
`scenario.discs`, conf/scenario/) and reach the kernels as struct-of-arrays in each grid
point's record (params.POINT's `scenario`): `seg` (MAX_SEGMENTS, 4) rows x0, y0, x1, y1 (m)
and `disc` (MAX_DISCS, 3) rows x, y, r (m), the first `n_seg` and `n_disc` rows used, the
rest zero padding, so that every point of a batch has the same record type.

Python: `pack(cfg)` turns a composed config into those arrays; `check(cfg)` rejects an
obstacle that is malformed, leaves the arena, or covers the prey or the nest (ParamError
naming the key). Kernels: the exact primitives (ray, closest point, square overlap).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

INF = np.inf
MAX_SEGMENTS = 64      # a box is four segments
MAX_DISCS = 16
# params.POINT's `scenario` record
DTYPE = np.dtype([("n_seg", np.int64), ("seg", np.float64, (MAX_SEGMENTS, 4)),
                  ("n_disc", np.int64), ("disc", np.float64, (MAX_DISCS, 3))])


class GeometryError(ValueError):
    """An obstacle the simulation cannot use; the message names the key (params.ParamError
    wraps it)."""


def _rows(cfg: dict, key: str, width: int, what: str) -> list[tuple[float, ...]]:
    sc = cfg.get("scenario") or {}
    rows = sc.get(key) or []
    out = []
    for k, row in enumerate(rows):
        ok = isinstance(row, (list, tuple)) and len(row) == width and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in row)
        if not ok:
            raise GeometryError(f"scenario.{key}[{k}]={row!r}: must be {what}")
        out.append(tuple(float(v) for v in row))
    return out


def shapes(cfg: dict) -> tuple[list[tuple[float, ...]], list[tuple[float, ...]]]:
    """(segments, discs) of a composed config, boxes turned into their four sides; raises
    GeometryError for a malformed entry."""
    segs = _rows(cfg, "segments", 4, "[x0, y0, x1, y1] in m, two distinct end points")
    for k, (x0, y0, x1, y1) in enumerate(segs):
        if x0 == x1 and y0 == y1:
            raise GeometryError(f"scenario.segments[{k}]: its end points coincide; a segment "
                                f"needs length")
    for k, (x0, y0, x1, y1) in enumerate(_rows(cfg, "boxes", 4, "[x_lo, y_lo, x_hi, y_hi] in m")):
        if not (x0 < x1 and y0 < y1):
            raise GeometryError(f"scenario.boxes[{k}]=[{x0}, {y0}, {x1}, {y1}]: must have "
                                f"x_lo < x_hi and y_lo < y_hi")
        segs += [(x0, y0, x1, y0), (x1, y0, x1, y1), (x1, y1, x0, y1), (x0, y1, x0, y0)]
    discs = _rows(cfg, "discs", 3, "[x, y, radius] in m")
    for k, (_, _, r) in enumerate(discs):
        if r <= 0.0:
            raise GeometryError(f"scenario.discs[{k}]: radius {r} must be > 0")
    if len(segs) > MAX_SEGMENTS:
        raise GeometryError(f"scenario: {len(segs)} segments (a box counts 4); at most "
                            f"{MAX_SEGMENTS}")
    if len(discs) > MAX_DISCS:
        raise GeometryError(f"scenario.discs: {len(discs)} discs; at most {MAX_DISCS}")
    return segs, discs


def _dist_segment(px, py, x0, y0, x1, y1) -> float:
    qx, qy = closest_on_segment(px, py, x0, y0, x1, y1)
    return math.hypot(px - qx, py - qy)


def check(cfg: dict) -> None:
    """Raise GeometryError for an obstacle that is malformed, outside the arena, or that
    overlaps the prey's start disc or the nest (those could never be reached)."""
    segs, discs = shapes(cfg)
    a = cfg["arena"]
    w, h = float(a["width_m"]), float(a["height_m"])
    pr, px, py = (float(cfg["prey"][k]) for k in ("radius_m", "x_m", "y_m"))
    nx, ny, nr = (float(a[k]) for k in ("nest_x_m", "nest_y_m", "nest_radius_m"))
    labels = _labels(cfg)
    for (x0, y0, x1, y1), key in zip(segs, labels):
        if not all(0.0 <= v <= w for v in (x0, x1)) or not all(0.0 <= v <= h for v in (y0, y1)):
            raise GeometryError(f"{key}: leaves the {w} x {h} m arena")
        if _dist_segment(px, py, x0, y0, x1, y1) < pr:
            raise GeometryError(f"{key}: crosses the prey's start disc (prey.x_m, prey.y_m, "
                                f"prey.radius_m)")
        if _dist_segment(nx, ny, x0, y0, x1, y1) < nr:
            raise GeometryError(f"{key}: crosses the nest (arena.nest_*)")
    for k, (cx, cy, r) in enumerate(discs):
        key = f"scenario.discs[{k}]"
        if not (r <= cx <= w - r and r <= cy <= h - r):
            raise GeometryError(f"{key}=[{cx}, {cy}, {r}]: leaves the {w} x {h} m arena")
        if math.hypot(cx - px, cy - py) < r + pr:
            raise GeometryError(f"{key}: overlaps the prey's start disc")
        if math.hypot(cx - nx, cy - ny) < r + nr:
            raise GeometryError(f"{key}: overlaps the nest")


def _labels(cfg: dict) -> list[str]:
    sc = cfg.get("scenario") or {}
    out = [f"scenario.segments[{k}]" for k in range(len(sc.get("segments") or []))]
    for k in range(len(sc.get("boxes") or [])):
        out += [f"scenario.boxes[{k}]"] * 4
    return out


def pack(cfg: dict, rec: np.ndarray) -> None:
    """Fill a DTYPE record `rec` (in place) with the config's obstacles."""
    segs, discs = shapes(cfg)
    rec["n_seg"] = len(segs)
    rec["n_disc"] = len(discs)
    rec["seg"] = 0.0
    rec["disc"] = 0.0
    if segs:
        rec["seg"][:len(segs)] = segs
    if discs:
        rec["disc"][:len(discs)] = discs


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
    t = ((px - x0) * ex + (py - y0) * ey) / (ex * ex + ey * ey)
    t = min(max(t, 0.0), 1.0)
    return x0 + t * ex, y0 + t * ey


@njit(cache=True, inline="always")
def ray_segment(ox, oy, dx, dy, x0, y0, x1, y1):
    """Distance along the unit ray (o, d) to the segment; inf if missed (or parallel)."""
    ex = x1 - x0
    ey = y1 - y0
    den = dx * ey - dy * ex            # d x e
    if den == 0.0:
        return INF
    wx = x0 - ox
    wy = y0 - oy
    t = (wx * ey - wy * ex) / den      # o + t d = p0 + u e
    u = (wx * dy - wy * dx) / den
    if t < 0.0 or u < 0.0 or u > 1.0:
        return INF
    return t


@njit(cache=True, inline="always")
def square_hits_segment(sx, sy, ux, uy, half, x0, y0, x1, y1):
    """Does the square (centre s, axis u, half side) overlap the segment? (Separating
    axes: the square's two axes and the segment's normal.)"""
    ax = (x0 - sx) * ux + (y0 - sy) * uy        # end points in the square's frame
    ay = -(x0 - sx) * uy + (y0 - sy) * ux
    bx = (x1 - sx) * ux + (y1 - sy) * uy
    by = -(x1 - sx) * uy + (y1 - sy) * ux
    if max(ax, bx) <= -half or min(ax, bx) >= half or max(ay, by) <= -half or min(ay, by) >= half:
        return False
    nx = -(by - ay)
    ny = bx - ax
    return abs(nx * ax + ny * ay) < half * (abs(nx) + abs(ny))


@njit(cache=True)
def ray(seg, n_seg, disc, n_disc, ox, oy, dx, dy):
    """Distance (m) along the unit ray (o, d) to the nearest obstacle; inf if none is hit."""
    d = INF
    for k in range(n_seg):
        d = min(d, ray_segment(ox, oy, dx, dy, seg[k, 0], seg[k, 1], seg[k, 2], seg[k, 3]))
    for k in range(n_disc):
        d = min(d, ray_circle(ox, oy, dx, dy, disc[k, 0], disc[k, 1], disc[k, 2]))
    return d


@njit(cache=True)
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


@njit(cache=True)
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
def square_hits(seg, n_seg, disc, n_disc, sx, sy, ux, uy, half):
    """Does the square (centre s, axis u, half side) touch an obstacle?"""
    for k in range(n_seg):
        if square_hits_segment(sx, sy, ux, uy, half, seg[k, 0], seg[k, 1], seg[k, 2], seg[k, 3]):
            return True
    for k in range(n_disc):
        if square_hits_circle(sx, sy, ux, uy, half, disc[k, 0], disc[k, 1], disc[k, 2]):
            return True
    return False
