"""A scenario's static obstacles as data: line segments (a box is its four sides) and
discs, read from the config (`scenario.segments`, `scenario.boxes`, `scenario.discs`,
conf/scenario/), checked, and packed for the kernels (geometry.py holds those).

They reach the kernels as struct-of-arrays in each grid point's record (params.POINT's
`scenario`, DTYPE): `seg` (MAX_SEGMENTS, 4) rows x0, y0, x1, y1 (m) and `disc`
(MAX_DISCS, 3) rows x, y, r (m), the first `n_seg` and `n_disc` rows used, the rest zero
padding, so that every point of a batch has the same record type.

`shapes(cfg)` / `arrays(cfg)` read them, `check(cfg)` rejects an obstacle that is
malformed, leaves the arena, or covers the prey or the nest (one line naming the row),
`pack(cfg, rec)` fills a DTYPE record. Light (NumPy only): plots draw obstacles with it.
"""

from __future__ import annotations

import math

import numpy as np

from . import shapes as prey_shape

MAX_SEGMENTS = 64  # a box is four segments
MAX_DISCS = 16
# params.POINT's `scenario` record
DTYPE = np.dtype(
    [
        ("n_seg", np.int64),
        ("seg", np.float64, (MAX_SEGMENTS, 4)),
        ("n_disc", np.int64),
        ("disc", np.float64, (MAX_DISCS, 3)),
    ]
)


class GeometryError(ValueError):
    """An obstacle the simulation cannot use; the message names the key (params.ParamError
    wraps it)."""


def _rows(cfg: dict, key: str, width: int, what: str) -> list[tuple[float, ...]]:
    sc = cfg.get("scenario") or {}
    rows = sc.get(key) or []
    out = []
    for k, row in enumerate(rows):
        ok = (
            isinstance(row, (list, tuple))
            and len(row) == width
            and all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in row)
        )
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
            raise GeometryError(f"scenario.segments[{k}]: its end points coincide; a segment needs length")
    for k, (x0, y0, x1, y1) in enumerate(_rows(cfg, "boxes", 4, "[x_lo, y_lo, x_hi, y_hi] in m")):
        if not (x0 < x1 and y0 < y1):
            raise GeometryError(
                f"scenario.boxes[{k}]=[{x0}, {y0}, {x1}, {y1}]: must have x_lo < x_hi and y_lo < y_hi"
            )
        segs += [(x0, y0, x1, y0), (x1, y0, x1, y1), (x1, y1, x0, y1), (x0, y1, x0, y0)]
    discs = _rows(cfg, "discs", 3, "[x, y, radius] in m")
    for k, (_, _, r) in enumerate(discs):
        if r <= 0.0:
            raise GeometryError(f"scenario.discs[{k}]: radius {r} must be > 0")
    if len(segs) > MAX_SEGMENTS:
        raise GeometryError(f"scenario: {len(segs)} segments (a box counts 4); at most {MAX_SEGMENTS}")
    if len(discs) > MAX_DISCS:
        raise GeometryError(f"scenario.discs: {len(discs)} discs; at most {MAX_DISCS}")
    return segs, discs


def _dist_segment(px, py, x0, y0, x1, y1) -> float:
    ex, ey = x1 - x0, y1 - y0
    t = min(max(((px - x0) * ex + (py - y0) * ey) / (ex * ex + ey * ey), 0.0), 1.0)
    return math.hypot(px - x0 - t * ex, py - y0 - t * ey)


def _dist_box(px, py, x0, y0, x1, y1) -> float:
    """Distance from a point to the solid box [x0, x1] x [y0, y1] (0 inside it)."""
    return math.hypot(max(x0 - px, 0.0, px - x1), max(y0 - py, 0.0, py - y1))


def check(cfg: dict) -> None:
    """Raise GeometryError for an obstacle that is malformed, outside the arena, or that
    overlaps the prey's start disc or the nest (those could never be reached)."""
    segs, discs = shapes(cfg)
    a = cfg["arena"]
    w, h = float(a["width_m"]), float(a["height_m"])
    pr, px, py = (float(cfg["prey"][k]) for k in ("radius_m", "x_m", "y_m"))
    if prey_shape.kind(cfg) == "polygon":  # its circumscribed disc (params.validate checked it)
        pr = float(np.hypot(*prey_shape.vertices(cfg).T).max())
    nx, ny, nr = (float(a[k]) for k in ("nest_x_m", "nest_y_m", "nest_radius_m"))
    labels = _labels(cfg)
    # a box is solid: the prey or the nest inside one is as unreachable as one its sides cross
    for k, box in enumerate(_rows(cfg, "boxes", 4, "[x_lo, y_lo, x_hi, y_hi] in m")):
        if _dist_box(px, py, *box) < pr:
            raise GeometryError(f"scenario.boxes[{k}]: covers the prey's start disc (prey.x_m, prey.y_m)")
        if _dist_box(nx, ny, *box) < nr:
            raise GeometryError(f"scenario.boxes[{k}]: covers the nest (arena.nest_*)")
    for (x0, y0, x1, y1), key in zip(segs, labels):
        if not all(0.0 <= v <= w for v in (x0, x1)) or not all(0.0 <= v <= h for v in (y0, y1)):
            raise GeometryError(f"{key}: leaves the {w} x {h} m arena")
        if _dist_segment(px, py, x0, y0, x1, y1) < pr:
            raise GeometryError(f"{key}: crosses the prey's start disc (prey.x_m, prey.y_m, prey.radius_m)")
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


def arrays(cfg: dict) -> tuple[np.ndarray, np.ndarray]:
    """The config's obstacles as (segments (k, 4), discs (l, 3)) arrays, boxes as sides
    (for drawings and tools; an old run's config without `scenario` has none)."""
    segs, discs = shapes(cfg)
    return np.array(segs, float).reshape(-1, 4), np.array(discs, float).reshape(-1, 3)


def record(segs=(), discs=()) -> np.record:
    """A DTYPE record of the given rows (segments [x0, y0, x1, y1], discs [x, y, r]), as
    world.World carries it (tests, tools; the engine reads each point's own)."""
    rec = np.zeros((), DTYPE)
    _fill(rec, [tuple(r) for r in segs], [tuple(r) for r in discs])
    return np.rec.array(rec.reshape(1))[0]


def pack(cfg: dict, rec: np.ndarray) -> None:
    """Fill a DTYPE record `rec` (in place) with the config's obstacles."""
    _fill(rec, *shapes(cfg))


def _fill(rec, segs, discs) -> None:
    rec["n_seg"] = len(segs)
    rec["n_disc"] = len(discs)
    rec["seg"] = 0.0
    rec["disc"] = 0.0
    if segs:
        rec["seg"][: len(segs)] = segs
    if discs:
        rec["disc"][: len(discs)] = discs
