"""A chunk is finished only when every table's part for it is present, readable, written by
this run with this config and code, unchanged since, and about the same trials; anything
else costs that chunk alone (its trials run again) and the resumed tables equal an
uninterrupted run's, bit for bit. A run made by other code is never resumed."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
import runs
from runs import ARGS, N_TRIALS, assert_same_tables, execute, files, finished_files, one_line

from swarmvec import api, fingerprint, io
from swarmvec import sweep as sweep_cli
from swarmvec.config import ConfigError

ALL = ("trials", "trajectories", "robots")


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("ref") / "run"
    execute(out, record="robots")
    return out


@pytest.fixture(scope="module")
def stopped(tmp_path_factory):
    """An interrupted run with all three tables: chunks 0 and 1 saved (4 of 6 trials)."""
    out = tmp_path_factory.mktemp("stopped") / "run"
    with pytest.raises(api.Interrupted) as e:
        execute(out, record="robots", on_chunk=runs.interrupt_after(2))
    assert e.value.done == 4 and sorted(io.part_files(out, "trials")) == [0, 1]
    return out


@pytest.fixture(scope="module")
def other_run(tmp_path_factory):
    """Another interrupted run of the same config (another run id), and one of another seed."""
    same = tmp_path_factory.mktemp("same") / "run"
    seed = tmp_path_factory.mktemp("seed") / "run"
    for out, s in ((same, runs.SEED), (seed, 11)):
        with pytest.raises(api.Interrupted):
            execute(out, seed=s, record="robots", on_chunk=runs.interrupt_after(2))
    return {"same": same, "seed": seed}


def _rewrite(p: Path, change) -> None:
    """Rewrite a part with pyarrow, its swarmvec metadata copied: a deliberate edit."""
    at = pq.read_table(p)
    pq.write_table(change(at).replace_schema_metadata(at.schema.metadata), p)


def _retag(p: Path, **kv) -> None:
    at = pq.read_table(p)
    meta = dict(at.schema.metadata)
    tag = json.loads(meta[b"swarmvec"])
    tag.update(kv)
    meta[b"swarmvec"] = json.dumps(tag).encode()
    pq.write_table(at.replace_schema_metadata(meta), p)


def _set(at: pa.Table, col: str, i: int, value) -> pa.Table:
    vals = at.column(col).to_pylist()
    vals[i] = value
    return at.set_column(at.schema.get_field_index(col), col, pa.array(vals, at.schema.field(col).type))


DAMAGE = {
    "deleted": lambda p, o: p.unlink(),
    "truncated": lambda p, o: p.write_bytes(p.read_bytes()[: len(p.read_bytes()) // 2]),
    "emptied": lambda p, o: p.write_bytes(b""),
    "garbage": lambda p, o: p.write_bytes(b"PAR1" + b"\x00junk" * 100),
    # bytes flipped inside the data pages: the page checksums catch it
    "bits flipped": lambda p, o: p.write_bytes(
        bytes(b ^ 0x10 if 64 <= i < 400 else b for i, b in enumerate(p.read_bytes()))
    ),
    "a row removed": lambda p, o: _rewrite(p, lambda at: at.slice(1)),
    "a value changed": lambda p, o: _rewrite(
        p,
        lambda at: _set(
            at,
            "trial" if "prey_x" not in at.column_names else "prey_x",
            0,
            99 if "prey_x" not in at.column_names else 1.5,
        ),
    ),
    "another chunk's part": lambda p, o: shutil.copy(p.with_name("part-000001.parquet"), p),
    "from a run of the same config": lambda p, o: shutil.copy(
        io.part_files(o["same"], p.parent.name.split(".")[0])[0], p
    ),
    "from a run with another seed": lambda p, o: shutil.copy(
        io.part_files(o["seed"], p.parent.name.split(".")[0])[0], p
    ),
    "tagged with other code": lambda p, o: _retag(p, fingerprint="0" * 20),
    "not swarmvec's": lambda p, o: pq.write_table(pq.read_table(p).replace_schema_metadata(None), p),
}


@pytest.mark.parametrize("table", ALL)
@pytest.mark.parametrize("how", list(DAMAGE))
def test_a_damaged_part_costs_only_its_chunk(reference, stopped, other_run, tmp_path, table, how):
    out = tmp_path / "run"
    shutil.copytree(stopped, out)
    DAMAGE[how](io.part_files(out, table)[0], other_run)
    res = execute(out, record="robots")
    assert_same_tables(out, reference, ALL)
    m = res.manifest
    assert m["resumed_trials"] == 2 and m["computed_trials"] == N_TRIALS - 2  # chunk 0 again
    if table == "trials" and how == "deleted":
        # indistinguishable from a run killed before the chunk's commit: not a fault
        assert m["rejected_parts"] == []
    else:
        assert len(m["rejected_parts"]) == 1 and m["rejected_parts"][0].startswith("chunk 0:")
    assert files(out) == finished_files(ALL)


def test_the_reasons_name_what_was_wrong(stopped, other_run, tmp_path):
    got = {}
    for how in (
        "deleted",
        "truncated",
        "a row removed",
        "another chunk's part",
        "from a run of the same config",
        "from a run with another seed",
        "tagged with other code",
    ):
        out = tmp_path / how.replace(" ", "_").replace("'", "")
        shutil.copytree(stopped, out)
        DAMAGE[how](io.part_files(out, "trajectories")[0], other_run)
        got[how] = execute(out, record="robots").manifest["rejected_parts"][0]
    assert got["deleted"] == "chunk 0: no trajectories part"
    assert got["truncated"].startswith("chunk 0: trajectories part unreadable")
    assert got["a row removed"] == "chunk 0: trajectories part changed since it was written"
    assert got["another chunk's part"] == "chunk 0: trajectories part is chunk 1's, under another name"
    assert got["from a run of the same config"] == "chunk 0: trajectories part from another run"
    assert got["from a run with another seed"] == "chunk 0: trajectories part from another run"
    assert got["tagged with other code"] == "chunk 0: trajectories part made with another config or code"


def test_a_trials_part_claiming_trials_of_another_chunk_is_rejected(reference, stopped, tmp_path):
    """Chunk 1's parts copied in as chunk 5, retagged as chunk 5: same trials twice."""
    out = tmp_path / "run"
    shutil.copytree(stopped, out)
    for t in ALL:
        p = io.part_files(out, t)[1]
        q = p.with_name("part-000005.parquet")
        shutil.copy(p, q)
        _retag(q, chunk=5)
    res = execute(out, record="robots")
    assert res.manifest["rejected_parts"] == ["chunk 5: trials part repeats trials of another chunk"]
    assert res.manifest["resumed_trials"] == 4
    assert_same_tables(out, reference, ALL)


def test_the_stray_parts_of_a_chunk_without_its_trials_part_are_not_a_fault(reference, stopped, tmp_path):
    """Killed between a chunk's other parts and its trials part (the commit): not finished,
    recomputed, and not reported as damage."""
    out = tmp_path / "run"
    shutil.copytree(stopped, out)
    io.part_files(out, "trials")[1].unlink()
    (out / "trials.parts" / ".part-000001.parquet.tmp-1").write_bytes(b"half a file")
    res = execute(out, record="robots")
    assert res.manifest["rejected_parts"] == [] and res.manifest["resumed_trials"] == 2
    assert_same_tables(out, reference, ALL)


# ------------------------------------------------------------------ code and versions


def test_resuming_after_a_code_change_is_refused_in_one_line(stopped, tmp_path, capsys, monkeypatch):
    out = tmp_path / "run"
    shutil.copytree(stopped, out)
    before = files(out)
    monkeypatch.setattr(fingerprint, "engine_source_hash", lambda root=None: "a-changed-engine")
    with pytest.raises(ConfigError, match=r"made by other code \(it differs in engine_source"):
        execute(out, record="robots")
    rc = sweep_cli.main([*ARGS, "record=robots", f"out={out}"])
    line = one_line(capsys.readouterr().err)
    assert rc == 2 and "made by other code" in line and "never mixed" in line
    assert files(out) == before  # nothing deleted, nothing written


@pytest.mark.parametrize("key", ["numpy", "numba", "python", "machine", "cpu"])
def test_resuming_with_other_numeric_versions_is_refused(stopped, tmp_path, monkeypatch, key):
    out = tmp_path / "run"
    shutil.copytree(stopped, out)
    real = fingerprint.numeric_versions()
    monkeypatch.setattr(fingerprint, "numeric_versions", lambda: {**real, key: "other"})
    with pytest.raises(ConfigError, match=f"made by other code .*{key}"):
        execute(out, record="robots")


def _copy_package(tmp_path: Path) -> Path:
    dest = tmp_path / "pkg" / "swarmvec"
    shutil.copytree(fingerprint.PACKAGE, dest, ignore=shutil.ignore_patterns("__pycache__"))
    return dest


def test_the_source_hash_follows_the_engine_code_not_its_readers(tmp_path):
    pkg = _copy_package(tmp_path)
    base = fingerprint.engine_source_hash(pkg)
    assert base == fingerprint.engine_source_hash()
    mods = fingerprint.engine_modules(pkg)
    # every module the numbers come from, found through the imports of batch and tables
    for m in (
        "engine",
        "physics",
        "contacts",
        "sensors",
        "camera",
        "fsm",
        "rng",
        "params",
        "state",
        "strategies",
        "batch",
        "tables",
        "neighbours",
        "behaviours",
        "vocabulary",
    ):
        assert m in mods
    for m in ("api", "io", "sweep", "analysis", "plots", "replay", "progress", "bench"):
        assert m not in mods

    def changed(name, edit):
        p = pkg / f"{name}.py"
        old = p.read_text()
        p.write_text(edit(old))
        fingerprint._closure.cache_clear()
        try:
            return fingerprint.engine_source_hash(pkg) != base
        finally:
            p.write_text(old)
            fingerprint._closure.cache_clear()

    assert changed("contacts", lambda s: s.replace("import numpy as np", "import numpy as np\nX = 1", 1))
    assert changed("tables", lambda s: s + "\nY = 2\n")
    assert not changed("contacts", lambda s: s + "\n# a comment changes no number\n")
    assert not changed("analysis", lambda s: s + "\nZ = 3\n")
    # a new module the engine starts importing joins the hash
    (pkg / "walls.py").write_text("W = 1\n")
    assert changed(
        "engine", lambda s: s.replace("\nfrom . import ", "\nfrom . import walls\nfrom . import ", 1)
    )
    assert "walls" not in fingerprint.engine_modules(pkg)


def test_the_source_hash_reads_its_cache_by_content(tmp_path, monkeypatch):
    pkg = _copy_package(tmp_path)
    cache = pkg / "__pycache__" / fingerprint.CACHE
    fingerprint._closure.cache_clear()
    base = fingerprint.engine_source_hash(pkg)
    assert base == fingerprint.engine_source_hash()
    entries = json.loads(cache.read_text())
    assert sorted(k.split()[0] for k in entries) == fingerprint.engine_modules(pkg)

    # with the cache, no module is parsed, and the hash is the same
    def no_parse(*a, **k):
        raise AssertionError("parsed a cached module")

    fingerprint._closure.cache_clear()
    with monkeypatch.context() as m:
        m.setattr(fingerprint.ast, "parse", no_parse)
        assert fingerprint.engine_source_hash(pkg) == base
    # an edited module is parsed again (its entry is keyed by its bytes), and only it
    parsed = []
    real = fingerprint.ast.parse
    p = pkg / "contacts.py"
    p.write_text(p.read_text() + "\nX = 1\n")
    fingerprint._closure.cache_clear()
    with monkeypatch.context() as m:
        m.setattr(
            fingerprint.ast, "parse", lambda src, filename: parsed.append(filename) or real(src, filename)
        )
        assert fingerprint.engine_source_hash(pkg) != base
    assert parsed == [str(p)]
    assert len(json.loads(cache.read_text())) == len(entries)  # the old entry is gone
    # a damaged cache is not used, and a cache that cannot be written is not needed: the
    # digests are computed, the same
    p.write_text(p.read_text().replace("\nX = 1\n", ""))
    for bad in ("{not json", "[1, 2]", json.dumps({k: {"tree": 1} for k in entries})):
        cache.write_text(bad)
        fingerprint._closure.cache_clear()
        assert fingerprint.engine_source_hash(pkg) == base
    cache.unlink()

    def read_only(*a):
        raise PermissionError(13, "Permission denied")

    fingerprint._closure.cache_clear()
    with monkeypatch.context() as m:
        m.setattr(fingerprint.os, "replace", read_only)
        assert fingerprint.engine_source_hash(pkg) == base
    fingerprint._closure.cache_clear()
    assert not cache.exists() and not list(cache.parent.glob("*.tmp"))


def test_parts_and_tables_carry_the_fingerprint(reference, stopped):
    run = json.loads((stopped / io.RUN_STATE).read_text())
    for t in ALL:
        for k, p in io.part_files(stopped, t).items():
            tag = json.loads(pq.read_schema(p).metadata[b"swarmvec"])
            assert tag["run_id"] == run["run_id"] and tag["fingerprint"] == run["fingerprint"]
            assert tag["chunk"] == k and tag["rows"] == pq.ParquetFile(p).metadata.num_rows
    assert run["fingerprint_full"]["code"]["engine_source"] == fingerprint.engine_source_hash()
    m = json.loads((reference / "manifest.json").read_text())
    for t in ALL:
        tag = json.loads(pq.read_schema(reference / f"{t}.parquet").metadata[b"swarmvec"])
        assert tag["fingerprint"] == m["fingerprint"]
    assert m["engine_source"] == fingerprint.engine_source_hash()


def test_a_results_table_with_a_flipped_bit_is_an_error_not_a_number(reference, tmp_path):
    out = tmp_path / "run"
    shutil.copytree(reference, out)
    p = out / "trajectories.parquet"
    DAMAGE["bits flipped"](p, None)
    with pytest.raises(io.ResultsError, match="not a readable Parquet file"):
        io.read_table(p, "trajectories")


def test_a_run_that_reads_back_only_its_trials_writes_every_table(reference, tmp_path):
    # the command's read_back="trials": the Result holds the trials, the files all tables
    out = tmp_path / "run"
    res = execute(out, record="robots", read_back="trials")
    assert res.trajectories is None and res.robots is None
    assert "trajectory rows" not in repr(res) and "not read back" in repr(res)
    pd.testing.assert_frame_equal(res.trials, pd.read_parquet(reference / "trials.parquet"), check_exact=True)
    runs.assert_same_tables(out, reference, ALL)
    with pytest.raises(ValueError, match="read_back='some': 'all' or 'trials'"):
        execute(tmp_path / "other", read_back="some")
    assert not (tmp_path / "other").exists()
