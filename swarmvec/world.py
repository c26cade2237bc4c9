"""The world the robots sense, as geometry queries: the arena's four walls, the prey (its
disc, thesis Table 4.1, or its convex polygon, geometry.POLY) and the scenario's static
obstacles (segments and discs, geometry.py), plus the exact primitives the queries are
built from.

Sensors ask the world, not its shapes: `ray` (nearest hit along a ray), `square_hits`
(does a bumper's square touch anything) and `clearance` (the gap around a disc). Robots
are not part of the world; each sensor loops over its neighbours itself (they carry
LEDs, and the neighbour lists bound the loop). Obstacles are shapes behind these same
queries, so the sensors did not change when they came.
"""

from typing import NamedTuple

import numpy as np
from numba import njit, types
from numba.extending import overload

from . import geometry as G
from . import jitflags  # noqa: F401  (Numba's cache saved under a lock: cachelock.py)
from .geometry import ray_circle, square_hits_circle  # noqa: F401  (the world's primitives)
from .obstacles import record

INF = np.inf
NO_OBSTACLES = record()
NO_POLYGON = np.rec.array(np.zeros(1, G.POLY))[0]  # n = 0: the prey is its disc


class World(NamedTuple):
    """One trial's world at one step (m): the arena box [0, width] x [0, height], the
    prey and the obstacles, an obstacles.DTYPE record (segments seg[:n_seg], rows
    x0, y0, x1, y1; discs disc[:n_disc], rows x, y, r). A record, not its arrays: it is
    passed as one pointer, so carrying it costs the sensors' calls nothing (arrays in the
    tuple cost each call a few percent of a robot-step, with no obstacle at all). None:
    the engine's batch has no obstacles at any point, and the queries below are compiled
    without their code (`obstacles_of`).

    The prey is the disc (prey_x, prey_y, prey_r) unless `poly` (a geometry.POLY record)
    has vertices: then it is that polygon, and prey_r its circumscribed radius (the culls'
    bound). `poly` None: no point of the engine's batch has a polygon prey, and the queries
    are compiled without the polygon's code (`polygon_of`)."""

    width_m: float
    height_m: float
    prey_x: float
    prey_y: float
    prey_r: float
    obst: np.record = NO_OBSTACLES
    poly: np.record = NO_POLYGON


_TWO_PI = 2.0 * np.pi


@njit(cache=True)
def wrap(a):
    """Angle wrapped to [-pi, pi): (a + pi) % 2 pi - pi, Python's float modulo."""
    x = a + np.pi
    # Within one turn of [0, 2 pi) (a difference of two angles), Python's x % 2 pi is one
    # rounding of x, x + 2 pi or x - 2 pi (fmod is exact there, and x - 2 pi too), so those
    # cases skip the library call, 5 % of the engine's time. Bit for bit the same
    # (tests/test_kernels.py)
    if 0.0 <= x < _TWO_PI:
        pass
    elif -_TWO_PI < x < 0.0:
        x = x + _TWO_PI  # fmod gives x; the sign fix-up adds 2 pi
    elif _TWO_PI <= x < 2.0 * _TWO_PI:
        x = x - _TWO_PI
    else:
        x = x % _TWO_PI
    return x - np.pi


@njit(cache=True)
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


# margin (m) of `near`: rounding must never make it leave out a shape that is in reach
NEAR_EPS_M = 1e-9


@njit(cache=True, inline="always")
def near(w, x, y, reach):
    """(walls, prey, obstacles): whether a wall, the prey, an obstacle comes within `reach`
    (m) of the point (x, y). A shape that does not is farther than `reach` along every ray
    from there."""
    r = reach + NEAR_EPS_M
    walls = min(min(x, w.width_m - x), min(y, w.height_m - y)) < r
    dx = w.prey_x - x
    dy = w.prey_y - y
    obst = obstacle_gap(w.obst, x, y, 0.0) < r
    return walls, dx * dx + dy * dy < (r + w.prey_r) ** 2, obst


@njit(cache=True, inline="always")
def ray(w, ox, oy, dx, dy):
    """Distance (m) along the unit ray (o, d), from inside the arena, to the nearest wall,
    the prey or an obstacle."""
    return ray_among(w, True, True, True, ox, oy, dx, dy)


@njit(cache=True, inline="always")
def ray_among(w, walls, prey, obst, ox, oy, dx, dy):
    """`ray` among the shapes flagged (see `near`); inf when none is."""
    d = ray_box(ox, oy, dx, dy, w.width_m, w.height_m) if walls else INF
    if prey:
        if has_polygon(w.poly):
            d = min(d, polygon_ray(w.poly, ox, oy, dx, dy))
        else:
            d = min(d, ray_circle(ox, oy, dx, dy, w.prey_x, w.prey_y, w.prey_r))
    if obst:
        d = min(d, obstacle_ray(w.obst, ox, oy, dx, dy))
    return d


@njit(cache=True, inline="always")
def square_hits(w, sx, sy, ux, uy, half):
    """Does the square (centre s, axis u, half side) cross a wall or touch the prey or an
    obstacle?"""
    return square_hits_among(w, True, True, True, sx, sy, ux, uy, half)


@njit(cache=True, inline="always")
def square_hits_among(w, walls, prey, obst, sx, sy, ux, uy, half):
    """`square_hits` among the shapes flagged (see `near`); False when none is."""
    if walls:
        ext = half * (abs(ux) + abs(uy))
        if sx - ext < 0.0 or sx + ext > w.width_m or sy - ext < 0.0 or sy + ext > w.height_m:
            return True
    if prey:
        if has_polygon(w.poly):
            if polygon_square_hits(w.poly, sx, sy, ux, uy, half):
                return True
        elif square_hits_circle(sx, sy, ux, uy, half, w.prey_x, w.prey_y, w.prey_r):
            return True
    if not obst:
        return False
    return obstacle_square_hits(w.obst, sx, sy, ux, uy, half)


@njit(cache=True, inline="always")
def clearance(w, x, y, r):
    """Smallest gap (m) between the disc (x, y, r) and a wall, the prey or an obstacle."""
    gap = min(min(x, w.width_m - x), min(y, w.height_m - y)) - r
    if has_polygon(w.poly):
        gap = min(gap, prey_distance(w, x, y)[0] - r)
    else:
        dx = w.prey_x - x
        dy = w.prey_y - y
        gap = min(gap, np.sqrt(dx * dx + dy * dy) - w.prey_r - r)
    if has_obstacles(w.obst):
        gap = min(gap, obstacle_gap(w.obst, x, y, r))
    return gap


@njit(cache=True, inline="always")
def prey_distance(w, x, y):
    """(d, qx, qy): the distance (m) from (x, y) to the prey's rim and the rim's point
    nearest to (x, y) (for a disc, on the line to its centre)."""
    if has_polygon(w.poly):
        d, _, _, qx, qy = polygon_point(w.poly, x, y)
        return d, qx, qy
    dx = w.prey_x - x
    dy = w.prey_y - y
    c = np.sqrt(dx * dx + dy * dy)
    f = w.prey_r / c if c > 0.0 else 0.0
    return c - w.prey_r, w.prey_x - f * dx, w.prey_y - f * dy


@njit(cache=True, inline="always")
def sight_blocked(w, ox, oy, tx, ty, dist):
    """Does an obstacle cut the line of sight from (ox, oy) towards (tx, ty) within `dist`
    (m)? (Robots and the prey do not occlude: the thesis's camera sees through them.)"""
    if not has_obstacles(w.obst):
        return False
    return obstacle_blocked(w.obst, ox, oy, tx, ty, dist)


# ---- the obstacles of a World: a record, or None for a batch without any --------------
#
# Each query is a plain function (run as it is with NUMBA_DISABLE_JIT) and, compiled, an
# overload chosen by the type of `o`: for None it is the constant, so a batch whose points
# have no obstacles compiles none of their code (the cold compile of the default sweep's
# engine: 20.9-22.3 s against 26.6-27.3 s, alternating, 2026-12-16); for a record it is
# the code that was inline here before. They are calls, which LLVM inlines: inlined by
# Numba (inline="always") they cost the compile what they saved. Measured against the
# inlined code: `bench sidebyside` 1.00 and 0.97 (1 thread, search and transport), the
# obstacles scenario 3.29-3.45 s against 3.71-4.11 s (16 trials, 1 thread), the same results.


def obstacles_of(p, marker):
    """The grid point's obstacles (p.scenario, an obstacles.DTYPE record), or None when
    `marker` (engine.Scratch.obstacles) is None: no point of the batch has any."""
    return None if marker is None else p.scenario


# each query on a record, written once: the plain functions below and the overloads' record
# case both run these


def _has(o):
    return o.n_seg > 0 or o.n_disc > 0


def _gap(o, x, y, r):
    if o.n_seg == 0 and o.n_disc == 0:
        return INF
    return G.gap(o.seg, o.n_seg, o.disc, o.n_disc, x, y, r)


def _inside(o, x, y):
    return G.inside_closed(o.seg, o.n_seg, x, y)


def _ray(o, ox, oy, dx, dy):
    return G.ray(o.seg, o.n_seg, o.disc, o.n_disc, ox, oy, dx, dy)


def _hits(o, sx, sy, ux, uy, half):
    return G.square_hits(o.seg, o.n_seg, o.disc, o.n_disc, sx, sy, ux, uy, half)


def _blocked(o, ox, oy, tx, ty, dist):
    return G.blocked(o.seg, o.n_seg, o.disc, o.n_disc, ox, oy, tx, ty, dist)


def has_obstacles(o):
    """Whether the obstacles `o` (a record or None) hold a segment or a disc."""
    return o is not None and _has(o)


def obstacle_gap(o, x, y, r):
    """Smallest gap (m) between the disc (x, y, r) and an obstacle of `o` (inf: none)."""
    return INF if o is None else _gap(o, x, y, r)


def obstacle_inside(o, x, y):
    """Whether (x, y) lies inside a solid obstacle of `o` (a box, or any closed chain of
    segments), where a gap to its sides says nothing."""
    return False if o is None else _inside(o, x, y)


def obstacle_ray(o, ox, oy, dx, dy):
    """Distance (m) along the unit ray (o, d) to the nearest obstacle (inf: none hit)."""
    return INF if o is None else _ray(o, ox, oy, dx, dy)


def obstacle_square_hits(o, sx, sy, ux, uy, half):
    """Does the square (centre s, axis u, half side) touch an obstacle?"""
    return False if o is None else _hits(o, sx, sy, ux, uy, half)


def obstacle_blocked(o, ox, oy, tx, ty, dist):
    """Is the line of sight from (ox, oy) towards (tx, ty) blocked by an obstacle nearer
    than `dist` (m)?"""
    return False if o is None else _blocked(o, ox, oy, tx, ty, dist)


def none_type(o):
    """Whether the Numba type `o` is None's (an overload's constant case)."""
    return isinstance(o, (types.NoneType, types.Omitted))


@overload(obstacles_of)
def _obstacles_of(p, marker):
    if none_type(marker):
        return lambda p, marker: None
    return lambda p, marker: p.scenario


@overload(has_obstacles)
def _has_obstacles(o):
    return (lambda o: False) if none_type(o) else _has


@overload(obstacle_gap)
def _obstacle_gap(o, x, y, r):
    return (lambda o, x, y, r: INF) if none_type(o) else _gap


@overload(obstacle_inside)
def _obstacle_inside(o, x, y):
    return (lambda o, x, y: False) if none_type(o) else _inside


@overload(obstacle_ray)
def _obstacle_ray(o, ox, oy, dx, dy):
    return (lambda o, ox, oy, dx, dy: INF) if none_type(o) else _ray


@overload(obstacle_square_hits)
def _obstacle_square_hits(o, sx, sy, ux, uy, half):
    return (lambda o, sx, sy, ux, uy, half: False) if none_type(o) else _hits


@overload(obstacle_blocked)
def _obstacle_blocked(o, ox, oy, tx, ty, dist):
    return (lambda o, ox, oy, tx, ty, dist: False) if none_type(o) else _blocked


# ---- the prey's outline in a World: a geometry.POLY record, or None for a batch of discs ---
#
# As the obstacles above: a plain function and an overload chosen by the type of `q`, the
# constant for None, so that a batch whose prey is a disc at every point compiles none of
# the polygon's geometry (with the neighbour grid's pruning, the trial loop's optimised IR
# 16,730 -> 14,793 lines; the default sweep's cold compile a median of 27.9 -> 23.7 s,
# alternating, 2026-12-16). The None cases are never reached at run time: a point with a
# polygon prey makes the outline a record (engine.Scratch.poly).


def _outline(a):
    q = a[0]
    q.n = 0  # a disc until placed (a point of the batch may have one)
    return q


def _has_polygon(q):
    return q.n > 0


def _polygon_point(q, x, y):
    return G.point_polygon(x, y, q)


def _polygon_ray(q, ox, oy, dx, dy):
    return G.ray_polygon(ox, oy, dx, dy, q)


def _polygon_hits(q, sx, sy, ux, uy, half):
    return G.square_hits_polygon(sx, sy, ux, uy, half, q)


def _place_polygon(q, body, x, y, th):
    G.place(q, body, x, y, th)


def polygon_of(a):
    """The outline record a[0] (a (1,) geometry.POLY array), cleared to a disc (n = 0), or
    None when `a` is None: no point of the batch has a polygon prey."""
    return None if a is None else _outline(a)


def has_polygon(q):
    """Whether the outline `q` (a record or None) has vertices: the prey is that polygon."""
    return q is not None and _has_polygon(q)


def polygon_point(q, x, y):
    """geometry.point_polygon of (x, y) and the outline `q`: (d, nx, ny, qx, qy)."""
    return (INF, 0.0, 0.0, 0.0, 0.0) if q is None else _polygon_point(q, x, y)


def polygon_ray(q, ox, oy, dx, dy):
    """Distance (m) along the unit ray (o, d) to the outline `q` (inf: not hit)."""
    return INF if q is None else _polygon_ray(q, ox, oy, dx, dy)


def polygon_square_hits(q, sx, sy, ux, uy, half):
    """Does the square (centre s, axis u, half side) touch the outline `q`?"""
    return False if q is None else _polygon_hits(q, sx, sy, ux, uy, half)


def place_polygon(q, body, x, y, th):
    """The outline `q` of the prey shape `body` (shapes.DTYPE) at the pose (x, y, th)
    (geometry.place); nothing for None."""
    if q is not None:
        _place_polygon(q, body, x, y, th)


@overload(polygon_of)
def _polygon_of(a):
    return (lambda a: None) if none_type(a) else _outline


@overload(has_polygon)
def _has_polygon_typed(q):
    return (lambda q: False) if none_type(q) else _has_polygon


@overload(polygon_point)
def _polygon_point_typed(q, x, y):
    return (lambda q, x, y: (INF, 0.0, 0.0, 0.0, 0.0)) if none_type(q) else _polygon_point


@overload(polygon_ray)
def _polygon_ray_typed(q, ox, oy, dx, dy):
    return (lambda q, ox, oy, dx, dy: INF) if none_type(q) else _polygon_ray


@overload(polygon_square_hits)
def _polygon_hits_typed(q, sx, sy, ux, uy, half):
    return (lambda q, sx, sy, ux, uy, half: False) if none_type(q) else _polygon_hits


@overload(place_polygon)
def _place_polygon_typed(q, body, x, y, th):
    return (lambda q, body, x, y, th: None) if none_type(q) else _place_polygon
