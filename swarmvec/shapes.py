"""The prey's shape as data: a disc (the thesis's, Table 4.1) or a convex polygon, read from
the config (`prey.shape`, `prey.vertices_m`, conf/prey/, conf/scenario/polygon.yaml),
checked, and reduced to the closed forms the kernels need.

A polygon's vertices are in the prey's body frame: counter-clockwise, centroid at the
origin, at most MAX_VERTICES, strictly convex. Its closed forms, for a uniform plate of
mass m (the footprint presses evenly on the floor):
  * moment of inertia about the centroid, I = m/6 sum c_i (|a|^2 + a.b + |b|^2) / sum c_i,
    c_i = a x b over the edges a -> b;
  * the mean distance of the footprint's area from the centroid, r_eff = (1/A) int |r| dA:
    the floor's friction torque on a prey spinning in place is mu m g r_eff (2R/3 for a
    disc). Exact, per fan triangle (centroid, a, b): in polar coordinates about the
    centroid, with h the edge's distance from it and t = s/h along the edge from the foot
    of h, int |r| dA = h^3/6 [t sqrt(1 + t^2) + asinh t] between the edge's ends;
  * the circumscribed radius (the largest vertex distance): a bound for culls and checks.

They reach the kernels as one record per grid point, params.POINT's `prey_shape` (DTYPE).
Light (NumPy only).
"""

from __future__ import annotations

import math

import numpy as np

DISC, POLYGON = 0, 1
SHAPES = ("disc", "polygon")
MAX_VERTICES = 8
DTYPE = np.dtype(
    [
        ("kind", np.int64),  # DISC or POLYGON
        ("n", np.int64),  # vertices used (0 for a disc)
        ("v", np.float64, (MAX_VERTICES, 2)),  # body frame, counter-clockwise (m)
        ("inertia_kgm2", np.float64),  # about the centroid, of prey_mass
        ("r_eff_m", np.float64),  # mean distance of the footprint from the centroid
        ("bound_m", np.float64),  # circumscribed radius (a disc: its radius)
    ]
)


class ShapeError(ValueError):
    """A prey shape the simulation cannot use; the message names the key (params.ParamError
    wraps it)."""


def kind(cfg: dict) -> str:
    """'disc' or 'polygon' (an old run's config without prey.shape is a disc)."""
    v = cfg["prey"].get("shape", "disc")
    v = getattr(v, "value", v)  # an Enum from the schema
    if v not in SHAPES:
        raise ShapeError(f"prey.shape={v!r}: must be one of {', '.join(SHAPES)}")
    return v


def vertices(cfg: dict) -> np.ndarray:
    """The checked (k, 2) vertices of a polygon prey (body frame, m); raises ShapeError."""
    rows = cfg["prey"].get("vertices_m") or []
    key = "prey.vertices_m"
    if not isinstance(rows, (list, tuple)) or not 3 <= len(rows) <= MAX_VERTICES:
        n = len(rows) if isinstance(rows, (list, tuple)) else rows
        raise ShapeError(
            f"{key}: {n!r} vertices; prey.shape=polygon needs 3 to {MAX_VERTICES} rows [x, y] (m)"
        )
    for k, row in enumerate(rows):
        ok = (
            isinstance(row, (list, tuple))
            and len(row) == 2
            and all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in row)
        )
        if not ok:
            raise ShapeError(f"{key}[{k}]={row!r}: must be [x, y] in m")
    v = np.array(rows, float)
    e = np.roll(v, -1, axis=0) - v
    if (np.hypot(e[:, 0], e[:, 1]) == 0.0).any():
        raise ShapeError(f"{key}: two consecutive vertices coincide")
    turn = e[:, 0] * np.roll(e[:, 1], -1) - e[:, 1] * np.roll(e[:, 0], -1)
    size = float(np.abs(v).max())
    if not (turn > 1e-12 * size * size).all():
        raise ShapeError(f"{key}: must be a strictly convex polygon, vertices counter-clockwise")
    if _area(v) <= 0.0 or _winding(v) != 1:
        raise ShapeError(f"{key}: must be a strictly convex polygon, vertices counter-clockwise")
    c = _centroid(v)
    if math.hypot(*c) > 1e-9 * max(size, 1.0):
        raise ShapeError(
            f"{key}: its centroid is at ({c[0]:.6g}, {c[1]:.6g}); "
            "must be at the origin (the prey's body frame)"
        )
    return v


def _winding(v: np.ndarray) -> int:
    """How many times the edges turn round (1 for a simple convex polygon)."""
    e = np.roll(v, -1, axis=0) - v
    ang = np.arctan2(e[:, 1], e[:, 0])
    d = np.mod(np.diff(np.append(ang, ang[0])) + math.pi, 2 * math.pi) - math.pi
    return int(round(d.sum() / (2 * math.pi)))


def _area(v: np.ndarray) -> float:
    a, b = v, np.roll(v, -1, axis=0)
    return 0.5 * float((a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]).sum())


def _centroid(v: np.ndarray) -> tuple[float, float]:
    a, b = v, np.roll(v, -1, axis=0)
    c = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    k = 1.0 / (3.0 * c.sum())
    return float(((a[:, 0] + b[:, 0]) * c).sum() * k), float(((a[:, 1] + b[:, 1]) * c).sum() * k)


def area(v: np.ndarray) -> float:
    """Area (m^2) of the counter-clockwise polygon v."""
    return _area(np.asarray(v, float))


def inertia(v: np.ndarray, mass: float) -> float:
    """Moment of inertia (kg m^2) of a uniform polygon of `mass` about the origin (its
    centroid)."""
    a, b = np.asarray(v, float), np.roll(np.asarray(v, float), -1, axis=0)
    c = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    s = (a * a).sum(1) + (a * b).sum(1) + (b * b).sum(1)
    return mass * float((c * s).sum()) / (6.0 * float(c.sum()))


def mean_radius(v: np.ndarray) -> float:
    """(1/A) int |r| dA over the polygon (m), r from the origin inside it (closed form per
    fan triangle, see the module doc)."""
    v = np.asarray(v, float)
    total = 0.0
    for a, b in zip(v, np.roll(v, -1, axis=0)):
        e = b - a
        length = math.hypot(*e)
        u = e / length
        h = a[0] * u[1] - a[1] * u[0]  # the edge's distance from the origin (> 0: CCW)
        sa = float(a @ u)  # signed positions of the ends along the edge from the foot
        sb = float(b @ u)
        g = lambda t: t * math.sqrt(1.0 + t * t) + math.asinh(t)  # noqa: E731
        total += h**3 / 6.0 * (g(sb / h) - g(sa / h))
    return total / _area(v)


def pack(cfg: dict, rec: np.ndarray) -> None:
    """Fill a DTYPE record `rec` (in place) with the config's prey shape (prey_mass)."""
    mass = float(cfg["prey_mass"])
    rec["v"] = 0.0
    if kind(cfg) == "disc":
        r = float(cfg["prey"]["radius_m"])
        rec["kind"], rec["n"] = DISC, 0
        rec["inertia_kgm2"], rec["r_eff_m"], rec["bound_m"] = 0.5 * mass * r * r, 2.0 * r / 3.0, r
        return
    v = vertices(cfg)
    rec["kind"], rec["n"] = POLYGON, len(v)
    rec["v"][: len(v)] = v
    rec["inertia_kgm2"] = inertia(v, mass)
    rec["r_eff_m"] = mean_radius(v)
    rec["bound_m"] = float(np.hypot(v[:, 0], v[:, 1]).max())


def outline(cfg: dict, x: float, y: float, angle: float) -> np.ndarray:
    """A polygon prey's (k, 2) vertices in the world at pose (x, y, angle) (checks, tools)."""
    v = vertices(cfg)
    c, s = math.cos(angle), math.sin(angle)
    return np.stack([x + c * v[:, 0] - s * v[:, 1], y + s * v[:, 0] + c * v[:, 1]], axis=1)
