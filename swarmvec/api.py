"""The Python API: expand a grid, run all its trials in one engine batch, return the
tables and (given `out`) write the results directory. `python -m swarmvec.sweep` is a
thin layer over `execute`.

    import swarmvec
    trials, traj = swarmvec.run(["prey_mass=3,4.5", "recruit=on,off"], trials=50, seed=0)
"""
from __future__ import annotations

import os
import platform
import shlex
import subprocess
import time
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path

import numpy as np
import pandas as pd
from omegaconf import OmegaConf

from . import __version__, io, tables
from . import batch as B
from . import params as P
from .config import ConfigError, Plan, check_run, expand
from .progress import Progress
from .schema import RUN_KEYS


@dataclass
class Result:
    trials: pd.DataFrame
    trajectories: pd.DataFrame
    robots: pd.DataFrame | None
    out: Path | None
    manifest: dict
    plan: Plan


def run(overrides: list[str] | None = None, trials: int | None = None, seed: int | None = None,
        out: str | Path | None = None, quiet: bool | None = None, record: str | None = None,
        chunk_steps: int = 1000) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Run the grid of `overrides` (Hydra override grammar: `prey_mass=3,4.5` sweeps) and
    return `(trials, trajectories)` DataFrames; write them to `out` when given.

    trials: per grid point (default 50); seed: master seed (default 0); out: results
    directory (default: write nothing); quiet: no progress bar (default True); record:
    "prey" or "robots" (adds robots.parquet; default "prey"). Each may also be given as an
    override (`trials=10`), but not both ways. Raises ConfigError (one line, naming the
    key) for a bad key, type or value, before anything runs.
    """
    plan = expand(overrides)
    settings = settle(plan, {"trials": trials, "seed": seed, "out": out, "quiet": quiet,
                             "record": record}, defaults={"quiet": True})
    res = execute(plan, settings, chunk_steps=chunk_steps)
    return res.trials, res.trajectories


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
            raise ConfigError(f"{k}: given twice, as the override {k}={plan.run[k]} and as "
                              f"{k}={v!r}; give it once")
        s[k] = v
    if isinstance(s["out"], Path):
        s["out"] = str(s["out"])
    check_run(s)
    return s


def execute(plan: Plan, settings: dict, argv: list[str] | None = None,
            chunk_steps: int = 1000, unique_out: bool = False) -> Result:
    """Run every trial of every grid point of `plan` in one batch; write `settings["out"]`
    (with `unique_out`, a base name made unique, see io.prepare_out)."""
    started = datetime.now(timezone.utc)
    t0 = time.perf_counter()
    cfgs = [p.config for p in plan.points]
    _check_memory(cfgs, settings)
    try:
        b = B.make_batch(cfgs, settings["trials"], settings["seed"],
                         record_robots=settings["record"] == "robots")
    except P.ParamError as e:
        raise ConfigError(str(e)) from None
    # the out directory is made only once everything else has been checked
    target = None
    if settings["out"] is not None:
        target = io.prepare_out(settings["out"], unique=unique_out)
        settings = {**settings, "out": str(target.path)}
    for p in plan.points:          # the configs say what actually ran
        p.config.update({k: settings[k] for k in RUN_KEYS})
    try:
        with Progress(len(b.point), b.params.phys, settings["quiet"]) as progress:
            B.run(b, chunk_steps=chunk_steps, progress=progress)
        grids = [{c: (p.grid[c] if c in p.grid else p.config[c]) for c in plan.columns}
                 for p in plan.points]
        frames = tables.frames(b, grids)
        manifest = _manifest(plan, settings, b, argv, started, time.perf_counter() - t0)
        if target is not None:
            io.write_results(target.path, frames, manifest, _config_yaml(plan, settings))
    except BaseException:
        if target is not None:
            target.discard()
        raise
    return Result(frames["trials"], frames["trajectories"], frames.get("robots"),
                  target.path if target else None, manifest, plan)


def _check_memory(cfgs: list[dict], settings: dict) -> None:
    """Refuse a batch whose records and tables cannot fit in memory, before allocating them."""
    n_rec = max(int(c["sim"]["max_steps"] / max(1, round(c["record_every_s"] / c["sim"]["dt_s"])))
                for c in cfgs) + 1
    n_trials = settings["trials"] * len(cfgs)
    # bytes per sample: the engine's records, then their rows in the long tables
    per_sample = (3 * 8 + 2) + 10 * 8
    if settings["record"] == "robots":
        per_sample += max(c["n_robots"] for c in cfgs) * ((3 * 4 + 2) + 9 * 8)
    need = n_trials * n_rec * per_sample
    try:
        have = os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return
    if need > 0.7 * have:
        raise ConfigError(f"trials={settings['trials']}: {n_trials} trials x {n_rec} samples need "
                          f"~{need / 2**30:.1f} GB for records and tables, more than this machine has "
                          f"({have / 2**30:.1f} GB); lower trials or raise record_every_s")


def _versions() -> dict:
    import hydra
    import numba
    import omegaconf
    import pyarrow
    return {"swarmvec": __version__, "python": platform.python_version(), "numpy": np.__version__,
            "numba": numba.__version__, "pandas": pd.__version__, "pyarrow": pyarrow.__version__,
            "hydra-core": hydra.__version__, "omegaconf": omegaconf.__version__}


def git_commit() -> dict | None:
    """The commit of the swarmvec source tree, if it is a git checkout."""
    root = Path(__file__).resolve().parent.parent
    if not (root / ".git").exists():
        return None
    try:
        sha = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True,
                             text=True, timeout=10, check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(root), "status", "--porcelain",
                                "--untracked-files=no"], capture_output=True, text=True,
                               timeout=10, check=True).stdout.strip() != ""
    except (OSError, subprocess.SubprocessError):
        return None
    return {"commit": sha, "dirty": dirty}


def _manifest(plan: Plan, settings: dict, b: B.Batch, argv, started, wall_s: float) -> dict:
    import numba
    seeds = [int(s) for s in b.seeds[b.point == 0]] if len(plan.points) else []
    return {
        "format": io.FORMAT,
        "versions": _versions(),
        "git": git_commit(),
        "command": argv,
        "overrides": plan.overrides,
        "rerun": rerun_command(plan, settings),
        "grid_keys": plan.grid_keys,
        "grid_columns": plan.columns,
        "n_points": len(plan.points),
        "trials_per_point": settings["trials"],
        "n_trials": int(len(b.point)),
        "master_seed": settings["seed"],
        "out": str(Path(settings["out"]).resolve()) if settings["out"] is not None else None,
        "record": settings["record"],
        # trial k has the same seed at every grid point (common random numbers, rng.py)
        "points": [{"point": p.index, "overrides": p.overrides, "grid": p.grid, "seeds": seeds,
                    "config": p.config} for p in plan.points],
        "started_utc": started.isoformat(timespec="seconds"),
        "wall_time_s": round(wall_s, 3),
        "sim_steps_total": int(b.state.step.sum()),
        "numba_threads": numba.get_num_threads(),
        "platform": f"{platform.system()} {platform.machine()}",
        "files": {name: f"{name}.parquet" for name in io.TABLES
                  if name != "robots" or settings["record"] == "robots"},
    }


def _config_yaml(plan: Plan, settings: dict) -> str:
    head = [f"# swarmvec {__version__}: the resolved config of this run"]
    if plan.grid_keys:
        head += [f"# grid: {len(plan.points)} points over {', '.join(plan.grid_keys)}; the keys of "
                 f"the grid hold point 0's values here,",
                 "# every point's full config is in manifest.json"]
    head.append("# re-run: " + rerun_command(plan, settings))
    return "\n".join(head) + "\n" + OmegaConf.to_yaml(OmegaConf.create(plan.points[0].config))


def rerun_command(plan: Plan, settings: dict) -> str:
    """A command line that repeats this run (into a new directory)."""
    items = [o for o in plan.overrides if o.partition("=")[0].lstrip("+~") not in RUN_KEYS]
    items += [f"trials={settings['trials']}", f"seed={settings['seed']}"]
    if settings["record"] != "prey":
        items.append(f"record={settings['record']}")
    return "python -m swarmvec.sweep " + " ".join(shlex.quote(o) for o in items)
