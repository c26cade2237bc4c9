"""Merge finished runs of one study into one dataset.

    python -m swarmvec.merge OUT [OUT ...] --into DIR [--grid KEY ...]
    swarmvec.merge.merge(["results/a", "results/b"], "results/ab")

An OUT is a finished run's directory (one process or sharded, or an earlier merge), or a
directory whose subdirectories are runs: an -m sweep's directory (`multirun/DAY/TIME`, or
the out=DIR of `-m ... out=DIR`), taken in the order of their job numbers.

What a grid point is across runs. Inside one run a point is its index; across runs it is
what the tables show of it - the values of the merged grid columns (the always-present
prey_mass, recruit and n_robots, then every run's swept keys, then any --grid KEY) - and
its config: `config_id` hashes a point's whole config without the run settings (trials,
seed, record, where it ran). Points of different runs with the same grid values and the
same config_id are one point of the merged dataset: their trials are pooled (they ran
under different master seeds). The merge refuses, in one line naming the runs and the
first config key that differs:
  * two points with the same grid values but different configs (a key that is not a grid
    column differs: the summary would pool two experiments in one row; add it with --grid);
  * the same point under the same master seed twice (its trials would count twice);
  * runs made by other engine code (fingerprint's engine_source: other numbers, never mixed);
  * an incomplete run (no manifest.json);
  * a DIR that is an OUT, lies inside one or holds one (DIR inside an -m sweep's directory
    would be read by a later merge of it as one more run: its trials twice).

DIR gets the dataset layout of a sharded run (`<table>/point=P/run<R>.parquet`, the merged
grid columns typed alike in every file), a `master_seed` column after `seed` (trials are
told apart by point, master seed and trial), each run's manifest.json and config.yaml under
`runs/<R>/`, and a manifest.json (written last) whose points list every merged point with
its config_id, grid values, master seeds and sources. A merge stopped midway is finished by
the same command. analysis.summary of the result has one row per merged point, pooled over
the master seeds, with the spread between seeds beside it (docs/outputs.md).
"""

from __future__ import annotations

import json
import platform
import sys
import time
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.compute as pc

from . import __version__, cli, io
from . import fingerprint as F
from .columns import MASTER_SEED
from .errors import ConfigError, OutInUse, OutputError, ResultsError, command_name, error_line, shown

PROG = "python -m swarmvec.merge"
ALWAYS = ("prey_mass", "recruit", "n_robots")  # config.ALWAYS_COLUMNS, without Hydra
RUNS_DIR = "runs"
EXIT_USAGE, EXIT_IO, EXIT_BUSY = 2, 74, 75


@dataclass
class Source:
    """One input run."""

    index: int
    path: Path
    manifest: dict
    tables: list[str]

    @property
    def name(self) -> str:
        return f"run{self.index:03d}"

    def seeds_of(self, q: dict) -> list[int]:
        """The master seeds its point `q` ran under."""
        if q.get("master_seeds"):
            return [int(s) for s in q["master_seeds"]]
        return [int(self.manifest["master_seed"])]


@dataclass
class MergedPoint:
    index: int
    config_id: str
    grid: dict
    config: dict
    overrides: list
    sources: list = field(default_factory=list)  # (source index, its point index)
    seeds: dict = field(default_factory=dict)  # master seed -> source index


def find_runs(paths: list[str | Path]) -> list[Path]:
    """The run directories the arguments name (see the module docstring)."""
    found: list[Path] = []
    for p in map(Path, paths):
        if (p / io.MANIFEST).is_file():
            found.append(p)
        elif (p / io.RUN_STATE).is_file():
            io.check_complete(p)  # raises, naming how many trials are done
        elif p.is_dir():
            subs = [
                d
                for d in p.iterdir()
                if d.is_dir()
                and not d.name.startswith(".")
                and ((d / io.MANIFEST).is_file() or (d / io.RUN_STATE).is_file())
            ]
            if not subs:
                raise ResultsError(f"{p}: neither a finished run (no manifest.json) nor a directory of runs")
            subs.sort(key=lambda d: (0, int(d.name), "") if d.name.isdigit() else (1, 0, d.name))
            found += find_runs(subs)
        else:
            io.check_dir(p)  # not a directory: raises, naming what it is (missing, or a file)
    seen: dict = {}
    for p in found:
        r = p.resolve()
        if r in seen:
            raise ResultsError(f"{p}: given twice (also as {seen[r]}); its trials would count twice")
        seen[r] = p
    if not found:
        raise ResultsError("no runs to merge")
    return found


def check_into(paths: list[str | Path], into: str | Path) -> None:
    """ConfigError if `into` is one of the runs `paths` name, lies inside one or holds one:
    a dataset inside DIR would be read by a later merge of DIR as one of its runs, its
    trials counted twice; one holding DIR could not be claimed without DIR among it."""
    target = Path(into).expanduser().resolve()
    for p in map(Path, paths):
        r = p.expanduser().resolve()
        if r == target:
            why = f"is {p}, one of the runs to merge"
        elif target.is_relative_to(r) and not (r / io.MANIFEST).is_file():
            # inside a run itself: the claim refuses it as any out inside a run (outdir); inside
            # a directory of runs (an -m sweep's), nothing else would
            why = f"lies inside {p}, one of the runs to merge (a later merge of {p} would count it twice)"
        elif r.is_relative_to(target):
            why = f"holds {p}, one of the runs to merge"
        else:
            continue
        raise ConfigError(f"--into {shown(into)}: {why}; give a new directory outside the runs")


def _load(index: int, path: Path) -> Source:
    m = io.read_json(path / io.MANIFEST)
    tables = [t for t in io.TABLES if io.has_table(path, t)]
    if "trials" not in tables or "trajectories" not in tables:
        raise ResultsError(f"{path}: a manifest but not the trials and trajectories tables")
    if m.get("master_seed") is None and not all(q.get("master_seeds") for q in m["points"]):
        raise ResultsError(f"{path}: its manifest names no master seed")
    return Source(index, path, m, tables)


def _engine(m: dict) -> str | None:
    return (m.get("code") or {}).get("engine_source") or m.get("engine_source")


def _get(cfg: dict, key: str):
    node = cfg
    for part in key.split("."):
        if not isinstance(node, dict) or part not in node:
            raise KeyError(key)
        node = node[part]
    return node


def _grid_value(src: Source, q: dict, key: str):
    """The value of grid column `key` at point `q` of `src` (a config group's option name
    for a group)."""
    if key in (q.get("grid") or {}):
        return q["grid"][key]
    try:
        v = _get(q["config"], key)
    except KeyError:
        raise ResultsError(f"{src.path}: its configs have no key {key}") from None
    if isinstance(v, dict):  # a config group: the option it chose
        for o in reversed(q.get("overrides") or []):
            k, _, val = o.partition("=")
            if k.lstrip("+~") == key:
                return val
        return _default_option(key)
    return str(v) if isinstance(v, list) else v


def _default_option(group: str) -> str:
    """The option conf/config.yaml's defaults list chooses for a config group."""
    from omegaconf import OmegaConf

    from .config import conf_dir
    from .interrupts import held

    with held():
        defaults = OmegaConf.to_container(OmegaConf.load(conf_dir() / "config.yaml")).get("defaults", [])
    for item in defaults:
        if isinstance(item, dict):
            for k, v in item.items():
                if k == group:
                    return str(v)
    raise ResultsError(f"--grid {group}: not a key with a value (a group without a default)")


def plan_merge(sources: list[Source], grid_keys: list[str]) -> tuple[list[str], list[MergedPoint]]:
    """The merged grid columns and points; ResultsError for runs that cannot be merged."""
    base = sources[0]
    for s in sources[1:]:
        if _engine(s.manifest) != _engine(base.manifest):
            raise ResultsError(
                f"{s.path} and {base.path}: made by different engine code "
                f"(engine_source {_engine(s.manifest)} vs {_engine(base.manifest)}): "
                f"trials of two versions are never merged; re-run one of them"
            )
    cols: list[str] = list(ALWAYS)
    for s in sources:
        for c in s.manifest.get("grid_columns") or []:
            if c not in cols:
                cols.append(c)
    for c in grid_keys:
        if c not in cols:
            cols.append(c)
    points: dict[str, MergedPoint] = {}
    for s in sources:
        for q in s.manifest["points"]:
            cid = q.get("config_id") or F.config_id(q["config"])
            grid = {c: _grid_value(s, q, c) for c in cols}
            key = json.dumps([grid[c] for c in cols], default=str)
            mp = points.get(key)
            if mp is None:
                mp = points[key] = MergedPoint(len(points), cid, grid, q["config"], q.get("overrides") or [])
            elif mp.config_id != cid:
                raise ResultsError(_collision(sources, mp, s, q, cols))
            for seed in s.seeds_of(q):
                if seed in mp.seeds:
                    other = sources[mp.seeds[seed]]
                    raise ResultsError(
                        f"{s.path} and {other.path}: both ran {_where(grid)} with "
                        f"master seed {seed}: its trials would count twice; merge "
                        f"one of them"
                    )
                mp.seeds[seed] = s.index
            mp.sources.append((s.index, int(q["point"])))
    return cols, list(points.values())


def _where(grid: dict) -> str:
    return ", ".join(f"{k}={v}" for k, v in grid.items())


def _collision(sources, mp: MergedPoint, s: Source, q: dict, cols: list[str]) -> str:
    from .checkpoint import first_difference
    from .columns import RUN_KEYS

    a = {k: v for k, v in q["config"].items() if k not in RUN_KEYS}
    b = {k: v for k, v in mp.config.items() if k not in RUN_KEYS}
    other = sources[mp.sources[0][0]]
    key = first_difference(a, b).split(" (", 1)[0]

    def value(cfg):
        try:
            return json.dumps(_get(cfg, key), default=str)[:40]
        except KeyError:
            return "absent"

    return (
        f"{s.path} (point {q['point']}) and {other.path} (point {mp.sources[0][1]}) are both "
        f"{_where(mp.grid)} but their configs differ in {key} ({value(a)} in the first, "
        f"{value(b)} in the second): they are different experiments; add --grid {key} to "
        f"tell them apart, or merge only runs of one study"
    )


def _grid_schema(cols: list[str], points: list[MergedPoint]) -> pa.Schema:
    frame = pd.DataFrame([p.grid for p in points], columns=cols)
    return pa.Schema.from_pandas(frame, preserve_index=False)


def _read(src: Source, table: str) -> pa.Table:
    if io.is_dataset(src.path):
        return io.read_dataset(src.path, table)
    return io._read_arrow(io.table_path(src.path, table), table)


def _reshape(
    at: pa.Table, table: str, src: Source, mp: MergedPoint, cols: list[str], schema: pa.Schema
) -> pa.Table:
    """One source point's rows as the merged dataset holds them: its grid columns replaced
    by the merged ones (typed alike), the master seed after the ids, the point dropped (the
    path holds it)."""
    n = at.num_rows
    own = set(src.manifest.get("grid_columns") or []) | set(ALWAYS)
    rest = [c for c in at.column_names if c not in own and c not in ("point", MASTER_SEED)]
    ids = [c for c in ("trial", "seed") if c in rest]
    rest = [c for c in rest if c not in ids]
    seed = (
        at.column(MASTER_SEED)
        if MASTER_SEED in at.column_names
        else pa.array(np.full(n, int(src.manifest["master_seed"]), np.int64))
    )
    arrays = [at.column(c) for c in ids] + [seed]
    names = ids + [MASTER_SEED]
    if table != "robots":
        for f in schema:
            arrays.append(pa.array([mp.grid[f.name]] * n, type=f.type))
            names.append(f.name)
    arrays += [at.column(c) for c in rest]
    names += rest
    return pa.Table.from_arrays(arrays, names=names)


def merge(
    paths: list[str | Path], into: str | Path, grid: list[str] | None = None, argv: list[str] | None = None
) -> dict:
    """Merge the runs `paths` name into the directory `into` (see the module docstring);
    returns the merged manifest. ResultsError (one line) for runs that cannot be merged,
    ConfigError for an `into` that cannot be used, OutInUse, OutputError."""
    from . import checkpoint, outdir
    from .columns import RUN_KEYS

    for c in grid or []:
        if c in RUN_KEYS:  # how a run ran, not what it computed: config_id leaves them out
            raise ConfigError(
                f"--grid {c}: a run setting ({', '.join(RUN_KEYS)}), not a config key that "
                f"tells points apart; each trial's seed and master_seed are columns already"
            )
    t0 = time.perf_counter()
    started = datetime.now(timezone.utc)
    check_into(paths, into)
    sources = [_load(i, p) for i, p in enumerate(find_runs(paths))]
    cols, points = plan_merge(sources, list(grid or []))
    schema = _grid_schema(cols, points)
    names = [t for t in ("robots", "trajectories", "trials") if all(t in s.tables for s in sources)]
    fp = {
        "merge": [
            {
                "path": str(s.path.resolve()),
                "fingerprint": s.manifest.get("fingerprint"),
                "n_trials": s.manifest.get("n_trials"),
            }
            for s in sources
        ],
        "grid": cols,
    }
    target = outdir.claim(into, label="--into ")
    try:
        if target.partial:
            checkpoint.check_layout(target, "merge", shown(into))
            prev = io.read_json(target.path / io.RUN_STATE).get("fingerprint_full")
            if prev != json.loads(json.dumps(fp, default=str)):
                raise ConfigError(
                    f"--into {shown(into)}: holds an interrupted merge of other runs; give a new directory"
                )
            tag = {"run_id": io.read_json(target.path / io.RUN_STATE)["run_id"], "fingerprint": F.digest(fp)}
        else:
            tag = checkpoint.start(
                target, fp, sum(s.manifest["n_trials"] for s in sources), started, layout="merge"
            )
        where = {(si, q): mp for mp in points for si, q in mp.sources}
        n_rows = 0
        for s in sources:
            for t in names:
                at = _read(s, t)
                point_col = at.column("point")
                for q in sorted({q for si, q in where if si == s.index}):
                    rows = at.filter(pc.equal(point_col, q))
                    mp = where[(s.index, q)]
                    io.write_shard(
                        target.path,
                        t,
                        mp.index,
                        s.name,
                        _reshape(rows, t, s, mp, cols, schema),
                        tag,
                        wrote=target.wrote,
                    )
                    if t == "trials":
                        n_rows += rows.num_rows
            keep = target.path / RUNS_DIR / s.name
            for d in (keep.parent, keep):
                if io.mkdir(d):
                    target.wrote(d)
            for f in (io.MANIFEST, io.CONFIG):
                if (s.path / f).is_file():
                    target.wrote(keep / f)
                    io.write_text((s.path / f).read_text(encoding="utf-8"), keep / f)
        man = _manifest(sources, cols, points, names, n_rows, argv, started, time.perf_counter() - t0, fp)
        io.write_json(man, target.path / io.MANIFEST)
        io.unlink(target.path / io.RUN_STATE)
        io.fsync_dir(target.path)
    except BaseException:
        if not (target.path / io.MANIFEST).exists() and not target.partial:
            target.discard()
        raise
    finally:
        target.release()
    return man


def _differs(sources, mp) -> list[str] | None:
    """A merged point's differs_from_default: every source's keys (their defaults may differ
    if conf/ changed between them), or None if a source's manifest does not say."""
    keys: list[str] = []
    for si, q in mp.sources:
        own = sources[si].manifest["points"][q].get("differs_from_default")
        if own is None:
            return None
        keys += [k for k in own if k not in keys]
    return keys


def _manifest(sources, cols, points, names, n_rows, argv, started, wall, fp) -> dict:
    seeds = sorted({s for mp in points for s in mp.seeds})
    per_point = {}
    for mp in points:
        counts = {}
        for si, q in mp.sources:
            src = sources[si]
            qq = src.manifest["points"][q]
            # a merged source's trials_per_point is the most of its runs: each seed's own count
            own = qq.get("trials_per_seed") or {}
            for s in src.seeds_of(qq):
                counts[str(s)] = int(own.get(str(s), src.manifest["trials_per_point"]))
        per_point[mp.index] = counts
    base = sources[0].manifest
    return {
        "format": io.FORMAT,
        "kind": "merged",
        "layout": "dataset",
        "versions": {
            "swarmvec": __version__,
            "python": platform.python_version(),
            "numpy": np.__version__,
            "pandas": pd.__version__,
            "pyarrow": pa.__version__,
        },
        "command": argv,
        "grid_columns": cols,
        "grid_keys": [c for c in cols if c not in ALWAYS],
        "n_points": len(points),
        "trials_per_point": max(int(s.manifest["trials_per_point"]) for s in sources),
        "n_trials": n_rows,
        "master_seed": seeds[0] if len(seeds) == 1 else None,
        "master_seeds": seeds,
        "record": "robots" if "robots" in names else "prey",
        "points": [
            {
                "point": mp.index,
                "config_id": mp.config_id,
                "grid": mp.grid,
                "overrides": mp.overrides,
                "config": mp.config,
                "differs_from_default": _differs(sources, mp),
                "master_seeds": sorted(mp.seeds),
                "trials_per_seed": per_point[mp.index],
                "sources": [{"run": sources[si].name, "point": q} for si, q in mp.sources],
            }
            for mp in points
        ],
        "runs": [
            {
                "run": s.name,
                "path": str(s.path.resolve()),
                "manifest": f"{RUNS_DIR}/{s.name}/{io.MANIFEST}",
                "n_trials": s.manifest.get("n_trials"),
                "master_seed": s.manifest.get("master_seed"),
                "fingerprint": s.manifest.get("fingerprint"),
                "code": s.manifest.get("code"),
            }
            for s in sources
        ],
        "engine_source": _engine(base),
        "code": base.get("code"),
        "fingerprint": F.digest(fp),
        "started_utc": started.isoformat(timespec="seconds"),
        "wall_time_s": round(wall, 3),
        "computed_trials": 0,
        "resumed_trials": 0,
        "rejected_parts": [],
        "files": {t: f"{t}/" for t in names},
        "rerun": None,
    }


def main(argv: list[str] | None = None) -> int:
    ap = cli.Parser(
        prog=PROG,
        description="Merge finished runs of one study (-m jobs, runs under other "
        "master seeds, sharded runs) into one dataset with one row per grid point in the summary.",
    )
    ap.add_argument(
        "runs", nargs="+", metavar="OUT", help="a finished run, or a directory of runs (an -m sweep's)"
    )
    ap.add_argument(
        "--into",
        required=True,
        type=cli.path,
        metavar="DIR",
        help="a new directory for the dataset, outside the runs",
    )
    ap.add_argument(
        "--grid",
        action="append",
        default=[],
        metavar="KEY",
        help="also a grid column (a config key whose value tells points apart)",
    )
    args_in = list(sys.argv[1:] if argv is None else argv)
    try:
        args = ap.parse_args(args_in)
    except SystemExit as e:
        return int(e.code or 0)
    try:
        man = merge(args.runs, args.into, args.grid, argv=[PROG, *args_in])
    except KeyboardInterrupt:
        return _interrupted(Path(args.into))
    except (ResultsError, ConfigError) as e:
        return _fail(str(e))
    except OutInUse as e:
        return _fail(str(e), EXIT_BUSY)
    except (OutputError, OSError) as e:
        return _fail(
            f"{args.into}: {e.strerror or e}; nothing merged is kept - fix it and run the same command"
            if isinstance(e, OSError) and not isinstance(e, OutputError)
            else str(e),
            EXIT_IO,
        )
    try:
        from . import analysis

        trials, _ = analysis.load(args.into)
        print(analysis.format_summary(analysis.summary(trials, manifest=man), analysis.no_recruitment(man)))
    except KeyboardInterrupt:
        return _interrupted(Path(args.into))
    print(
        f"\n{analysis.counted(len(man['runs']), 'run')}, {analysis.counted(man['n_points'], 'grid point')}, "
        f"{analysis.counted(man['n_trials'], 'trial')}, "
        f"master seeds {', '.join(map(str, man['master_seeds']))}; merged into {args.into}"
    )
    return 0


def _interrupted(into: Path) -> int:
    """Ctrl-C: one line saying what `into` holds now, exit 130."""
    if (into / io.MANIFEST).is_file() and not (into / io.RUN_STATE).exists():
        left = f"the merge is complete in {into}"
    elif (into / io.RUN_STATE).exists():
        left = f"the merge is unfinished in {into}: run the same command to finish it"
    else:
        left = "nothing written"
    print(f"{command_name(PROG)}: interrupted; {left}", file=sys.stderr)
    return 130


def _fail(msg: str, code: int = EXIT_USAGE) -> int:
    print(error_line(PROG, " ".join(msg.split())), file=sys.stderr)
    return code


if __name__ == "__main__":
    sys.exit(main())
