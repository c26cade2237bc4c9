"""A run's plan and settings from its arguments, checked: the grid composed (config.expand)
and the run settings settled, with the same one-line ConfigErrors as the command's. Light:
Hydra and NumPy, not Numba, pandas or the engine, so that the sweep refuses a bad command
before it imports those (about 2 s of a 4 s refusal). `api` re-exports all of it."""

from __future__ import annotations

import math
import os
import sys
import time
from pathlib import Path
from typing import Callable

import numpy as np

from .config import ConfigError, Plan, check_run, expand


class Interrupted(KeyboardInterrupt):
    """The run was stopped (Ctrl-C, SIGTERM) after `done` of `total` trials were saved in
    `out` (None: nothing was kept); the same command with the same out resumes it.
    `complete`: it was stopped after its results were all written (nothing to resume)."""

    def __init__(
        self, signum: int, done: int = 0, total: int = 0, out: Path | None = None, complete: bool = False
    ):
        super().__init__(signum)
        self.signum, self.done, self.total, self.out = signum, done, total, out
        self.complete = complete


# ---- argument checks: the same one-line ConfigErrors as the command's ---------------------


def _check_overrides(overrides) -> list[str]:
    if overrides is None:
        return []
    if isinstance(overrides, (str, bytes)):
        shown = overrides if len(overrides) <= 60 else overrides[:57] + "..."
        raise ConfigError(
            f"overrides={shown!r}: must be a list of strings, e.g. "
            f"['prey_mass=3,4.5', 'recruit=on,off'], not one string"
        )
    try:
        items = list(overrides)
    except TypeError:
        raise ConfigError(f"overrides={overrides!r}: must be a list of strings like 'key=value'") from None
    for i, o in enumerate(items):
        if not isinstance(o, str):
            raise ConfigError(
                f"overrides[{i}]={o!r}: must be a string like 'key=value' "
                f"(e.g. 'prey_mass=3'), not a {type(o).__name__}"
            )
    return items


def _whole(name: str, v):
    """An int (numpy integers too) or None; ConfigError for anything else."""
    if v is None:
        return None
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, np.integer)):
        raise ConfigError(f"{name}={v!r}: must be a whole number, not a {type(v).__name__}")
    v = int(v)
    if name == "chunk_steps" and v < 1:
        raise ConfigError(f"chunk_steps={v}: must be a whole number >= 1 (steps between checkpoints)")
    return v


# name -> (accepted types, what the error says, conversion): run()'s other arguments
_ARGS = {
    "quiet": ((bool, np.bool_), "True or False", bool),
    "out": ((str, os.PathLike), "a directory path (str or pathlib.Path)", os.fspath),
    "record": ((str,), "a string", str),
}


def _arg(name: str, v):
    """run()'s argument `name` (None = not given), checked as _ARGS says."""
    if v is None:
        return None
    kinds, words, convert = _ARGS[name]
    if not isinstance(v, kinds):
        raise ConfigError(f"{name}={v!r}: must be {words}")
    return convert(v)


# more grid points than this is a job for -m (a sweeper/launcher), not one batch; composing
# a point costs ~10 ms (config.expand)
MAX_GRID_POINTS = 5000


def plan_of(
    overrides: list[str] | None, multirun: bool = False, progress: Callable[[int, int], None] | None = None
) -> Plan:
    """config.expand, with the grid's size checked first (range(0,10**9) would compose for
    ever) and any exception Hydra raises for a malformed override made a one-line
    ConfigError. `progress(i, n)` after each composed point."""
    overrides = list(overrides or [])
    if not multirun:
        n = grid_size(overrides)
        if n > MAX_GRID_POINTS:
            raise ConfigError(
                f"{' '.join(overrides)[:200]}: a grid of {n} points; one batch takes "
                f"at most {MAX_GRID_POINTS} (split the sweep, or use -m with a launcher)"
            )
    try:
        return expand(overrides, multirun=multirun, progress=progress)
    except ConfigError:
        raise
    except (ValueError, TypeError, KeyError, IndexError, AttributeError, OSError, RecursionError) as e:
        msg = " ".join(str(e).split()) or type(e).__name__
        if isinstance(e, OSError) and e.strerror:
            msg = e.strerror
        shown = " ".join(overrides)
        shown = shown if len(shown) <= 120 else shown[:117] + "..."
        raise ConfigError(f"{shown}: not a valid override ({msg[:200]})") from None


def grid_size(overrides: list[str]) -> int:
    """The number of grid points `overrides` sweep (glob() counted as 1), without composing."""
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from hydra.core.override_parser.types import ChoiceSweep, RangeSweep

    parser = OverridesParser.create()
    sizes: dict[str, int] = {}
    for text in overrides:
        try:
            ov = parser.parse_overrides([text])[0]
            key = ov.get_key_element()
            if not ov.is_sweep_override():
                sizes.pop(key, None)
                continue
            v = ov.value()
            if isinstance(v, RangeSweep):
                step = v.step or 1
                sizes[key] = max(0, math.ceil((v.stop - v.start) / step))
            elif isinstance(v, ChoiceSweep):
                sizes[key] = len(v.list)
        except Exception:  # malformed: config.expand says what is wrong with it
            continue
    return math.prod(sizes.values()) if sizes else 1


def settle(plan: Plan, given: dict, defaults: dict | None = None) -> dict:
    """The run settings: arguments in `given` (None = not given), else the overrides, else
    `defaults`, else conf/. A setting given both as an argument and an override is an error."""
    s = dict(plan.run)
    for k, v in (defaults or {}).items():
        if k not in plan.given:
            s[k] = v
    for k, v in given.items():
        if v is None:
            continue
        if k in plan.given and plan.run[k] != v:
            raise ConfigError(
                f"{k}: given twice, as the override {k}={plan.run[k]} and as {k}={v!r}; give it once"
            )
        s[k] = v
    if isinstance(s["out"], Path):
        s["out"] = str(s["out"])
    check_run(s)
    return s


class ComposeProgress:
    """Progress of composing a big grid's configs, on stderr: a bar on a terminal, else a
    plain line every few seconds; nothing for small grids or when quiet."""

    MIN_POINTS = 100

    def __init__(self, n: int, quiet: bool, file=None):
        self.file = file if file is not None else sys.stderr
        self.n = n
        self.on = not quiet and n >= self.MIN_POINTS
        self.tty = self.on and getattr(self.file, "isatty", lambda: False)()
        self.bar = None
        self._last = time.monotonic()
        if self.tty:
            from tqdm import tqdm

            self.bar = tqdm(
                total=n, file=self.file, desc="composing configs", unit=" points", dynamic_ncols=True
            )

    def __call__(self, i: int, n: int) -> None:
        if self.bar is not None:
            self.bar.update(i - self.bar.n)
        elif self.on and (time.monotonic() - self._last >= 5.0 or i == n):
            self._last = time.monotonic()
            print(f"swarmvec: composing configs: {i}/{n} grid points", file=self.file, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
