"""The one place that writes results, and reads them back.

Every file is written atomically and durably: to a hidden temp name in its final
directory, fsync'd, renamed over its final name (`os.replace`), and the directory fsync'd,
so a reader, an interrupted run or a power cut never leaves half a file or a rename that
is lost. Parquet files are written with page checksums (CRC32 per data page, verified on
every read) and carry a `swarmvec` key in their schema metadata, so `read_table` can tell
a results table from a foreign, corrupt or flipped-bit file.

Layout of a results directory:
    trials.parquet, trajectories.parquet, [robots.parquet], config.yaml, manifest.json
manifest.json is written last: its presence marks a complete run.

A run in progress keeps `run.json` (its fingerprint, run id and size) and writes the trials
finished in chunk k as `write_part(out, table, k, ...)` files under `<table>.parts/`, one
per table (robots, trajectories, then trials). Each part's metadata holds the run id, the
fingerprint's digest, its chunk number, its table, its row count and a digest of its
content. On resume `scan_parts` accepts chunk k only when every table's part k is present,
readable (checksums), tagged with this run's id and fingerprint and its own number, holds
exactly what its content digest says, and covers the same (point, trial) set as the trials
part; anything else costs only that chunk, whose parts are deleted and whose trials run
again. `merge_sorted` then builds each table from the parts (those this process wrote from
the copies it kept in memory, the others read back) and `drop_parts` deletes them.
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.dataset as ds
import pyarrow.parquet as pq

from . import __version__
from .columns import OCC_PREFIX
from .errors import ConfigError, ResultsError

FORMAT = "swarmvec-results/1"
TABLES = ("trials", "trajectories", "robots")
MANIFEST = "manifest.json"
CONFIG = "config.yaml"
RUN_STATE = "run.json"  # a partial run (chunks written, not yet merged)
_META_KEY = b"swarmvec"
_TMP_GLOB = ".*.tmp-*"


def table_path(out: Path | str, table: str) -> Path:
    return Path(out) / f"{table}.parquet"


def parts_dir(out: Path | str, table: str) -> Path:
    return Path(out) / f"{table}.parts"


# ---- durable writes ------------------------------------------------------------------------


def fsync_dir(d: Path | str) -> None:
    """Make a directory's entries (a rename, a new or deleted file) durable."""
    fd = os.open(d, os.O_RDONLY | os.O_DIRECTORY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _fsync_file(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _atomic(path: Path, write) -> None:
    """write(tmp), fsync tmp, rename it to `path`, fsync the directory."""
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        write(tmp)
        _fsync_file(tmp)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
    fsync_dir(path.parent)


def atomic(path: Path | str, write) -> None:
    """Write `path` through `write(tmp)` atomically and durably (for files other than the
    tables and JSON this module writes itself: figures, CSV, text)."""
    _atomic(Path(path), write)


def unlink(path: Path | str) -> None:
    """Delete a file if it is there."""
    try:
        os.unlink(path)
    except FileNotFoundError:
        pass


def mkdir(d: Path | str) -> bool:
    """Create a directory durably; False if it existed already."""
    d = Path(d)
    try:
        os.mkdir(d)
    except FileExistsError:
        if not d.is_dir():
            raise
        return False
    fsync_dir(d.parent)
    return True


def _write_bytes(path: Path, data: bytes) -> None:
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC | os.O_CLOEXEC, 0o644)
    try:
        view = memoryview(data)
        while view:
            view = view[os.write(fd, view) :]
    finally:
        os.close(fd)


def write_text(text: str, path: Path | str) -> None:
    _atomic(Path(path), lambda tmp: _write_bytes(tmp, text.encode("utf-8")))


def write_json(obj, path: Path | str) -> None:
    write_text(json.dumps(obj, indent=1, default=str) + "\n", path)


# ---- tables --------------------------------------------------------------------------------


def write_table(df: pd.DataFrame, path: Path | str, table: str, tag: dict | None = None) -> None:
    """One DataFrame as Parquet, atomically and durably, tagged with swarmvec metadata
    (plus `tag`)."""
    _write_arrow(pa.Table.from_pandas(df, preserve_index=False), Path(path), table, tag)


def _write_arrow(at: pa.Table, path: Path, table: str, tag: dict | None = None) -> None:
    meta = json.dumps({"format": FORMAT, "table": table, "swarmvec": __version__, **(tag or {})})
    at = at.replace_schema_metadata({**(at.schema.metadata or {}), _META_KEY: meta.encode()})
    # dictionary-encode only the columns that repeat (ids, flags, counts, strings): a float
    # column's values are nearly all distinct, and hashing them costs more than the whole
    # rest of the write (the default sweep's trajectories: 79 -> 31 ms, 8.1 -> 8.3 MB)
    coded = [f.name for f in at.schema if not pa.types.is_floating(f.type)]
    _atomic(path, lambda tmp: pq.write_table(at, tmp, use_dictionary=coded, write_page_checksum=True))


def write_results(out: Path | str, frames: dict[str, pd.DataFrame], manifest: dict, config_yaml: str) -> None:
    """All files of a run; the manifest last."""
    out = Path(out)
    for name, df in frames.items():
        write_table(df, table_path(out, name), name)
    write_text(config_yaml, out / CONFIG)
    write_json(manifest, out / MANIFEST)


_STRINGS = (pa.types.is_string, pa.types.is_large_string, pa.types.is_binary, pa.types.is_large_binary)


def _column_digest(col: pa.ChunkedArray) -> bytes:
    """A hash of a column's values that does not depend on how it is chunked."""
    nulls, lens, vals = hashlib.sha256(), hashlib.sha256(), hashlib.sha256()
    base = 0
    for arr in col.chunks:
        if pa.types.is_dictionary(arr.type):
            arr = arr.dictionary_decode()
        n, t = len(arr), arr.type
        is_str = any(f(t) for f in _STRINGS)
        if arr.null_count:
            nulls.update(
                (np.flatnonzero(arr.is_null().to_numpy(zero_copy_only=False)) + base)
                .astype(np.int64)
                .tobytes()
            )
            arr = arr.fill_null("" if is_str else pa.scalar(False if pa.types.is_boolean(t) else 0, t))
        if arr.offset:
            arr = pa.concat_arrays([arr])
        if pa.types.is_boolean(t):  # bit-packed: unpack
            vals.update(arr.to_numpy(zero_copy_only=False).tobytes())
        elif not (is_str or pa.types.is_primitive(t)):  # nested: none in our tables today
            vals.update(repr(arr.to_pylist()).encode())
        elif is_str:
            wide = pa.types.is_large_string(t) or pa.types.is_large_binary(t)
            offs = np.frombuffer(arr.buffers()[1], dtype=np.int64 if wide else np.int32)[: n + 1]
            lens.update(np.diff(offs).astype(np.int64).tobytes())
            if arr.buffers()[2] is not None and n:
                vals.update(memoryview(arr.buffers()[2])[int(offs[0]) : int(offs[-1])])
        else:
            vals.update(memoryview(arr.buffers()[1])[: n * (t.bit_width // 8)])
        base += n
    return nulls.digest() + lens.digest() + vals.digest()


def content_digest(at: pa.Table) -> str:
    """A hash of a table's column names, types and values (not of its file's bytes)."""
    h = hashlib.sha256()
    for name, col in zip(at.column_names, at.columns):
        h.update(name.encode() + b"\0" + str(col.type).encode() + b"\0" + _column_digest(col))
    return h.hexdigest()[:32]


def write_part(
    out: Path | str, table: str, k: int, df: pd.DataFrame, run: dict, keep: dict | None = None
) -> Path:
    """Part k of a table written in chunks; `run` = {"run_id", "fingerprint"} of the run.
    The parts directory must exist (`mkdir(parts_dir(out, table))`). With `keep`, the part's
    Arrow table is also kept there as keep[k], for `merge_sorted` (the same values as the file)."""
    at = pa.Table.from_pandas(df, preserve_index=False)
    path = parts_dir(out, table) / f"part-{k:06d}.parquet"
    _write_arrow(at, path, table, {**run, "chunk": k, "rows": at.num_rows, "digest": content_digest(at)})
    if keep is not None:
        keep[k] = at
    return path


def part_files(out: Path | str, table: str) -> dict[int, Path]:
    """The part files of `table` in `out`, by chunk number."""
    d = parts_dir(out, table)
    found = {}
    if d.is_dir():
        for p in d.glob("part-*.parquet"):
            try:
                found[int(p.stem.split("-", 1)[1])] = p
            except ValueError:
                continue
    return dict(sorted(found.items()))


def _tag(at: pa.Table | pa.Schema) -> dict:
    meta = (getattr(at, "schema", at).metadata or {}).get(_META_KEY)
    try:
        tag = json.loads(meta) if meta else None
    except ValueError:
        tag = None
    return tag if isinstance(tag, dict) else {}


def _ids(at: pa.Table) -> set[tuple[int, int]]:
    if "point" not in at.column_names or "trial" not in at.column_names:
        return set()
    return set(zip(at.column("point").to_numpy().tolist(), at.column("trial").to_numpy().tolist()))


@dataclass
class Scan:
    """What a partial run's parts hold: the finished (point, trial) pairs, the next free
    chunk number, and why chunks were rejected (each a short phrase)."""

    done: set = field(default_factory=set)
    next_k: int = 0
    rejected: list[str] = field(default_factory=list)
    rejected_trials: int = 0


def scan_parts(out: Path | str, tables: list[str], run: dict, valid: set) -> Scan:
    """Check every chunk of a partial run (see the module docstring); delete the parts of
    chunks that fail and the leftovers of interrupted writes. `valid` holds the (point,
    trial) pairs this run has."""
    out = Path(out)
    for d in [out] + [parts_dir(out, t) for t in TABLES]:
        if d.is_dir():
            for tmp in d.glob(_TMP_GLOB):
                unlink(tmp)
    files = {t: part_files(out, t) for t in TABLES}
    ks = sorted({k for t in TABLES for k in files[t]})
    scan = Scan(next_k=(ks[-1] + 1) if ks else 0)
    _check_each(files, ks, tables, run, valid, scan, "chunk")
    for t in TABLES:
        if parts_dir(out, t).is_dir():
            fsync_dir(parts_dir(out, t))
    return scan


def _check_each(files, ks, tables, run, valid, scan: Scan, what: str, read=None) -> None:
    """Check chunks (or shards) `ks` in order; keep the sound ones in scan.done, delete the
    rest (their reasons in scan.rejected)."""
    for k in ks:
        if k not in files["trials"]:
            # a run stopped between writing a chunk's other parts and its trials part: not
            # finished, not a fault
            _drop_chunk(files, k)
            continue
        why, n = _check_chunk(files, k, tables, run, valid, scan.done, read)
        if why is None:
            continue
        scan.rejected.append(f"{what} {k}: {why}")
        scan.rejected_trials += n
        _drop_chunk(files, k)


def _drop_chunk(files: dict, k: int) -> None:
    for t in TABLES:
        p = files[t].pop(k, None)
        if p is not None:
            unlink(p)


def _check_chunk(files, k, tables, run, valid, done, read=None) -> tuple[str | None, int]:
    """None if chunk k is finished and consistent (its trials then join `done`), else the
    reason and how many trials its trials part claimed. `read(path, table)`: how a part is
    read (a dataset's shard gets its point column from its path)."""
    read = read or _read_arrow
    ids = None
    n_claimed = 0
    for t in ["trials"] + [t for t in tables if t != "trials"]:
        p = files[t].get(k)
        if p is None:
            return f"no {t} part", n_claimed
        try:
            at = read(p, t)
        except ResultsError as e:
            return f"{t} part unreadable ({str(e).split(': ', 1)[-1][:80]})", n_claimed
        tag = _tag(at)
        if tag.get("run_id") != run["run_id"]:
            return f"{t} part from another run", n_claimed
        if tag.get("fingerprint") != run["fingerprint"]:
            return f"{t} part made with another config or code", n_claimed
        if tag.get("chunk") != k:
            return f"{t} part is chunk {tag.get('chunk')}'s, under another name", n_claimed
        if tag.get("rows") != at.num_rows or tag.get("digest") != content_digest(at):
            return f"{t} part changed since it was written", n_claimed
        got = _ids(at)
        if t == "trials":
            n_claimed = at.num_rows
            if len(got) != at.num_rows or not got <= valid:
                return "trials part holds trials this run does not have", n_claimed
            if got & done:
                return "trials part repeats trials of another chunk", n_claimed
            ids = got
        elif got != ids:
            return f"{t} part covers other trials than the trials part", n_claimed
    done.update(ids)
    return None, n_claimed


def count_saved(out: Path | str) -> int:
    """Rows in the trials parts or shards (metadata only: cheap); 0 if none can be read."""
    n = 0
    for p in [*part_files(out, "trials").values(), *shard_files(out, "trials").values()]:
        try:
            n += pq.ParquetFile(p).metadata.num_rows
        except (pa.ArrowException, OSError, ValueError):
            continue
    return n


def merge_sorted(
    out: Path | str,
    table: str,
    keys: list[str],
    tag: dict | None = None,
    kept: dict | None = None,
    frame: bool = True,
) -> pd.DataFrame | None:
    """The parts of a table as `<table>.parquet`, rows stably sorted by `keys` (each trial's
    rows keep their order): the table as one uninterrupted run writes it, whatever order
    the chunks came in. Returns the merged table. The parts stay (`drop_parts` once every
    table is merged and the manifest written), so a run killed while merging still
    resumes. Merged in Arrow, not pandas, to hold fewer copies of a large table at once.
    `kept`: {chunk: Arrow table} of the parts this process wrote (`write_part(keep=...)`);
    those are not read back (a third of the merge's time), the others are. `frame=False`:
    returns None, not the table as a DataFrame."""
    out = Path(out)
    parts = part_files(out, table)
    if not parts:
        raise ResultsError(f"{out}: no {table} parts to merge")
    kept = kept or {}
    tables = [kept[k] if k in kept else _read_arrow(p, table) for k, p in parts.items()]
    at = sort_stably([t.replace_schema_metadata(None) for t in tables], keys)
    at = at.replace_schema_metadata(tables[0].schema.metadata)
    _write_arrow(at, table_path(out, table), table, tag)
    return _to_pandas(at, table_path(out, table)) if frame else None


def sort_stably(tables: list[pa.Table], keys: list[str]) -> pa.Table:
    """The tables concatenated, rows stably sorted by the integer columns `keys`: the runs of
    rows with equal keys (a part holds each of its trials' rows together) are put in order,
    each run kept whole and runs of equal keys in their first order, which is the stable
    sort of the rows. Moving runs, not rows: the merge's sort and gather of every row cost
    its main thread 0.09-0.4 s for the default sweep's trajectories (the file written is
    byte for byte the same). Keys that are not non-null integers are sorted row by row."""
    cols = [[t.column(k) for k in keys] for t in tables]
    if not all(pa.types.is_integer(c.type) and c.null_count == 0 for cs in cols for c in cs):
        at = pa.concat_tables(tables)
        return at.take(pc.sort_indices(at, sort_keys=[(k, "ascending") for k in keys]))
    runs = []
    for t, cs in zip(tables, cols):
        n = t.num_rows
        if n == 0:
            continue
        v = [c.to_numpy() for c in cs]
        new = np.zeros(n - 1, dtype=bool)
        for x in v:
            new |= x[1:] != x[:-1]
        starts = np.concatenate(([0], np.flatnonzero(new) + 1))
        ends = np.append(starts[1:], n)
        first = np.stack([x[starts] for x in v], axis=1).tolist()
        runs.extend((key, len(runs), t, s, e) for key, s, e in zip(first, starts.tolist(), ends.tolist()))
    if not runs:
        return pa.concat_tables(tables)
    runs.sort(key=lambda r: (r[0], r[1]))
    return pa.concat_tables([t.slice(s, e - s) for _, _, t, s, e in runs])


def drop_parts(out: Path | str) -> None:
    """The parts and run.json of a finished run (its merged tables and manifest are
    written). Only swarmvec's files are deleted: a parts directory holding anything else
    is left."""
    out = Path(out)
    for table in TABLES:
        d = parts_dir(out, table)
        if not d.is_dir():
            continue
        for p in list(part_files(out, table).values()) + list(d.glob(_TMP_GLOB)):
            unlink(p)
        try:
            os.rmdir(d)
        except OSError:
            pass
    unlink(out / RUN_STATE)
    fsync_dir(out)


# ---- datasets: a sharded run's tables, partitioned by grid point ----------------------------
#
#   OUT/<table>/point=P/<first>-<end>.parquet     trials first..end-1 of grid point P
#
# Hive-style: the grid point is in the path, not in the files (what pyarrow.dataset, pandas,
# DuckDB and Spark expect of a partition column). A shard's files are written robots,
# trajectories, trials, each atomically and durably; the trials file is the shard's commit,
# so a shard is wholly there or, on resume, absent (scan_shards drops the rest). Each file
# is tagged like a part (run id, fingerprint, its shard key "P/<first>-<end>", rows, content
# digest) and with its point. Grid columns keep their types in the files (the partitioning
# holds only `point`, typed int64 by POINT_PARTITIONING).

POINT_PARTITIONING = ds.partitioning(pa.schema([("point", pa.int64())]), flavor="hive")


def dataset_dir(out: Path | str, table: str) -> Path:
    return Path(out) / table


def is_dataset(out: Path | str) -> bool:
    """Whether `out` holds a partitioned dataset (a sharded or merged run), not one file
    per table."""
    return dataset_dir(out, "trials").is_dir() and not table_path(out, "trials").exists()


def shard_name(first: int, end: int) -> str:
    return f"{first:06d}-{end:06d}"


def write_shard(
    out: Path | str, table: str, point: int, name: str, at: pa.Table, run: dict, wrote=None
) -> Path:
    """One shard's rows of `table` as OUT/<table>/point=<point>/<name>.parquet (its `point`
    column, if any, dropped: the path holds it). `wrote(path)` is told of every directory
    and file this creates (outdir.Target.wrote)."""
    part = dataset_dir(out, table) / f"point={int(point)}"
    for d in (part.parent, part):
        if not d.is_dir():
            mkdir(d)
            if wrote is not None:
                wrote(d)
    if "point" in at.column_names:
        at = at.drop_columns(["point"])
    # the digest is of the rows as they are read back (_read_shard: the point column first)
    full = at.add_column(0, "point", pa.array(np.full(at.num_rows, int(point), np.int64)))
    path = part / f"{name}.parquet"
    if wrote is not None:
        wrote(path)
    _write_arrow(
        at,
        path,
        table,
        {
            **run,
            "chunk": f"{int(point)}/{name}",
            "point": int(point),
            "rows": at.num_rows,
            "digest": content_digest(full),
        },
    )
    return path


def _partitions(out: Path | str, table: str):
    """(point, directory) of every point=P directory of a table's dataset."""
    d = dataset_dir(out, table)
    if not d.is_dir():
        return []
    found = []
    for sub in d.glob("point=*"):
        try:
            found.append((int(sub.name.split("=", 1)[1]), sub))
        except ValueError:
            continue
    return sorted(found)


def shard_files(out: Path | str, table: str) -> dict[str, Path]:
    """The shard files of `table` in a dataset, by shard key "P/<name>"."""
    found = {}
    for point, sub in _partitions(out, table):
        for p in sub.glob("*.parquet"):
            found[f"{point}/{p.stem}"] = p
    return dict(sorted(found.items()))


def _read_shard(path: Path, table: str) -> pa.Table:
    """A shard file, checked, with its point column (from the path) first."""
    at = _read_arrow(path, table)
    point = int(path.parent.name.split("=", 1)[1])
    return at.add_column(0, "point", pa.array(np.full(at.num_rows, point, np.int64)))


def scan_shards(out: Path | str, tables: list[str], run: dict, valid: set) -> Scan:
    """scan_parts for a dataset: every shard checked as a chunk is, the shards that fail
    and the leftovers of interrupted writes deleted."""
    out = Path(out)
    for t in TABLES:
        for _, sub in _partitions(out, t):
            for tmp in sub.glob(_TMP_GLOB):
                unlink(tmp)
    files = {t: shard_files(out, t) for t in TABLES}
    scan = Scan()
    _check_each(
        files,
        sorted({k for t in TABLES for k in files[t]}),
        tables,
        run,
        valid,
        scan,
        "shard",
        read=_read_shard,
    )
    for t in TABLES:
        for _, sub in _partitions(out, t):
            fsync_dir(sub)
    return scan


def shard_tags(out: Path | str, table: str = "trials") -> dict[str, dict]:
    """The swarmvec tag of every shard file of `table` (footers only: cheap)."""
    tags = {}
    for k, p in shard_files(out, table).items():
        try:
            meta = pq.read_schema(p).metadata or {}
            tags[k] = json.loads(meta.get(_META_KEY, b"{}"))
        except (pa.ArrowException, OSError, ValueError):
            tags[k] = {}
    return tags


def sort_keys(column_names) -> list[str]:
    """The row order of a results table: by point, master seed (a merged dataset's) and
    trial; stable, so each trial's samples keep their order."""
    return [k for k in ("point", "master_seed", "trial") if k in column_names]


def _point_of(frag) -> int:
    """The grid point a dataset file belongs to (its point=P directory)."""
    expr = ds.get_partition_keys(frag.partition_expression)
    return int(expr.get("point", -1))


def read_dataset(out: Path | str, table: str) -> pa.Table:
    """A dataset's table as one Arrow table: every file checked (checksums, swarmvec tag),
    `point` first, rows in sort_keys order - the table one batch would have written.

    The files' schemas are unified in the order of their points: a grid whose points run
    different strategies has different occ_<state> columns in each point's files (a shard is
    one point's batch), and one batch writes them all, those of later points' strategies
    after, 0 where a trial's strategy lacks the state; so does this. (Read with one file's
    schema, the columns only later files hold would be dropped.)

    Only the shard files (`point=P/*.parquet`, shard_files) are read, as a resume scans
    them: anything else under the table's directory is no part of the dataset."""
    d = dataset_dir(out, table)
    if not d.is_dir():
        raise ResultsError(f"{d}: no such dataset directory")
    fmt = ds.ParquetFileFormat(
        default_fragment_scan_options=ds.ParquetFragmentScanOptions(page_checksum_verification=True)
    )
    paths = [str(p) for p in shard_files(out, table).values()]
    base = {"format": fmt, "partitioning": POINT_PARTITIONING, "partition_base_dir": str(d)}
    try:
        dset = ds.dataset(paths, **base)
        frags = sorted(dset.get_fragments(), key=lambda f: (_point_of(f), f.path))
        for frag in frags:
            tag = _tag(frag.physical_schema)
            if tag.get("format") != FORMAT or tag.get("table") != table:
                raise ResultsError(
                    f"{frag.path}: not a swarmvec '{table}' file (no '{FORMAT}' tag for it in its metadata)"
                )
        if frags:
            part = POINT_PARTITIONING.schema
            schema = pa.unify_schemas([f.physical_schema for f in frags] + [part])
            dset = ds.dataset(paths, schema=schema, **base)
        at = dset.to_table()
    except (pa.ArrowException, OSError, ValueError) as e:
        if isinstance(e, ResultsError):
            raise
        raise ResultsError(f"{d}: not a readable dataset ({_one_line(e)})") from None
    names = ["point"] + [c for c in at.column_names if c != "point"]
    at = at.select(names)
    for i, name in enumerate(at.column_names):
        if name.startswith(OCC_PREFIX) and at.column(i).null_count:
            at = at.set_column(i, name, pc.fill_null(at.column(i), 0.0))
    keys = sort_keys(at.column_names)
    return at.take(pc.sort_indices(at, sort_keys=[(k, "ascending") for k in keys]))


def read_results(out: Path | str, table: str) -> pd.DataFrame:
    """A results directory's table, from either layout: `<table>.parquet` (one process) or
    the `<table>/` dataset (a sharded or merged run)."""
    out = Path(out)
    if not table_path(out, table).exists() and dataset_dir(out, table).is_dir():
        return _to_pandas(read_dataset(out, table), dataset_dir(out, table))
    return read_table(table_path(out, table), table)


def has_table(out: Path | str, table: str) -> bool:
    return table_path(out, table).exists() or dataset_dir(out, table).is_dir()


# ---- reading -------------------------------------------------------------------------------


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
    """A swarmvec table as Arrow, its checksums and tag checked; ResultsError otherwise."""
    if not path.is_file():
        raise ResultsError(f"{path}: no such file")
    try:
        at = pq.read_table(path, page_checksum_verification=True)
    except (pa.ArrowException, OSError, ValueError) as e:
        raise ResultsError(f"{path}: not a readable Parquet file ({_one_line(e)})") from None
    tag = _tag(at)
    if tag.get("format") != FORMAT:
        raise ResultsError(
            f"{path}: a Parquet file, but not one written by swarmvec (no '{FORMAT}' tag in its metadata)"
        )
    if tag.get("table") != table:
        raise ResultsError(f"{path}: holds the swarmvec '{tag.get('table')}' table, not '{table}'")
    return at


def _to_pandas(at: pa.Table, path: Path) -> pd.DataFrame:
    try:
        return at.to_pandas()
    except (pa.ArrowException, ValueError, TypeError) as e:
        raise ResultsError(f"{path}: a swarmvec table that cannot be converted ({_one_line(e)})") from None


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
        raise ResultsError(f"{path}: JSON, but not a swarmvec file (a {type(obj).__name__}, not an object)")
    if path.name == MANIFEST:
        pts = obj.get("points")
        if (
            obj.get("format") != FORMAT
            or not isinstance(pts, list)
            or not all(isinstance(q, dict) and isinstance(q.get("config"), dict) for q in pts)
        ):
            raise ResultsError(
                f"{path}: not a swarmvec manifest (no '{FORMAT}' format or no grid points with their configs)"
            )
    return obj


def run_progress(out: Path | str) -> tuple[int, int] | None:
    """(trials saved, trials in all) of an interrupted run in `out` (run.json and no
    manifest), or None if `out` holds no interrupted run."""
    out = Path(out)
    if (out / MANIFEST).exists() or not (out / RUN_STATE).is_file():
        return None
    try:
        total = int(read_json(out / RUN_STATE).get("n_trials", 0))
    except (ResultsError, TypeError, ValueError):
        total = 0
    return count_saved(out), total


def run_above(path: Path | str) -> Path | None:
    """The nearest directory above `path` that a run wrote (manifest.json or run.json; a
    dataset's part lies two levels down), or None."""
    return next(
        (d for d in Path(path).parents if (d / MANIFEST).is_file() or (d / RUN_STATE).is_file()), None
    )


def check_dir(out: Path | str) -> None:
    """ResultsError unless `out` is a directory: a file given for one (OUT/trials.parquet)
    is said to be a file, naming the results directory it lies in where there is one."""
    out = Path(out)
    if out.is_dir():
        return
    if not out.exists():
        raise ResultsError(f"{out}: no such results directory")
    run = run_above(out)
    if run is None:
        raise ResultsError(f"{out}: a file, not a results directory; give the directory a sweep wrote")
    raise ResultsError(f"{out}: a file; give the results directory ({run})")


def check_complete(out: Path | str, partial: bool = False) -> None:
    """ResultsError if `out` holds an interrupted run (run.json, no manifest), naming how
    many trials are done; with `partial`, a warning instead."""
    prog = run_progress(out)
    if prog is None:
        return
    done, total = prog
    of = f"{done} of {total}" if total else f"{done}"
    # every trial done (stopped before its tables and manifest were written): no bias to warn of
    every = bool(total) and done >= total
    if not partial:
        from .outdir import held_by  # outdir imports io

        # a live run is not to be started again (it would be refused as in use): wait for it
        holder = held_by(Path(out))
        todo = (
            f"still being written by a live run{holder}: wait for it to finish"
            if holder is not None
            else "run the same sweep command again to finish it"
        )
        why = (
            " (it computes no trial again); or read them"
            if every
            else "; its finished trials are a biased sample (short trials finish first): read them"
        )
        raise ResultsError(
            f"{out}: an incomplete run ({of} trials done, no manifest.json), {todo}{why} "
            f"with load(out, partial=True)"
        )
    import warnings

    if every:
        warnings.warn(f"{out}: an incomplete run: {of} trials done, no manifest.json yet", stacklevel=3)
        return
    warnings.warn(
        f"{out}: an incomplete run: {of} trials done; the statistics of its finished "
        f"trials are biased towards short trials",
        stacklevel=3,
    )


def _one_line(e: BaseException) -> str:
    return " ".join(str(e).split()) or type(e).__name__


__all__ = [
    "FORMAT",
    "TABLES",
    "ResultsError",
    "ConfigError",
    "write_table",
    "write_text",
    "write_json",
    "write_results",
    "write_part",
    "merge_sorted",
    "part_files",
    "parts_dir",
    "scan_parts",
    "Scan",
    "count_saved",
    "drop_parts",
    "RUN_STATE",
    "MANIFEST",
    "CONFIG",
    "read_table",
    "read_json",
    "run_progress",
    "check_dir",
    "run_above",
    "check_complete",
    "table_path",
    "fsync_dir",
    "mkdir",
    "unlink",
    "content_digest",
    "write_shard",
    "shard_files",
    "scan_shards",
    "read_dataset",
    "read_results",
    "is_dataset",
    "dataset_dir",
    "shard_name",
    "shard_tags",
    "has_table",
    "POINT_PARTITIONING",
    "sort_keys",
]
