"""The results writer: atomic files, tagged Parquet, clear errors for foreign or corrupt
files, output directories that are checked before a run and removed if it fails."""

from __future__ import annotations

import os

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq
import pytest

from swarmvec import io, outdir
from swarmvec.config import ConfigError


def frame(n=5, start=0) -> pd.DataFrame:
    return pd.DataFrame(
        {
            "trial": np.arange(start, start + n, dtype=np.int64),
            "success": np.arange(n) % 2 == 0,
            "t_s": np.linspace(0, 1, n),
            "status": ["ok"] * n,
        }
    )


def test_table_round_trip_keeps_dtypes_and_leaves_no_temp_files(tmp_path):
    df = frame()
    io.write_table(df, tmp_path / "trials.parquet", "trials")
    back = io.read_table(tmp_path / "trials.parquet", "trials")
    pd.testing.assert_frame_equal(back, df, check_dtype=False)
    assert back["trial"].dtype == np.int64 and back["success"].dtype == bool
    assert back["t_s"].dtype == np.float64
    assert pd.read_parquet(tmp_path / "trials.parquet").shape == df.shape  # plain pandas reads it
    assert sorted(os.listdir(tmp_path)) == ["trials.parquet"]


def test_only_columns_that_repeat_are_dictionary_encoded(tmp_path):
    # a float column's values are nearly all distinct: hashing them for a dictionary that
    # the writer then drops cost more than the rest of a trajectories part's write
    io.write_table(frame(200), tmp_path / "trials.parquet", "trials")
    meta = pq.ParquetFile(tmp_path / "trials.parquet").metadata
    rg = meta.row_group(0)
    coded = {
        rg.column(i).path_in_schema
        for i in range(meta.num_columns)
        if any("DICTIONARY" in e for e in rg.column(i).encodings)
    }
    assert coded == {"trial", "status"}  # not t_s (a bool column is never: bit-packed)


def test_failed_write_keeps_the_old_file_and_no_temp(tmp_path, monkeypatch):
    path = tmp_path / "trials.parquet"
    io.write_table(frame(3), path, "trials")

    def boom(at, where, **kw):
        open(where, "wb").write(b"half a file")
        raise OSError("disk full")

    monkeypatch.setattr(io.pq, "write_table", boom)
    with pytest.raises(OSError):
        io.write_table(frame(9), path, "trials")
    assert len(io.read_table(path, "trials")) == 3
    assert sorted(os.listdir(tmp_path)) == ["trials.parquet"]


def test_foreign_parquet_is_rejected_with_the_reason(tmp_path):
    frame().to_parquet(tmp_path / "trials.parquet")
    with pytest.raises(io.ResultsError, match="not one written by swarmvec"):
        io.read_table(tmp_path / "trials.parquet", "trials")


def test_corrupt_parquet_is_rejected_with_the_reason(tmp_path):
    (tmp_path / "trials.parquet").write_bytes(b"PAR1 this is not parquet")
    with pytest.raises(io.ResultsError, match="not a readable Parquet file"):
        io.read_table(tmp_path / "trials.parquet", "trials")


def test_a_table_read_under_the_wrong_name_is_rejected(tmp_path):
    io.write_table(frame(), tmp_path / "x.parquet", "trajectories")
    with pytest.raises(io.ResultsError, match="'trajectories' table, not 'trials'"):
        io.read_table(tmp_path / "x.parquet", "trials")


RUN = {"run_id": "r1", "fingerprint": "f1"}


def test_parts_are_read_in_order_then_merged_into_one_file(tmp_path):
    io.mkdir(io.parts_dir(tmp_path, "trials"))
    for k in (2, 0, 1):
        f = frame(2, start=2 * k).assign(point=0)
        io.write_part(tmp_path, "trials", k, f, RUN)
    parts = io.read_table(tmp_path / "trials.parquet", "trials")  # no merged file yet
    assert parts["trial"].tolist() == list(range(6))
    merged = io.merge_sorted(tmp_path, "trials", ["point", "trial"])
    assert merged["trial"].tolist() == list(range(6))
    io.drop_parts(tmp_path)
    assert sorted(os.listdir(tmp_path)) == ["trials.parquet"]
    assert io.read_table(tmp_path / "trials.parquet", "trials")["trial"].tolist() == list(range(6))


def _row_sorted(tables, keys):
    at = pa.concat_tables(tables)
    return at.take(pc.sort_indices(at, sort_keys=[(k, "ascending") for k in keys]))


@pytest.mark.parametrize("seed", range(6))
def test_the_merge_sorts_runs_as_the_stable_sort_of_rows(seed):
    # parts of trials in any order, a trial split over parts or not contiguous within one,
    # equal keys in several parts, empty and one-row parts: the same table as sorting rows
    rng = np.random.default_rng(seed)
    tables = []
    for i in range(7):
        if rng.random() < 0.6:  # runs of rows with equal keys, as a part holds a trial's rows
            m = int(rng.integers(0, 6))
            lengths = rng.integers(1, 9, size=m)
            point = np.repeat(rng.integers(0, 3, size=m), lengths)
            trial = np.repeat(rng.integers(0, 5, size=m), lengths)
        else:  # keys row by row: runs of one, or none at all
            n = int(rng.choice([0, 1, 30]))
            point, trial = rng.integers(0, 3, size=n), rng.integers(0, 5, size=n)
        rows = np.arange(len(point)) + 1000 * i
        tables.append(
            pa.table({"point": point.astype(np.int64), "trial": trial.astype(np.int64), "row": rows})
        )
    got = io.sort_stably(tables, ["point", "trial"])
    assert got.equals(_row_sorted(tables, ["point", "trial"]))
    assert got.num_rows == sum(t.num_rows for t in tables)


def test_the_merge_sorts_keys_that_are_not_integers_row_by_row():
    tables = [pa.table({"k": [2.0, 1.0, 2.0], "v": [0, 1, 2]}), pa.table({"k": [1.0, 0.5], "v": [3, 4]})]
    assert io.sort_stably(tables, ["k"]).equals(_row_sorted(tables, ["k"]))
    assert io.sort_stably(tables, ["k"]).column("v").to_pylist() == [4, 1, 3, 0, 2]
    empty = [pa.table({"point": pa.array([], pa.int64()), "trial": pa.array([], pa.int64())})]
    assert io.sort_stably(empty, ["point", "trial"]).num_rows == 0


def test_a_merge_reads_back_only_the_parts_it_does_not_hold(tmp_path, monkeypatch):
    io.mkdir(io.parts_dir(tmp_path, "trials"))
    kept = {}
    for k in (2, 0, 1):
        f = frame(2, start=2 * k).assign(point=0)
        io.write_part(tmp_path, "trials", k, f, RUN, kept if k != 1 else None)
    assert sorted(kept) == [0, 2]
    from_disk = io.merge_sorted(tmp_path, "trials", ["point", "trial"])
    disk_file = io.content_digest(pq.read_table(tmp_path / "trials.parquet"))
    read = []
    real = io._read_arrow
    monkeypatch.setattr(io, "_read_arrow", lambda p, t: read.append(p.name) or real(p, t))
    merged = io.merge_sorted(tmp_path, "trials", ["point", "trial"], kept=kept)
    assert read == ["part-000001.parquet"]  # the one it was not given
    pd.testing.assert_frame_equal(merged, from_disk)
    assert io.content_digest(pq.read_table(tmp_path / "trials.parquet")) == disk_file


def test_the_chunk_writer_keeps_its_parts_in_memory_up_to_a_cap(tmp_path, monkeypatch):
    import swarmvec
    from swarmvec import checkpoint

    given = {}
    real = io.merge_sorted

    sizes = {}

    def spy(out, table, keys, tag=None, kept=None, frame=True):
        given[table] = sorted(kept)
        sizes[table] = sum(at.nbytes for at in kept.values())
        return real(out, table, keys, tag, kept, frame)

    monkeypatch.setattr(io, "merge_sorted", spy)
    args = dict(trials=4, seed=1, quiet=True, chunk_steps=3000)  # trials end in different chunks
    kept = swarmvec.run(["prey_mass=3"], out=tmp_path / "kept", **args)
    parts = given["trials"]
    assert len(parts) >= 2 and parts == given["trajectories"] == list(range(len(parts)))
    total = sum(sizes.values())
    # the cap counts what Arrow holds: at half of it, some parts are kept and the rest read back
    monkeypatch.setattr(checkpoint, "KEEP_MAX_BYTES", total // 2)
    half = swarmvec.run(["prey_mass=3"], out=tmp_path / "half", **args)
    assert 0 < sum(sizes.values()) <= total // 2
    assert 0 < len(given["trials"]) + len(given["trajectories"]) < 2 * len(parts)
    monkeypatch.setattr(checkpoint, "KEEP_MAX_BYTES", 0)  # nothing kept: every part read back
    read = swarmvec.run(["prey_mass=3"], out=tmp_path / "read", **args)
    assert given["trials"] == given["trajectories"] == []
    for t in ("trials", "trajectories"):
        a = pq.read_table(tmp_path / "kept" / f"{t}.parquet")
        for other in ("read", "half"):
            b = pq.read_table(tmp_path / other / f"{t}.parquet")
            assert io.content_digest(a) == io.content_digest(b) and a.schema.equals(b.schema)
    pd.testing.assert_frame_equal(kept.trajectories, read.trajectories)
    pd.testing.assert_frame_equal(kept.trajectories, half.trajectories)


def test_claim_creates_missing_parents_and_discard_removes_only_those(tmp_path):
    t = outdir.claim(tmp_path / "a" / "b")
    assert (tmp_path / "a" / "b").is_dir()
    t.discard()
    assert not (tmp_path / "a").exists() and tmp_path.is_dir()


def test_claim_accepts_an_existing_empty_directory_and_leaves_it(tmp_path):
    t = outdir.claim(tmp_path)
    t.discard()
    assert tmp_path.is_dir() and os.listdir(tmp_path) == []


@pytest.mark.parametrize(
    "make,fragment",
    [
        (lambda p: (p / "f").write_text("x") and p / "f", "not a directory"),
        (lambda p: (p / "f").write_text("x") and p / "f" / "sub", "cannot write there"),
        (lambda p: (p / "manifest.json").write_text("{}") and p, "already holds results"),
    ],
)
def test_claim_rejects_unusable_directories(tmp_path, make, fragment):
    out = make(tmp_path)
    before = sorted(os.listdir(tmp_path))
    with pytest.raises(ConfigError, match=fragment) as e:
        outdir.claim(out)
    assert str(e.value).startswith(f"out={out}")
    assert sorted(os.listdir(tmp_path)) == before


def test_a_dataset_unifies_its_files_columns_in_point_order_and_reads_absent_states_as_0(tmp_path):
    """Points 0-11, each its own file: point 2's strategy adds state b, point 10's state c.
    Read back: every column, b before c (point order, where the paths sort point=10 before
    point=2), 0 where a point's strategy lacks the state; other columns keep their nulls."""
    run = {"run_id": "r"}
    for g in range(12):
        cols = {"trial": pa.array([0, 1], pa.int64()), "occ_a": pa.array([1.0, 1.0])}
        if g == 2:
            cols["occ_b"] = pa.array([0.25, 0.5])
        if g == 10:
            cols["occ_c"] = pa.array([0.75, 0.5])
            cols["extra"] = pa.array([1.5, 2.5])
        io.write_shard(tmp_path, "trials", g, "000000-000002", pa.table(cols), run)
    at = io.read_dataset(tmp_path, "trials")
    assert at.column_names == ["point", "trial", "occ_a", "occ_b", "occ_c", "extra"]
    assert at.column("point").to_pylist() == [g for g in range(12) for _ in range(2)]
    b, c = at.column("occ_b").to_pylist(), at.column("occ_c").to_pylist()
    assert b[4:6] == [0.25, 0.5] and b[:4] == [0.0] * 4 and b[6:] == [0.0] * 18
    assert c[20:22] == [0.75, 0.5] and c[:20] == [0.0] * 20 and c[22:] == [0.0] * 2
    extra = at.column("extra")
    assert extra.null_count == 22 and extra.to_pylist()[20:22] == [1.5, 2.5]
