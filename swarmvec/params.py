"""Static parameters of a grid point, kept apart from the dynamic State.

A grid point's physical and behaviour constants are one typed record, `POINT`, generated
from the config schema (schema.py): one sub-record per config group, with the config's
own names and nesting, so that a kernel reads `p.sensors.ir.range_m` where the config
says `sensors.ir.range_m`. Whole numbers stay integers (int64), every other number is a
float64, angles in degrees arrive in radians (`offset_deg` -> `offset_rad`), an interval
`[lo, hi]` becomes two fields (`start_x_m` -> `start_x_lo_m`, `start_x_hi_m`), and a few
fields are derived (DERIVED). Each field's unit and allowed range sit beside it in the
schema; `describe()` lists them all.

`Params` holds the records of every grid point of a batch and the controller's integer
tables (fsm.py); `build_point(cfg)` is the one place a composed config becomes numbers.
"""

from __future__ import annotations

import dataclasses
import math
import typing
from typing import NamedTuple

import numpy as np

from . import obstacles as G
from . import schema, shapes

_DEG = math.pi / 180.0

# fields computed from the config rather than copied: {group path: [(name, dtype, unit, how)]}
DERIVED = {
    "sim": [
        ("time_limit_s", np.float64, "s", "sim.time_limit_s_per_kg x prey_mass"),
        ("record_every", np.int64, "steps", "record_every_s / sim.dt_s (a whole number, at least 1)"),
    ],
    "prey": [("mass_kg", np.float64, "kg", "prey_mass (the top-level factor)")],
    "robot": [("sideways", np.int64, "model", "robot.sideways as SIDEWAYS_SKID (0) or SIDEWAYS_GRIP (1)")],
    "controller.prepare": [
        ("alpha_from", np.int64, "model", "controller.prepare.alpha_from as ALPHA_FROM_ROBOT (0) or PREY (1)")
    ],
}
# robot.sideways, as the integer the kernels read (physics.py)
SIDEWAYS_MODELS = ("skid", "grip")
SIDEWAYS_SKID, SIDEWAYS_GRIP = 0, 1
# controller.prepare.alpha_from, as the integer the decide stage reads (fsm.py)
ALPHA_FROM = ("robot", "prey")
ALPHA_FROM_ROBOT, ALPHA_FROM_PREY = 0, 1


class Field(NamedTuple):
    """One leaf of POINT: where it lives, where its value comes from, what it means."""

    record: str  # path in POINT, e.g. "sensors.ir.offset_rad"
    config: str  # config path, e.g. "sensors.ir.offset_deg" ("" for derived fields)
    unit: str  # unit of the record's value
    range: schema.Range | None  # allowed config values (None for derived fields)
    scale: float  # record = scale * config value
    part: int  # -1, or 0/1 for the lo/hi end of an interval
    how: str = ""  # for derived fields: how the value is computed


def _leaf_type(tp):
    if tp in (float, int):
        return tp
    if typing.get_origin(tp) in (list, typing.List) and typing.get_args(tp) == (float,):
        return list
    return None  # bool, enum, str, optional: not a number the kernels read


def _generate(cls, prefix: str, fields: list[Field]) -> list[tuple]:
    """dtype description of schema dataclass `cls` at config path `prefix`; appends its
    leaves to `fields`."""
    hints = typing.get_type_hints(cls)
    out = []
    for f in dataclasses.fields(cls):
        tp = hints[f.name]
        path = prefix + f.name
        if dataclasses.is_dataclass(tp):
            sub = _generate(tp, path + ".", fields)
            if sub:  # (scenario: its record is obstacles.DTYPE)
                out.append((f.name, sub))
            continue
        kind = _leaf_type(tp)
        if kind is None or not prefix:  # top-level keys reach records through DERIVED
            continue
        unit, rng = f.metadata["unit"], f.metadata["range"]
        rec = prefix
        if kind is list:
            stem, _, tail = f.name.rpartition("_")
            for k, end in enumerate(("lo", "hi")):
                name = f"{stem}_{end}_{tail}"
                out.append((name, np.float64))
                fields.append(Field(rec + name, path, unit, rng, 1.0, k))
        elif f.name.endswith("_deg"):
            name = f.name[:-4] + "_rad"
            out.append((name, np.float64))
            fields.append(Field(rec + name, path, "rad", rng, _DEG, -1))
        else:
            out.append((f.name, np.int64 if kind is int else np.float64))
            fields.append(Field(rec + f.name, path, unit, rng, 1.0, -1))
    for name, dt, unit, how in DERIVED.get(prefix.rstrip("."), []):
        out.append((name, dt))
        fields.append(Field(prefix + name, "", unit, None, 1.0, -1, how))
    return out


FIELDS: list[Field] = []
# the scenario's obstacles as fixed-size padded arrays (obstacles.py), not one field per key;
# the prey's shape and its closed forms likewise (shapes.py)
POINT = np.dtype(_generate(schema.Config, "", FIELDS) + [("scenario", G.DTYPE), ("prey_shape", shapes.DTYPE)])
# config paths of every number validate() checks, with their schema metadata
_NUMBERS = []


def _numbers(cls, prefix: str) -> None:
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        tp = hints[f.name]
        if dataclasses.is_dataclass(tp):
            _numbers(tp, prefix + f.name + ".")
        elif _leaf_type(tp) in (float, int) and "range" in f.metadata:  # not run settings
            _NUMBERS.append((prefix + f.name, _leaf_type(tp), f.metadata["range"]))


_numbers(schema.Config, "")


def describe() -> list[Field]:
    """Every field of POINT with its config path, unit and range (for docs and tests)."""
    return list(FIELDS)


class ParamError(ValueError):
    """A parameter value a simulation cannot run with; the message names the key."""


def get(cfg: dict, path: str):
    node = cfg
    for part in path.split("."):
        if not isinstance(node, dict) or part not in node:
            raise ParamError(f"{path}: missing from the config")
        node = node[part]
    return node


def _number(cfg: dict, path: str) -> float:
    v = get(cfg, path)
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ParamError(f"{path}={v!r}: must be a number")
    try:
        v = float(v)
    except OverflowError:  # a whole number of hundreds of digits
        raise ParamError(f"{path}={str(v)[:20]}...: too large; give a physical value") from None
    if not math.isfinite(v):
        raise ParamError(f"{path}={v}: must be finite")
    return v


def _range_error(path: str, v, r: schema.Range, unit: str) -> str | None:
    lo_bad = v <= r.lo if r.lo_open else v < r.lo
    if not (lo_bad or v > r.hi):
        return None
    if math.isfinite(r.lo) and math.isfinite(r.hi) and not r.lo_open:
        words = " degrees" if unit == "deg" else ""
        return f"{path}={v}: must be in [{_bound(r.lo)}, {_bound(r.hi)}]{words}"
    if lo_bad:
        return f"{path}={v}: must be {'>' if r.lo_open else '>='} {_bound(r.lo)}"
    return f"{path}={v}: must be <= {_bound(r.hi)}"


def _bound(b: float) -> str:
    return str(int(b)) if float(b).is_integer() else repr(float(b))


def _choice(cfg: dict, path: str, allowed: tuple) -> str:
    v = get(cfg, path)
    v = getattr(v, "value", v)  # an Enum from the schema
    if v not in allowed:
        raise ParamError(f"{path}={v!r}: must be one of {', '.join(allowed)}")
    return v


def validate(cfg: dict) -> None:
    """Raise ParamError naming the first key whose value cannot be simulated: every number
    against its schema range, whole numbers, and the rules that tie keys together."""
    _choice(cfg, "robot.sideways", SIDEWAYS_MODELS)
    _choice(cfg, "controller.prepare.alpha_from", ALPHA_FROM)
    for path, _, _ in _NUMBERS:
        _number(cfg, path)
    for path, _, rng in _NUMBERS:
        msg = _range_error(path, get(cfg, path), rng, "deg" if path.endswith("_deg") else "")
        if msg:
            raise ParamError(msg)
    for path, kind, _ in _NUMBERS:
        if kind is int and float(get(cfg, path)) != int(get(cfg, path)):
            raise ParamError(f"{path}={get(cfg, path)}: must be a whole number")
    # the walk changes heading with probability turn_rate * dt per step
    if _number(cfg, "controller.walk.turn_rate_hz") * _number(cfg, "sim.dt_s") > 1.0:
        raise ParamError(
            f"controller.walk.turn_rate_hz={get(cfg, 'controller.walk.turn_rate_hz')}: "
            f"must be <= 1/sim.dt_s (a per-step probability)"
        )
    w, h = _number(cfg, "arena.width_m"), _number(cfg, "arena.height_m")
    pr = _number(cfg, "prey.radius_m")
    px, py = _number(cfg, "prey.x_m"), _number(cfg, "prey.y_m")
    disc = get(cfg, "prey.shape") != "polygon"  # a polygon's outline is checked below; radius_m unread
    if disc and not (pr <= px <= w - pr and pr <= py <= h - pr):
        raise ParamError(
            f"prey.x_m, prey.y_m=({px}, {py}) with prey.radius_m={pr}: the prey must lie inside "
            f"the {w} x {h} m arena"
        )
    nx, ny, nr = (_number(cfg, f"arena.nest_{k}") for k in ("x_m", "y_m", "radius_m"))
    if not (nr <= nx <= w - nr and nr <= ny <= h - nr):
        raise ParamError(
            f"arena.nest_x_m, arena.nest_y_m=({nx}, {ny}) with arena.nest_radius_m={nr}: the nest "
            f"must lie inside the {w} x {h} m arena"
        )
    # a prey that starts inside the arrival circle is "transported" at its first step
    reach = _number(cfg, "sim.success_dist_m")
    start = math.hypot(px - _number(cfg, "arena.nest_x_m"), py - _number(cfg, "arena.nest_y_m"))
    if reach >= start:
        raise ParamError(
            f"sim.success_dist_m={get(cfg, 'sim.success_dist_m')}: must be less than the prey's "
            f"start distance from the nest ({start:.2f} m), else every trial succeeds at once"
        )
    try:
        polygon = shapes.kind(cfg) == "polygon"
        out = shapes.outline(cfg, px, py, 0.0) if polygon else None
    except shapes.ShapeError as e:
        raise ParamError(str(e)) from None
    if polygon and not ((out >= 0.0).all() and (out[:, 0] <= w).all() and (out[:, 1] <= h).all()):
        raise ParamError(
            f"prey.vertices_m at prey.x_m, prey.y_m=({px}, {py}): "
            f"the polygon must lie inside the {w} x {h} m arena"
        )
    for axis, size in (("x", w), ("y", h)):
        lo, hi = _interval(cfg, f"arena.start_{axis}_m")
        rr = _number(cfg, "robot.radius_m")
        if not (0 <= lo - rr and hi + rr <= size and lo <= hi):
            raise ParamError(
                f"arena.start_{axis}_m=[{lo}, {hi}]: must be an interval inside "
                f"the arena, a robot radius from the walls"
            )
    rec = _number(cfg, "record_every_s") / _number(cfg, "sim.dt_s")
    if rec < 1 - 1e-9:
        raise ParamError(f"record_every_s={get(cfg, 'record_every_s')}: must be >= sim.dt_s")
    if abs(rec - round(rec)) > 1e-6 * rec:  # sampled every step that many steps: not rounded silently
        dt = _number(cfg, "sim.dt_s")
        lo, hi = max(1, math.floor(rec)), math.ceil(rec)
        raise ParamError(
            f"record_every_s={get(cfg, 'record_every_s')}: must be a whole number of steps of "
            f"sim.dt_s={get(cfg, 'sim.dt_s')}, e.g. {lo * dt:g} or {hi * dt:g}"
        )
    try:
        G.check(cfg)
    except G.GeometryError as e:
        raise ParamError(str(e)) from None


def _interval(cfg: dict, path: str) -> tuple[float, float]:
    v = get(cfg, path)
    ok = (
        isinstance(v, (list, tuple))
        and len(v) == 2
        and all(isinstance(e, (int, float)) and not isinstance(e, bool) and math.isfinite(e) for e in v)
    )
    if not ok:
        raise ParamError(f"{path}={v!r}: must be an interval [lo, hi] of two finite numbers")
    return float(v[0]), float(v[1])


def build_point(cfg: dict) -> np.record:
    """The POINT record of one grid point from its composed config (a plain dict); its
    fields read as attributes (`point.sensors.ir.range_m`), in Python and in kernels."""
    validate(cfg)
    rec = np.zeros((), POINT)
    for f in FIELDS:
        if not f.config:
            continue
        v = _interval(cfg, f.config)[f.part] if f.part >= 0 else f.scale * _number(cfg, f.config)
        _put(rec, f.record, v)
    prey_mass = _number(cfg, "prey_mass")
    # a Python float product: inf, not a numpy warning, on overflow (checked below)
    limit = _number(cfg, "sim.time_limit_s_per_kg") * prey_mass
    if not math.isfinite(limit):
        raise ParamError(
            f"prey_mass={get(cfg, 'prey_mass')}: the time limit "
            f"sim.time_limit_s_per_kg x prey_mass overflows; use a physical mass"
        )
    _put(rec, "sim.time_limit_s", limit)
    every = _number(cfg, "record_every_s") / _number(cfg, "sim.dt_s")
    _put(rec, "sim.record_every", max(1, int(round(every))))
    _put(rec, "prey.mass_kg", prey_mass)
    _put(rec, "robot.sideways", SIDEWAYS_MODELS.index(_choice(cfg, "robot.sideways", SIDEWAYS_MODELS)))
    alpha_from = _choice(cfg, "controller.prepare.alpha_from", ALPHA_FROM)
    _put(rec, "controller.prepare.alpha_from", ALPHA_FROM.index(alpha_from))
    G.pack(cfg, rec["scenario"])
    shapes.pack(cfg, rec["prey_shape"])
    for f in FIELDS:
        v = column(rec, f.record)
        assert np.isfinite(v), f"{f.record} is filled with a finite value"
    return np.rec.array(rec.reshape(1))[0]


def _put(rec: np.ndarray, path: str, value) -> None:
    *groups, leaf = path.split(".")
    node = rec
    for g in groups:
        node = node[g]
    node[leaf] = value


def column(points, path: str):
    """The field `path` ("sim.dt_s") of a POINT record or of an array of them."""
    node = points
    for part in path.split("."):
        node = node[part]
    return node


class Params(NamedTuple):
    """Static description of the grid points of a batch.

    point:  (n_points,) POINT records, a numpy.recarray (the numbers; see the module docstring)
    tables: fsm.Tables with one more leading axis, (n_points, ...): each point's strategy
    """

    point: np.ndarray
    tables: NamedTuple
