"""The one place that writes results, and reads them back.

Every file is written atomically: to a hidden temp name in its final directory, then
`os.replace`, so a reader (or an interrupted run) never sees half a file. Each Parquet
file carries a `swarmvec` key in its schema metadata, so `read_table` can tell a results
table from a foreign or corrupt file.

Layout of a results directory:
    trials.parquet, trajectories.parquet, [robots.parquet], config.yaml, manifest.json
manifest.json is written last: its presence marks a complete run.

Chunked writers (interrupt/resume) append `write_part(out, table, k)` files under
`<table>.parts/` as trials complete and call `merge_parts` at the end; `read_table` reads
the merged file, or the parts while no merged file exists yet. A run in progress keeps
`run.json` (its fingerprint: what must match to resume it) beside the parts. Chunk k of
a run writes its trajectories/robots parts first and its trials part last, so a trial is
finished iff it is in a trials part (`finished_trials`); parts of other tables without
their trials part (a run killed between the two writes) are dropped on resume.
"""
from __future__ import annotations

import json
import os
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq

from . import __version__
from .errors import ConfigError, ResultsError

FORMAT = "swarmvec-results/1"
TABLES = ("trials", "trajectories", "robots")
MANIFEST = "manifest.json"
CONFIG = "config.yaml"
RUN_STATE = "run.json"          # a partial run (chunks written, not yet merged)
_META_KEY = b"swarmvec"


@dataclass
class Target:
    """An output directory made ready for a run; `discard()` undoes what prepare made."""
    path: Path
    created: list[Path]
    partial: bool = False       # `path` holds a partial run (run.json): resume it

    def discard(self) -> None:
        # only directories this run created, deepest first; an existing directory is left alone
        for d in reversed(self.created):
            shutil.rmtree(d, ignore_errors=True)


def table_path(out: Path | str, table: str) -> Path:
    return Path(out) / f"{table}.parquet"


def prepare_out(out: Path | str, unique: bool = False) -> Target:
    """`_prepare_out`; an OSError on the way (name too long, permissions, a loop of
    symlinks) is a ConfigError naming `out` too."""
    try:
        return _prepare_out(out, unique)
    except OSError as e:
        raise ConfigError(f"out={out}: cannot use it ({e.strerror or e}); give a writable "
                          f"directory path") from None


def _prepare_out(out: Path | str, unique: bool = False) -> Target:
    """Create `out` (and missing parents), check it is writable and holds no results yet.
    With `unique`, `out` is a base name: the first of out, out-2, out-3, ... that this call
    creates itself is used (safe against concurrent runs). Raises ConfigError naming `out`
    otherwise, leaving nothing behind."""
    path = Path(out).expanduser()
    if path.exists() and not path.is_dir() and not unique:
        raise ConfigError(f"out={out}: exists and is not a directory; give a directory path")
    if not unique and path.is_dir():
        # run.json without manifest.json: interrupted (maybe while merging): resume it
        if (path / RUN_STATE).is_file() and not (path / MANIFEST).exists():
            return Target(path, [], partial=True)
        if any((path / n).exists() for n in (MANIFEST, "trials.parquet")):
            raise ConfigError(f"out={out}: already holds results; give a new directory")
        try:
            foreign = [n for n in os.listdir(path) if not n.startswith(".")]
        except OSError as e:
            raise ConfigError(f"out={out}: cannot read it ({e.strerror or e}); give a writable "
                              f"directory") from None
        if foreign:
            # never write results among someone else's files (out=/etc, out=~)
            raise ConfigError(f"out={out}: exists and holds other files; give a new or empty "
                              f"directory (or the out of an interrupted run, to resume it)")
    for d in path.parents:
        if d.exists() and not d.is_dir():
            raise ConfigError(f"out={out}: cannot write there ({d} is a file); give a directory path")
    created = [d for d in reversed(path.parents) if not d.exists()]
    target = Target(path, created)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        k = 1
        while True:
            try:
                path.mkdir()
                created.append(path)
                break
            except FileExistsError:
                if not unique:
                    break           # an existing directory without results: use it
                k += 1
                path = target.path = path.with_name(f"{Path(out).name}-{k}")
        with tempfile.TemporaryFile(dir=path):
            pass
    except OSError as e:
        target.discard()
        raise ConfigError(f"out={out}: cannot write there ({e.strerror or e}); give a writable "
                          f"directory") from None
    return target


def _atomic(path: Path, write) -> None:
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        write(tmp)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_table(df: pd.DataFrame, path: Path | str, table: str) -> None:
    """One DataFrame as Parquet, atomically, tagged with swarmvec metadata."""
    _write_arrow(pa.Table.from_pandas(df, preserve_index=False), Path(path), table)


def _write_arrow(at: pa.Table, path: Path, table: str) -> None:
    tag = json.dumps({"format": FORMAT, "table": table, "swarmvec": __version__}).encode()
    at = at.replace_schema_metadata({**(at.schema.metadata or {}), _META_KEY: tag})
    _atomic(path, lambda tmp: pq.write_table(at, tmp))


def write_text(text: str, path: Path | str) -> None:
    _atomic(Path(path), lambda tmp: Path(tmp).write_text(text, encoding="utf-8"))


def write_json(obj, path: Path | str) -> None:
    write_text(json.dumps(obj, indent=1, default=str) + "\n", path)


def write_results(out: Path | str, frames: dict[str, pd.DataFrame], manifest: dict,
                  config_yaml: str) -> None:
    """All files of a run; the manifest last."""
    out = Path(out)
    for name, df in frames.items():
        write_table(df, table_path(out, name), name)
    write_text(config_yaml, out / CONFIG)
    write_json(manifest, out / MANIFEST)


def write_part(out: Path | str, table: str, k: int, df: pd.DataFrame) -> Path:
    """Part k of a table written in chunks (e.g. as trials complete)."""
    d = Path(out) / f"{table}.parts"
    d.mkdir(exist_ok=True)
    path = d / f"part-{k:06d}.parquet"
    write_table(df, path, table)
    return path


def merge_parts(out: Path | str, table: str) -> Path:
    """Concatenate the parts of a table, in order, into `<table>.parquet`; drop the parts."""
    d = Path(out) / f"{table}.parts"
    parts = sorted(d.glob("part-*.parquet"))
    df = pd.concat([read_table(p, table) for p in parts], ignore_index=True)
    path = table_path(out, table)
    write_table(df, path, table)
    shutil.rmtree(d)
    return path


def part_files(out: Path | str, table: str) -> dict[int, Path]:
    """The part files of `table` in `out`, by chunk number."""
    d = Path(out) / f"{table}.parts"
    found = {}
    if d.is_dir():
        for p in d.glob("part-*.parquet"):
            try:
                found[int(p.stem.split("-", 1)[1])] = p
            except ValueError:
                continue
    return dict(sorted(found.items()))


def finished_trials(out: Path | str) -> tuple[set[tuple[int, int]], int]:
    """The (point, trial) pairs written so far and the next free chunk number. Drops
    the temp files of interrupted writes and the parts of other tables whose chunk has
    no trials part (written just before a kill)."""
    out = Path(out)
    for tmp in list(out.glob(".*.tmp-*")) + list(out.glob("*.parts/.*.tmp-*")):
        tmp.unlink(missing_ok=True)
    trials = part_files(out, "trials")
    done: set[tuple[int, int]] = set()
    for p in trials.values():
        df = read_table(p, "trials")
        done.update(zip(df["point"].tolist(), df["trial"].tolist()))
    for table in TABLES:
        if table != "trials":
            for k, p in part_files(out, table).items():
                if k not in trials:
                    p.unlink(missing_ok=True)
    ks = [k for t in TABLES for k in part_files(out, t)]
    return done, (max(ks) + 1 if ks else 0)


def merge_sorted(out: Path | str, table: str, keys: list[str]) -> pd.DataFrame:
    """Like merge_parts, rows stably sorted by `keys` (each trial's rows keep their order):
    the table as one uninterrupted run writes it, whatever order the chunks came in.
    Returns the merged table. The parts stay (`drop_parts` once every table is merged and
    the manifest written), so a run killed while merging still resumes. Merged in Arrow,
    not pandas, to hold fewer copies of a large trajectories table at once."""
    out = Path(out)
    parts = part_files(out, table)
    if not parts:
        raise ResultsError(f"{out}: no {table} parts to merge")
    at = pa.concat_tables([_read_arrow(p, table) for p in parts.values()])
    at = at.take(pc.sort_indices(at, sort_keys=[(k, "ascending") for k in keys]))   # stable
    _write_arrow(at, table_path(out, table), table)
    return _to_pandas(at, table_path(out, table))


def drop_parts(out: Path | str) -> None:
    """The parts and run.json of a finished run (its merged tables and manifest are written)."""
    out = Path(out)
    for table in TABLES:
        shutil.rmtree(out / f"{table}.parts", ignore_errors=True)
    (out / RUN_STATE).unlink(missing_ok=True)


def read_table(path: Path | str, table: str) -> pd.DataFrame:
    """A swarmvec table; ResultsError with the reason for anything else."""
    path = Path(path)
    parts = path.with_suffix(".parts")
    if not path.exists() and parts.is_dir():
        files = sorted(parts.glob("part-*.parquet"))
        if not files:
            raise ResultsError(f"{parts}: no parts written yet")
        return pd.concat([read_table(p, table) for p in files], ignore_index=True)
    return _to_pandas(_read_arrow(path, table), path)


def _read_arrow(path: Path, table: str) -> pa.Table:
    """A swarmvec table as Arrow, its tag checked; ResultsError for anything else."""
    if not path.is_file():
        raise ResultsError(f"{path}: no such file")
    try:
        at = pq.read_table(path)
    except (pa.ArrowException, OSError, ValueError) as e:
        raise ResultsError(f"{path}: not a readable Parquet file ({_one_line(e)})") from None
    meta = (at.schema.metadata or {}).get(_META_KEY)
    try:
        tag = json.loads(meta) if meta else None
    except ValueError:
        tag = None
    if not tag or tag.get("format") != FORMAT:
        raise ResultsError(f"{path}: a Parquet file, but not one written by swarmvec "
                           f"(no '{FORMAT}' tag in its metadata)")
    if tag.get("table") != table:
        raise ResultsError(f"{path}: holds the swarmvec '{tag.get('table')}' table, not '{table}'")
    return at


def _to_pandas(at: pa.Table, path: Path) -> pd.DataFrame:
    try:
        return at.to_pandas()
    except (pa.ArrowException, ValueError, TypeError) as e:
        raise ResultsError(f"{path}: a swarmvec table that cannot be converted ({_one_line(e)})") \
            from None


def read_json(path: Path | str) -> dict:
    """A JSON object written by swarmvec (manifest.json, run.json); ResultsError otherwise.
    A manifest must hold its grid points' configs (what plots and replay read)."""
    path = Path(path)
    try:
        obj = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ResultsError(f"{path}: no such file") from None
    except (OSError, ValueError) as e:
        raise ResultsError(f"{path}: not readable JSON ({_one_line(e)})") from None
    if not isinstance(obj, dict):
        raise ResultsError(f"{path}: JSON, but not a swarmvec file (a {type(obj).__name__}, not an "
                           f"object)")
    if path.name == MANIFEST:
        pts = obj.get("points")
        if obj.get("format") != FORMAT or not isinstance(pts, list) or not all(
                isinstance(q, dict) and isinstance(q.get("config"), dict) for q in pts):
            raise ResultsError(f"{path}: not a swarmvec manifest (no '{FORMAT}' format or no "
                               f"grid points with their configs)")
    return obj


def _one_line(e: BaseException) -> str:
    return " ".join(str(e).split()) or type(e).__name__


__all__ = ["FORMAT", "TABLES", "ResultsError", "Target", "prepare_out", "write_table",
           "write_text", "write_json", "write_results", "write_part", "merge_parts", "merge_sorted",
           "part_files", "finished_trials", "drop_parts", "RUN_STATE",
           "read_table", "read_json", "table_path"]
