"""The search space of `swarmvec.optimize`: numeric config keys, each with bounds.

    space = parse("{controller.prepare.alpha_behind_deg:[20,60], n_robots:[3,8]}", base_cfgs)
    cfg = space.configure(base_cfgs[0], x)      # a candidate's config, validated

The text is Hydra's dict syntax (the same grammar as the overrides), or the path of a
YAML file holding the same mapping (`key: [low, high]`, dotted keys or nested mappings).
Any key of the schema whose type is a number can be searched; a key the schema types `int` is searched on the
integers (bounds must be whole numbers; candidates are rounded, and pycma is told via
`integer_variables`). The start point is the config's current value of every key (the
composed config, so `key=value` among the overrides sets it); it must lie within the
bounds. Every corner of the box is checked against params.validate before anything runs
(a box the simulator refuses at a corner is a mistake in the bounds). A point strictly
inside can still break a rule its corners keep (a rule not convex in the searched keys:
e.g. scenario=obstacles with prey.x_m:[6,12], whose start disc overlaps a pillar between
6.06 and 7.94 m); `broken_rule` names it, and swarmvec.optimize resamples such a candidate.
"""

from __future__ import annotations

import copy
import itertools
import math
from dataclasses import dataclass
from enum import Enum
from pathlib import Path

import numpy as np

from . import params as P
from .config import _schema_node, _unknown_key  # one place that names unknown keys
from .errors import ConfigError, number
from .schema import RUN_KEYS

# corners of the box checked against params.validate (2**d configs); above this many keys,
# each bound alone
_MAX_CORNER_KEYS = 10


@dataclass(frozen=True)
class Space:
    """Box bounds of the searched keys (all arrays shape (d,), in the keys' own units).

    keys: dotted config paths, in the user's order; lo, hi: bounds (float64); integer:
    the schema types the key int (values rounded to whole numbers); x0: the start, the
    base config's value of each key."""

    keys: tuple[str, ...]
    lo: np.ndarray
    hi: np.ndarray
    integer: np.ndarray
    x0: np.ndarray

    @property
    def dim(self) -> int:
        return len(self.keys)

    def values(self, x) -> dict[str, float | int]:
        """The config values of point x (d,): clipped into the box, ints rounded."""
        x = np.clip(np.asarray(x, dtype=np.float64), self.lo, self.hi)
        return {k: (int(round(float(v))) if i else float(v)) for k, v, i in zip(self.keys, x, self.integer)}

    def configure(self, base: dict, x) -> dict:
        """A deep copy of the composed config `base` with point x set, validated
        (raises ConfigError naming the key when the simulator cannot run it)."""
        cfg = copy.deepcopy(base)
        for k, v in self.values(x).items():
            _set(cfg, k, v)
        try:
            P.validate(cfg)
        except P.ParamError as e:
            raise ConfigError(f"search: {e}") from None
        return cfg

    def broken_rule(self, bases: list[dict], x) -> str:
        """The rule point x breaks at the first grid point whose config (of `bases`) refuses
        it (params.validate's message, prefixed with the point's index when there are
        several), or "" when every point accepts it."""
        for j, base in enumerate(bases):
            try:
                self.configure(base, x)
            except ConfigError as e:
                msg = str(e).removeprefix("search: ")
                return msg if len(bases) == 1 else f"grid point {j}: {msg}"
        return ""

    def box(self) -> str:
        """The bounds as text: "key:[low, high], ..." (for messages)."""
        return ", ".join(f"{k}:[{number(a)}, {number(b)}]" for k, a, b in zip(self.keys, self.lo, self.hi))

    def describe(self) -> list[dict]:
        """JSON-ready description (manifests, fingerprints)."""
        return [
            {"key": k, "low": _num(lo, i), "high": _num(hi, i), "integer": bool(i), "start": _num(s, i)}
            for k, lo, hi, i, s in zip(self.keys, self.lo, self.hi, self.integer, self.x0)
        ]


def parse(spec, base_cfgs: list[dict], grid_keys: tuple[str, ...] = ()) -> Space:
    """The Space of `spec` (dict text, a YAML file's path, or a mapping key -> [low, high])
    over the composed configs of the objective's grid points; ConfigError for any mistake."""
    mapping = _flat(_mapping(spec))
    if not mapping:
        raise ConfigError(
            "search: empty; give at least one key, e.g. "
            "search='{controller.prepare.alpha_behind_deg:[20,60]}'"
        )
    keys, lo, hi, integer, x0 = [], [], [], [], []
    for key, bounds in mapping.items():
        key = str(key)
        is_int = _numeric_type(key)
        if key in grid_keys:
            raise ConfigError(
                f"search: {key} is also swept in the overrides; a key is either "
                f"searched or a grid point of the objective, not both"
            )
        a, b = _bounds(key, bounds, is_int)
        starts = {P.get(c, key) for c in base_cfgs}
        if len(starts) != 1:
            raise ConfigError(
                f"search: {key} has different values at the grid points "
                f"({', '.join(map(str, sorted(starts)))}); the search needs one start"
            )
        s = starts.pop()
        if not a <= s <= b:
            raise ConfigError(
                f"search: {key}:[{number(a)}, {number(b)}] does not hold the start "
                f"{key}={number(s)} (the config's value); widen the bounds or set "
                f"the start with the override {key}=VALUE"
            )
        keys.append(key)
        lo.append(a)
        hi.append(b)
        integer.append(is_int)
        x0.append(float(s))
    space = Space(
        tuple(keys),
        np.array(lo, dtype=np.float64),
        np.array(hi, dtype=np.float64),
        np.array(integer, dtype=bool),
        np.array(x0, dtype=np.float64),
    )
    _check_corners(space, base_cfgs)
    return space


# ---- internals --------------------------------------------------------------------------


def _mapping(spec) -> dict:
    if isinstance(spec, dict):
        return dict(spec)
    if spec is None:
        raise ConfigError(
            "search: missing; give the keys to search with their bounds, e.g. "
            "search='{controller.prepare.alpha_behind_deg:[20,60]}' (or a YAML file)"
        )
    if not isinstance(spec, (str, Path)):
        raise ConfigError(f"search={spec!r}: must be a mapping key: [low, high], as dict text or a YAML file")
    text = str(spec).strip()
    if text.startswith("{"):
        text = " ".join(text.split())  # Hydra's grammar takes no newlines
        from hydra.core.override_parser.overrides_parser import OverridesParser
        from hydra.errors import HydraException

        try:
            value = OverridesParser.create().parse_overrides([f"search={text}"])[0].value()
        except (HydraException, ValueError) as e:
            first = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
            raise ConfigError(
                f"search={text}: cannot parse it ({first}); the form is {{key:[low,high], key:[low,high]}}"
            ) from None
        if not isinstance(value, dict):
            raise ConfigError(f"search={text}: must be {{key:[low,high], ...}}")
        return value
    path = Path(text).expanduser()
    if not path.is_file():
        raise ConfigError(
            f"search={text}: neither {{key:[low,high], ...}} nor an existing YAML "
            f"file (in a shell, quote it: search='{{key:[low,high], ...}}')"
        )
    import yaml

    try:
        value = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as e:
        first = " ".join(str(e).split())[:160]
        raise ConfigError(f"search={text}: not a readable YAML file ({first})") from None
    if not isinstance(value, dict):
        raise ConfigError(f"search={text}: the file must hold a mapping key: [low, high]")
    return value


def _flat(mapping: dict, prefix: str = "") -> dict:
    """Nested mappings ({controller: {prepare: {alpha_behind_deg: [20, 60]}}}) as dotted keys."""
    out = {}
    for k, v in mapping.items():
        if isinstance(v, dict):
            out.update(_flat(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def _numeric_type(key: str) -> bool:
    """True for an int key, False for a float key; ConfigError for anything else."""
    if key in RUN_KEYS:
        raise ConfigError(f"search: {key} is a setting of the run, not a parameter to search")
    tp, parent, _ = _schema_node(key)
    if tp is None and parent is not None:
        raise ConfigError(f"search: {_unknown_key(key)}")
    if tp is None:
        raise ConfigError(f"search: {key}: unknown key")
    if tp is bool or (isinstance(tp, type) and issubclass(tp, Enum)) or tp not in (int, float):
        what = (
            "a group of keys"
            if hasattr(tp, "__dataclass_fields__")
            else "true/false"
            if tp is bool
            else "a choice of names"
            if isinstance(tp, type) and issubclass(tp, Enum)
            else "not a single number"
        )
        raise ConfigError(
            f"search: {key} is {what}; only numeric keys (a number or a whole number) can be searched"
        )
    return tp is int


def _bounds(key: str, bounds, is_int: bool) -> tuple[float, float]:
    if (
        not isinstance(bounds, (list, tuple))
        or len(bounds) != 2
        or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in bounds)
    ):
        raise ConfigError(f"search: {key}:{bounds!r}: bounds must be two numbers [low, high]")
    a, b = float(bounds[0]), float(bounds[1])
    if not (math.isfinite(a) and math.isfinite(b)):
        raise ConfigError(f"search: {key}:[{bounds[0]}, {bounds[1]}]: bounds must be finite")
    if a > b:
        raise ConfigError(
            f"search: {key}:[{number(a)}, {number(b)}]: bounds reversed; give "
            f"[low, high] = [{number(b)}, {number(a)}]"
        )
    if a == b:
        raise ConfigError(
            f"search: {key}:[{number(a)}, {number(b)}]: an empty interval; fix the key "
            f"with the override {key}={number(a)} instead"
        )
    if is_int and not (a.is_integer() and b.is_integer()):
        raise ConfigError(
            f"search: {key}:[{number(a)}, {number(b)}]: {key} is a whole number; give whole-number bounds"
        )
    return a, b


def _check_corners(space: Space, base_cfgs: list[dict]) -> None:
    """Every corner of the box (or each bound alone, for many keys) must be a config the
    simulator accepts at every grid point."""
    d = space.dim
    if d <= _MAX_CORNER_KEYS:
        corners = [
            np.where(np.array(bits), space.hi, space.lo)
            for bits in itertools.product((False, True), repeat=d)
        ]
    else:
        corners = []
        for j in range(d):
            for bound in (space.lo, space.hi):
                x = space.x0.copy()
                x[j] = bound[j]
                corners.append(x)
    for base in base_cfgs:
        for x in corners:
            try:
                space.configure(base, x)
            except ConfigError as e:
                raise ConfigError(
                    f"{e} (at a corner of the search box {space.box()}); narrow the "
                    f"bounds to values the simulator accepts"
                ) from None


def _set(cfg: dict, path: str, value) -> None:
    node = cfg
    parts = path.split(".")
    for part in parts[:-1]:
        node = node[part]
    node[parts[-1]] = value


def _num(v, is_int):
    return int(round(float(v))) if is_int else float(v)
