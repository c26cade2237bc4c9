"""What a finished run says about itself: manifest.json (every grid point's overrides,
config and seeds; the versions, git commit, fingerprint and wall time; how many trials this
run computed and how many it found already done) and config.yaml (the resolved config and
a command line that repeats the run)."""

from __future__ import annotations

import math
import platform
import re
import shlex
from pathlib import Path

import numpy as np
import pandas as pd
from omegaconf import OmegaConf

from . import __version__, io
from .about import git_commit
from .config import Plan
from .interrupts import held
from .params import get
from .rng import derive_trial_seed
from .schema import RUN_KEYS


def versions() -> dict:
    import hydra
    import numba
    import omegaconf
    import pyarrow

    return {
        "swarmvec": __version__,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "numba": numba.__version__,
        "pandas": pd.__version__,
        "pyarrow": pyarrow.__version__,
        "hydra-core": hydra.__version__,
        "omegaconf": omegaconf.__version__,
    }


def manifest(
    plan: Plan,
    settings: dict,
    frames: dict,
    argv,
    started,
    wall_s: float,
    resumed: int,
    fingerprint: dict | None = None,
    rejected: list[str] | None = None,
) -> dict:
    import numba

    from . import fingerprint as F

    seeds = (
        [int(derive_trial_seed(settings["seed"], k)) for k in range(settings["trials"])]
        if len(plan.points)
        else []
    )
    n = int(len(frames["trials"]))
    return {
        "format": io.FORMAT,
        "versions": versions(),
        "git": git_commit(),
        "command": argv,
        "overrides": plan.overrides,
        "rerun": rerun_command(plan, settings),
        "grid_keys": plan.grid_keys,
        "grid_columns": plan.columns,
        "n_points": len(plan.points),
        "trials_per_point": settings["trials"],
        "n_trials": n,
        "master_seed": settings["seed"],
        "out": str(Path(settings["out"]).resolve()) if settings["out"] is not None else None,
        "record": settings["record"],
        # trial k has the same seed at every grid point (common random numbers, rng.py);
        # config_id: the point's identity across runs (config_id(); swarmvec.merge)
        "points": [
            {
                "point": p.index,
                "overrides": p.overrides,
                "grid": p.grid,
                "seeds": seeds,
                "config_id": F.config_id(p.config),
                "config": p.config,
                # what sets it apart from the thesis set-up (analysis.summary's reference)
                "differs_from_default": differs_from_default(p.config, plan.default),
            }
            for p in plan.points
        ],
        "started_utc": started.isoformat(timespec="seconds"),
        "wall_time_s": round(wall_s, 3),
        # this process's share, and the trials an interrupted run of the same config had
        # already finished in `out`
        "computed_trials": n - resumed,
        "resumed_trials": resumed,
        # chunks of that run whose parts were unusable (and were computed again), and why
        "rejected_parts": list(rejected or []),
        "fingerprint": F.digest(fingerprint) if fingerprint is not None else None,
        "engine_source": (fingerprint or {}).get("code", {}).get("engine_source"),
        # what made the numbers (fingerprint.code): a resume refuses any difference; swarmvec.merge
        # refuses other engine code (engine_source) and pools runs of other machines or library
        # versions (each trial a sample all the same; each run's manifest is kept beside)
        "code": (fingerprint or {}).get("code"),
        "sim_steps_total": int(frames["trials"]["steps"].sum()),
        "numba_threads": numba.get_num_threads(),
        "platform": f"{platform.system()} {platform.machine()}",
        "files": {
            name: f"{name}.parquet"
            for name in io.TABLES
            if name != "robots" or settings["record"] == "robots"
        },
    }


def differs_from_default(config: dict, default: dict | None, prefix: str = "") -> list[str] | None:
    """The dotted keys whose value in `config` is not the one in `default` (the config of no
    overrides), run settings (RUN_KEYS) left out; a strategy (its whole file) is one key.
    None when there is no default to compare with."""
    if default is None:
        return None
    keys = []
    for k in dict.fromkeys([*config, *default]):
        name = prefix + str(k)
        if not prefix and k in RUN_KEYS:
            continue
        a, b = config.get(k), default.get(k)
        if isinstance(a, dict) and isinstance(b, dict) and name != "strategy":
            keys += differs_from_default(a, b, name + ".")
        elif k not in config or k not in default or a != b:
            keys.append(name)
    return keys


def config_yaml(plan: Plan, settings: dict) -> str:
    head = [f"# swarmvec {__version__}: the resolved config of this run"]
    if plan.grid_keys:
        head += [
            f"# grid: {len(plan.points)} points over {', '.join(plan.grid_keys)}; the keys of "
            f"the grid hold point 0's values here,",
            "# every point's full config is in manifest.json",
        ]
    head.append("# re-run: " + rerun_command(plan, settings))
    with held():  # OmegaConf cut half-way by a signal raises its own error (interrupts.py)
        text = OmegaConf.to_yaml(OmegaConf.create(plan.points[0].config))
    return "\n".join(head) + "\n" + text


def rerun_command(plan: Plan, settings: dict) -> str:
    """A command line that repeats this run (into a new directory; with out= the run's own
    directory added, it resumes the run there if it was interrupted). An override holding
    an interpolation (`${oc.env:MASS}`, `${sim.dt_s}`) is written with the values it
    resolved to, so the line repeats this run, not whatever the environment says next time.

    A grid key given one value - an -m job's point (Hydra hands each job its own values of
    the sweep's keys) - is written as a sweep over that one value, KEY=choice(V): a plain
    KEY=V is a run without that grid key, whose fingerprint the job's directory refuses as
    another config's, and whose tables lack the job's grid column. choice(V) is Hydra's own
    grammar, needs no -m (whose out= is a sweep's, not a job's directory) and no
    environment (SWARMVEC_MULTIRUN_GRID is read only by -m's jobs)."""
    items = [f for d in plan.config_dirs for f in ("--config-dir", d)]
    last = {o.partition("=")[0].lstrip("+~"): i for i, o in enumerate(plan.overrides)}
    for i, o in enumerate(plan.overrides):
        key = o.partition("=")[0].lstrip("+~")
        if key in RUN_KEYS:
            continue
        item = _resolved(plan, o) if "${" in o else o
        if key in plan.grid_keys and last[key] == i:
            item = _one_value_sweep(item)
        items.append(item)
    items += [f"trials={settings['trials']}", f"seed={settings['seed']}"]
    if settings["record"] != "prey":
        items.append(f"record={settings['record']}")
    return "python -m swarmvec.sweep " + " ".join(shlex.quote(o) for o in items)


def _one_value_sweep(override: str) -> str:
    """`key=v` as `key=choice(v)`; a sweep (a plain run's grid key) as it is."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    from .config import _parse  # it composed, so it parses

    if _parse(OverridesParser.create(), override).is_sweep_override():
        return override
    head, _, value = override.partition("=")
    return f"{head}=choice({value or repr('')})"


def _resolved(plan: Plan, override: str) -> str:
    head, _, _ = override.partition("=")
    key = head.lstrip("+~").split("@")[0]
    if head.startswith("~") or not plan.points:
        return override
    points = plan.points if key in plan.grid_keys else plan.points[:1]
    try:
        values = [get(p.config, key) for p in points]
    except (KeyError, TypeError):
        return override
    # a config group's choice: its option's name, not the config it selected
    values = [p.grid.get(key, v) if isinstance(v, dict) else v for p, v in zip(points, values)]
    if key not in plan.grid_keys and any(get(p.config, key) != values[0] for p in plan.points):
        # an interpolation of a swept key (`${prey_mass}`): it repeats as written
        return override
    seen = []
    for v in values:
        if v not in seen:
            seen.append(v)
    return f"{head}=" + ",".join(_literal(v) for v in seen)


_PLAIN = re.compile(r"[A-Za-z0-9_.\-/]+")


def _literal(v) -> str:
    """`v` in Hydra's override grammar."""
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v == math.inf else "-inf" if v == -math.inf else repr(v))
    if isinstance(v, int):
        return str(v)
    if isinstance(v, (list, tuple)):
        return "[" + ",".join(_literal(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ",".join(f"{k}:{_literal(x)}" for k, x in v.items()) + "}"
    s = str(v)
    if _PLAIN.fullmatch(s) and s.lower() not in ("null", "true", "false", "nan", "inf", "-inf"):
        return s
    return "'" + s.replace("\\", "\\\\").replace("'", "\\'") + "'"
