"""Sharded runs on Dask (swarmvec.sharded): the trials as shards (grid point, trial range)
on a local cluster of 2 worker processes give the tables of one batch, bit for bit; the
dataset they write is read by analysis as one table; workers never import Hydra; a worker
whose canary differs is refused before its results are used; a shard that fails is retried,
then reported, never half-written; an interrupted run resumes, skipping the shards on disk.
The faults with real processes (a worker killed, the driver killed) are in
test_sharded_faults.py."""

from __future__ import annotations

import json
import os
import socket

import cluster_faults
import numpy as np
import pandas as pd
import pytest
import runs
from runs import one_line

import swarmvec
from swarmvec import analysis, api, cluster, io, shard, sharded
from swarmvec.config import ConfigError, check_placement, expand
from swarmvec.errors import ClusterError, ShardsFailed

# three grid points ending at 10, 20 and 30 s; 5 trials each in shards of 2, 2 and 1
OVERRIDES = runs.OVERRIDES
TRIALS, SEED = 5, 4
ALL = ("trials", "trajectories", "robots")


@pytest.fixture(scope="module")
def local2():
    """A local cluster of 2 worker processes x 1 thread (what cluster=local workers=2
    makes), shared by the tests of this module."""
    c = cluster.connect("local", workers=2)
    yield c.client
    c.client.run(cluster_faults.restore)
    c.close()


@pytest.fixture(scope="module")
def batch_ref(tmp_path_factory):
    """The one-batch run of the scenario, with robots."""
    out = tmp_path_factory.mktemp("batch") / "run"
    swarmvec.run(OVERRIDES, trials=TRIALS, seed=SEED, out=out, record="robots")
    return out


def sharded_run(out, client, shard_trials=2, on_chunk=None, **kw):
    plan = expand(OVERRIDES)
    given = {
        "trials": TRIALS,
        "seed": SEED,
        "out": None if out is None else str(out),
        "quiet": True,
        "record": "robots",
        "cluster": client,
        "shard_trials": shard_trials,
    }
    given.update(kw)
    return api.execute(plan, api.settle(plan, given), on_chunk=on_chunk)


def frames(out) -> dict:
    t, tj = analysis.load(out)
    return {"trials": t, "trajectories": tj, "robots": analysis.load_robots(out)}


def assert_same(got: dict, want: dict) -> None:
    for t in ALL:
        assert list(got[t].columns) == list(want[t].columns), t
        assert got[t].dtypes.equals(want[t].dtypes), t
        pd.testing.assert_frame_equal(got[t], want[t], check_exact=True)
    assert not got["trials"][["point", "trial"]].duplicated().any()


def test_a_sharded_run_equals_one_batch_bit_for_bit(local2, batch_ref, tmp_path):
    out = tmp_path / "run"
    res = sharded_run(out, local2)
    assert_same(frames(out), frames(batch_ref))
    # the Result holds the same tables
    pd.testing.assert_frame_equal(res.trials, frames(batch_ref)["trials"], check_exact=True)
    pd.testing.assert_frame_equal(res.robots, frames(batch_ref)["robots"], check_exact=True)
    # the layout: a dataset per table, partitioned by grid point, 3 shards per point
    assert sorted(os.listdir(out)) == ["config.yaml", "manifest.json", "robots", "trajectories", "trials"]
    assert sorted(os.listdir(out / "trials")) == ["point=0", "point=1", "point=2"]
    assert sorted(os.listdir(out / "trials" / "point=1")) == [
        "000000-000002.parquet",
        "000002-000004.parquet",
        "000004-000005.parquet",
    ]
    m = json.loads((out / "manifest.json").read_text())
    assert m["layout"] == "dataset" and m["n_trials"] == 3 * TRIALS
    assert m["cluster"]["shards_computed"] == 9 and m["cluster"]["shard_trials"] == 2
    assert m["files"] == {"trials": "trials/", "trajectories": "trajectories/", "robots": "robots/"}
    # plain pandas reads a partition directory too (the point as a category, from the path)
    plain = pd.read_parquet(out / "trials")
    assert sorted(plain["point"].astype(int).unique()) == [0, 1, 2] and len(plain) == 15


def test_a_grid_of_strategies_sharded_equals_one_batch_bit_for_bit(local2, tmp_path):
    """Each shard is one point's batch and writes the occ_<state> columns of that point's
    strategy only; read back, the dataset has every point's, later strategies' states after
    and 0 where a strategy lacks one, as one batch writes them (pyarrow's dataset alone
    would take the first file's columns and drop the rest)."""
    ov = ["strategy=thesis,stagnation,occlusion", "sim.max_steps=2000", "prey.x_m=9.0", "prey.y_m=4.0"]
    ref = tmp_path / "batch"
    swarmvec.run(ov, trials=3, seed=SEED, out=ref)
    out = tmp_path / "run"
    plan = expand(ov)
    given = {"trials": 3, "seed": SEED, "out": str(out), "quiet": True, "cluster": local2, "shard_trials": 2}
    api.execute(plan, api.settle(plan, given))
    got, want = analysis.load(out)[0], analysis.load(ref)[0]
    # the stagnation strategy's recovery states, absent from the thesis's and the occlusion's;
    # the thesis's recruitment wait, absent from the occlusion's
    assert {"occ_realign", "occ_reposition", "occ_wait"} <= set(got.columns)
    assert (got.loc[got.point != 1, ["occ_realign", "occ_reposition"]] == 0.0).all().all()
    assert (got.loc[got.point == 2, "occ_wait"] == 0.0).all()
    assert list(got.columns) == list(want.columns)
    pd.testing.assert_frame_equal(got, want, check_exact=True)


def test_the_workers_spawned_one_numba_thread_each_and_never_imported_hydra(local2, tmp_path):
    out = tmp_path / "run"
    sharded_run(out, local2)
    reps = json.loads((out / "manifest.json").read_text())["cluster"]["workers"]
    assert len(reps) == 2
    for rep in reps.values():
        assert rep["hydra_imported"] is False
        assert rep["numba_threads"] == 1 and rep["threading_layer"] in ("omp", "tbb")
    now = local2.run(lambda: __import__("sys").modules.get("hydra") is None)
    assert all(now.values())
    # and the processes are spawned children, not forks of the driver
    methods = local2.run(lambda: __import__("multiprocessing").get_start_method(allow_none=True))
    assert set(methods.values()) <= {"spawn", None}


def test_without_out_the_dataset_is_temporary(local2, batch_ref, tmp_path, monkeypatch):
    monkeypatch.setenv("TMPDIR", str(tmp_path))
    import tempfile

    monkeypatch.setattr(tempfile, "tempdir", None)
    res = sharded_run(None, local2, shard_trials=3)
    assert res.out is None and os.listdir(tmp_path) == []
    pd.testing.assert_frame_equal(res.trajectories, frames(batch_ref)["trajectories"], check_exact=True)


def test_shard_plans_cover_every_missing_trial_once():
    assert sharded.plan_shards(2, 5, 2, set()) == [
        (0, 0, 2),
        (0, 2, 4),
        (0, 4, 5),
        (1, 0, 2),
        (1, 2, 4),
        (1, 4, 5),
    ]
    done = {(0, 1), (0, 2), (1, 0), (1, 1), (1, 2), (1, 3), (1, 4)}
    assert sharded.plan_shards(2, 5, 2, done) == [(0, 0, 1), (0, 3, 5)]
    # the default size: ~8 shards per worker over the grid, at most MAX_SHARD_TRIALS
    assert sharded.default_shard_trials(50, 4, 2) == 13
    assert sharded.default_shard_trials(2500, 4, 2) == sharded.MAX_SHARD_TRIALS
    assert sharded.default_shard_trials(3, 100, 2) == 3


# ------------------------------------------------------------------ the canary


def test_a_worker_with_another_canary_digest_is_refused(local2, batch_ref, tmp_path, capsys):
    """One of the two workers computes other numbers (an injected digest): it is named in
    one line and refused before any of its shards is used; the other worker runs them all,
    and the tables are still the batch's."""
    addrs = sorted(local2.scheduler_info()["workers"])
    bad = addrs[0]
    local2.run(cluster_faults.break_canary, workers=[bad])
    try:
        out = tmp_path / "run"
        sharded_run(out, local2)
    finally:
        local2.run(cluster_faults.restore)
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if "refused worker" in ln]
    assert len(lines) == 1 and bad in lines[0] and "canary" in lines[0] and "0000000000000000" in lines[0]
    assert_same(frames(out), frames(batch_ref))
    m = json.loads((out / "manifest.json").read_text())
    assert [r.split(": ")[0] for r in m["cluster"]["refused_workers"]] == [bad]
    assert m["cluster"]["workers"][bad]["digest"] == cluster_faults.WRONG
    assert m["cluster"]["workers"][addrs[1]]["digest"] == m["canary_digest"]


def test_when_every_worker_is_refused_nothing_is_written(local2, tmp_path, capsys):
    local2.run(cluster_faults.break_canary)
    try:
        out = tmp_path / "run"
        with pytest.raises(ClusterError, match="no worker of the cluster .* computes this machine's numbers"):
            sharded_run(out, local2)
    finally:
        local2.run(cluster_faults.restore)
    assert not out.exists()


def test_a_shard_is_checked_against_the_canary_before_it_runs(batch_ref):
    """The guard in every task: a worker whose digest differs (here: a wrong expected one)
    raises CanaryMismatch before computing anything."""
    import pickle

    plan = expand(OVERRIDES)
    cfg = plan.points[0].config
    grid = {c: cfg[c] if c not in plan.points[0].grid else plan.points[0].grid[c] for c in plan.columns}
    import pyarrow as pa

    schema = pa.Schema.from_pandas(pd.DataFrame([grid]), preserve_index=False)
    canary = shard.Canary("k-test", cfg, grid, schema, SEED)
    spec = shard.Spec(0, 0, 1, cfg, grid, schema, SEED, False)
    right = shard.canary_digest(canary)
    with pytest.raises(shard.CanaryMismatch) as e:
        shard.run(spec, canary, "f" * 64)
    assert e.value.got == right and "not the driver's" in str(e.value)
    back = pickle.loads(pickle.dumps(e.value))
    assert (back.worker, back.got, back.want) == (e.value.worker, right, "f" * 64)
    got = shard.run(spec, canary, right)["tables"]["trials"].to_pandas()
    want = frames(batch_ref)["trials"].query("point == 0 and trial == 0").reset_index(drop=True)
    pd.testing.assert_frame_equal(got, want, check_exact=True)


# ------------------------------------------------------------------ failures and resume


def test_a_failing_shard_is_retried_then_reported_and_the_rest_is_kept(local2, batch_ref, tmp_path):
    local2.run(cluster_faults.fail_point, 1)
    out = tmp_path / "run"
    try:
        with pytest.raises(ShardsFailed) as e:
            sharded_run(out, local2)
    finally:
        local2.run(cluster_faults.restore)
    msg = str(e.value)
    assert "\n" not in msg and "3 shards failed on the workers after 3 tries (point 1" in msg
    assert "injected failure at point 1" in msg and "10 of 15 trials are saved" in msg
    assert e.value.saved == 10 == io.count_saved(out)
    # nothing of point 1 is there, not even half a shard
    assert not (out / "trials" / "point=1").exists() or not os.listdir(out / "trials" / "point=1")
    for t in ALL:
        assert not list((out / t).glob("point=1/*.parquet"))
    res = sharded_run(out, local2)
    assert res.manifest["resumed_trials"] == 10
    assert_same(frames(out), frames(batch_ref))


def test_an_interrupted_sharded_run_resumes_skipping_the_shards_on_disk(local2, batch_ref, tmp_path):
    out = tmp_path / "run"
    with pytest.raises(api.Interrupted) as e:
        sharded_run(out, local2, on_chunk=runs.interrupt_after(4))
    done = e.value.done
    assert e.value.out == out and 4 <= done < 15 and io.count_saved(out) == done
    assert (out / io.RUN_STATE).is_file() and not (out / io.MANIFEST).exists()
    with pytest.raises(io.ResultsError, match=f"incomplete run \\({done} of 15"):
        analysis.load(out)
    # a damaged shard on disk costs that shard alone
    # (a shard whose trials file, its commit, is on disk: one interrupted between its
    # trajectories and its trials file is not a saved shard)
    victim = next(
        v
        for v in sorted((out / "trajectories").glob("point=*/*.parquet"))
        if (out / "trials" / v.parent.name / v.name).exists()
    )
    rows = len(pd.read_parquet(out / "trials" / victim.parent.name / victim.name))
    victim.write_bytes(victim.read_bytes()[:100])
    res = sharded_run(out, local2, shard_trials=3)  # another shard size changes nothing
    m = res.manifest
    assert len(m["rejected_parts"]) == 1 and "unreadable" in m["rejected_parts"][0]
    assert m["resumed_trials"] == done - rows
    assert_same(frames(out), frames(batch_ref))
    assert not (out / io.RUN_STATE).exists() and not list(out.rglob(".*tmp*"))


def test_the_layouts_do_not_resume_each_other(local2, tmp_path):
    out = tmp_path / "sharded"
    with pytest.raises(api.Interrupted):
        sharded_run(out, local2, on_chunk=runs.interrupt_after(1))
    with pytest.raises(ConfigError, match="interrupted sharded run .*resume it with cluster="):
        runs.execute(out, overrides=OVERRIDES, trials=TRIALS, seed=SEED, record="robots")
    out = tmp_path / "single"
    with pytest.raises(api.Interrupted):
        runs.execute(
            out,
            overrides=OVERRIDES,
            trials=TRIALS,
            seed=SEED,
            record="robots",
            on_chunk=runs.interrupt_after(1),
        )
    with pytest.raises(ConfigError, match="interrupted one-process run; resume it without cluster="):
        sharded_run(out, local2)


def test_a_different_config_on_resume_is_refused(local2, tmp_path):
    out = tmp_path / "run"
    with pytest.raises(api.Interrupted):
        sharded_run(out, local2, on_chunk=runs.interrupt_after(1))
    with pytest.raises(ConfigError, match="different config .*seed"):
        sharded_run(out, local2, seed=SEED + 1)


# ------------------------------------------------------------------ the command's settings


@pytest.mark.parametrize(
    "args,code,fragment",
    [
        (["cluster=mars"], 2, "cluster=mars: must be local, tcp://HOST:PORT"),
        (["workers=2"], 2, "workers=2: applies only to a sharded run"),
        (["cluster=local", "workers=0"], 2, "workers=0: must be a whole number >= 1"),
        (["cluster=local", "shard_trials=-1"], 2, "shard_trials=-1: must be a whole number >= 1"),
        (["cluster=tcp://127.0.0.1:9", "workers=3"], 2, "workers=3: a running scheduler"),
        (["-m", "cluster=local"], 2, "cluster=: -m and cluster= are two ways"),
        (["cluster=tcp://127.0.0.1:9"], 69, "cluster=tcp://127.0.0.1:9: no Dask scheduler answers"),
        (["cluster=tcp://nohost"], 2, "cluster=tcp://nohost: give tcp://HOST:PORT with PORT in 1..65535"),
        (["cluster=tcp://127.0.0.1:abc"], 2, "cluster=tcp://127.0.0.1:abc: give tcp://HOST:PORT with PORT"),
        (["cluster=tcp://127.0.0.1:99999"], 2, "cluster=tcp://127.0.0.1:99999: give tcp://HOST:PORT with"),
    ],
)
def test_bad_cluster_settings_are_one_line(tmp_path, args, code, fragment, monkeypatch):
    out = tmp_path / "o"
    # no scheduler at port 9: Dask's connect timeout (30 s by default) set short, as a user can
    monkeypatch.setenv("DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT", "3s")
    p = runs.command(*runs.ARGS, *args, f"out={out}")
    _, err = p.communicate(timeout=300)
    assert p.returncode == code, err
    assert fragment in one_line(err)
    assert not out.exists()


@pytest.mark.parametrize(
    "address", ["tcp://nohost", "tcp://:8786", "tcp://h:0", "tcp://::1:8786", "tcp://[::1]"]
)
def test_a_malformed_scheduler_address_is_a_config_error_from_python(address, tmp_path):
    """Dask's parse of it was a ValueError (a bug in swarmvec, the command said), after out was claimed."""
    out = tmp_path / "o"
    with pytest.raises(ConfigError, match=r"give tcp://HOST:PORT with PORT in 1\.\.65535"):
        swarmvec.run(OVERRIDES, trials=1, out=out, cluster=address)
    assert not out.exists()


@pytest.mark.parametrize("address", ["tcp://127.0.0.1:8786", "tcp://sched.example:1", "tcp://[::1]:65535"])
def test_a_scheduler_address_with_host_and_port_is_taken(address):
    check_placement({"cluster": address})


@pytest.mark.slow
def test_a_local_cluster_beside_another_says_nothing_on_stderr(tmp_path):
    """Dask's scheduler starts an HTTP server (health, metrics) even without a dashboard, on
    8787 unless told: a run beside another cluster (here: the port held) took another port
    and printed Dask's 4-line warning in front of the run's own output."""
    held = socket.socket()
    try:
        held.bind(("127.0.0.1", 8787))
        held.listen()
    except OSError:
        pass  # something else has it: the port is taken either way
    try:
        out = tmp_path / "run"
        p = runs.command(*runs.ARGS, "cluster=local", "workers=2", f"out={out}")
        _, err = p.communicate(timeout=300)
    finally:
        held.close()
    assert p.returncode == 0 and err == "", err
    assert io.count_saved(out) == len(runs.expand(runs.OVERRIDES).points) * runs.TRIALS


def test_the_grid_schema_keeps_a_points_types():
    """A grid column whose value at one point alone would be typed otherwise (an int where
    the grid has floats) is cast to the grid's type."""
    import pyarrow as pa

    at = pa.table({"point": [0], "x": pa.array([3], pa.int64())})
    out = shard.cast_grid(at, pa.schema([("x", pa.float64())]))
    assert out.schema.field("x").type == pa.float64() and out.column("x").to_pylist() == [3.0]
    assert np.array_equal(out.column("point").to_numpy(), [0])


def test_connecting_keeps_the_commands_signal_handlers(monkeypatch):
    """A jobqueue cluster (cluster=slurm without sbatch) put a SIGINT handler of its own that
    made Ctrl-C, while the run waited for its first worker, a silent exit 0 (SystemExit); the
    command's handlers are put back after connecting."""
    import signal

    def ours(signum, frame):
        raise KeyboardInterrupt

    def connect_that_takes_the_signals(spec, workers):
        signal.signal(signal.SIGINT, lambda *a: (_ for _ in ()).throw(SystemExit()))
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        return "a cluster"

    before = {s: signal.signal(s, ours) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        monkeypatch.setattr(cluster, "_connect", connect_that_takes_the_signals)
        assert cluster.connect("slurm") == "a cluster"
        assert signal.getsignal(signal.SIGINT) is ours and signal.getsignal(signal.SIGTERM) is ours
    finally:
        for s, h in before.items():
            signal.signal(s, h)
