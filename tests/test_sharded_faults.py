"""A sharded run survives faults of real processes: a worker killed (kill -9) mid-run has
its shards redone elsewhere, nothing lost or twice; the driver killed (kill -9, SIGTERM)
takes its local workers with it, and the same command resumes to the tables of one batch."""

from __future__ import annotations

import json
import os
import shutil
import signal
import time
from pathlib import Path

import pandas as pd
import psutil
import pytest
import runs

import swarmvec
from swarmvec import analysis, api, cluster, io
from swarmvec.config import expand

# robots that only walk (no transport): every trial runs to its step cap, so shards take a
# steady, known time (~0.5 s for 8 trials on one core here)
WALK = ["strategy=random_walk", "n_robots=10", "sim.max_steps=8000,20000"]
TRIALS, SEED = 40, 6


@pytest.fixture(scope="module")
def walk_ref(tmp_path_factory):
    out = tmp_path_factory.mktemp("walkref") / "run"
    swarmvec.run(WALK, trials=TRIALS, seed=SEED, out=out)
    return out


def same_as(out, ref):
    for got, want in zip(analysis.load(out), analysis.load(ref)):
        pd.testing.assert_frame_equal(got, want, check_exact=True)
    t = analysis.load(out)[0]
    assert not t[["point", "trial"]].duplicated().any() and len(t) == 2 * TRIALS


@pytest.mark.slow
def test_a_worker_killed_mid_run_has_its_shards_redone(walk_ref, tmp_path):
    c = cluster.connect("local", workers=2)
    client = c.client
    killed: dict = {}
    writers: dict = {}

    def hook(info):
        writers[info["chunk"]] = info["worker"]
        if killed:
            return
        busy = {a: ks for a, ks in client.processing().items() if ks}
        addr = next(iter(busy))
        pid = client.run(os.getpid, workers=[addr])[addr]
        killed.update(addr=addr, pid=pid, keys=busy[addr])
        os.kill(pid, signal.SIGKILL)

    try:
        plan = expand(WALK)
        settings = api.settle(
            plan,
            {
                "trials": TRIALS,
                "seed": SEED,
                "out": str(tmp_path / "run"),
                "quiet": True,
                "cluster": client,
                "shard_trials": 8,
            },
        )
        res = api.execute(plan, settings, on_chunk=hook)
        after = dict(c.client.scheduler_info()["workers"])
    finally:
        c.close()
    assert killed and not psutil.pid_exists(killed["pid"])
    same_as(tmp_path / "run", walk_ref)
    # the shards it held were written later, by another worker (the nanny starts a new one)
    held = {f"{k.split('-')[2]}/{k.split('-')[3]}-{k.split('-')[4]}" for k in killed["keys"]}
    assert held and held <= set(writers)
    assert all(writers[k] != killed["addr"] for k in held)
    assert len(after) == 2 and killed["addr"] not in after
    assert res.manifest["n_trials"] == 2 * TRIALS


@pytest.mark.slow
def test_shards_kept_off_a_refused_worker_move_to_restarted_good_ones(walk_ref, tmp_path, capsys):
    """On a cluster not the run's own, a refused worker cannot be closed: the shards go to the
    good workers by address. When every good worker died, their restarts (new addresses) were
    never used and the run waited for ever; now the shards move to them (audit, 2026-12-17)."""
    import cluster_faults

    c = cluster.connect("local", workers=3)
    client = c.client
    addrs = sorted(client.scheduler_info()["workers"])
    bad, good = addrs[0], addrs[1:]
    client.run(cluster_faults.break_canary, workers=[bad])
    killed: list = []

    def hook(info):
        if killed:
            return
        pids = client.run(os.getpid, workers=good)
        killed.extend(pids.values())
        for pid in pids.values():
            os.kill(pid, signal.SIGKILL)

    try:
        plan = expand(WALK)
        given = {"trials": TRIALS, "seed": SEED, "out": str(tmp_path / "run"), "quiet": True}
        settings = api.settle(plan, {**given, "cluster": client, "shard_trials": 8})
        res = api.execute(plan, settings, on_chunk=hook)
    finally:
        client.run(cluster_faults.restore)
        c.close()
    assert len(killed) == 2 and not any(psutil.pid_exists(p) for p in killed)
    same_as(tmp_path / "run", walk_ref)
    workers = res.manifest["cluster"]["workers"]
    # the restarted workers were checked (their canary) and recorded
    assert len(workers) >= 4 and workers[bad]["digest"] == cluster_faults.WRONG
    assert [r.split(": ")[0] for r in res.manifest["cluster"]["refused_workers"]] == [bad]


# the command: more shards, so that a kill falls in the middle of the run
CMD = [
    *WALK,
    f"trials={TRIALS}",
    f"seed={SEED}",
    "quiet=true",
    "cluster=local",
    "workers=2",
    "shard_trials=4",
]


def _shards(out) -> int:
    return len(io.shard_files(out, "trials")) if out.exists() else 0


def _start_and_stop(out, sig, after_shards: int):
    p = runs.command(*CMD, f"out={out}")
    t0 = time.monotonic()
    while p.poll() is None and _shards(out) < after_shards and time.monotonic() - t0 < 240:
        time.sleep(0.02)
    assert p.poll() is None, p.communicate()[1][-2000:]
    kids = psutil.Process(p.pid).children(recursive=True)
    assert len(kids) >= 2  # the worker processes
    p.send_signal(sig)
    _, err = p.communicate(timeout=120)
    # the workers go with their driver
    gone, alive = psutil.wait_procs(kids, timeout=60)
    assert not alive, [k.pid for k in alive]
    return p.returncode, err


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM])
def test_a_killed_driver_is_resumed_by_the_same_command(walk_ref, tmp_path, sig):
    out = tmp_path / "run"
    rc, err = _start_and_stop(out, sig, 3)
    saved = io.count_saved(out)
    assert 0 < saved < 2 * TRIALS
    if sig == signal.SIGKILL:
        assert rc == -signal.SIGKILL
    else:
        assert rc == 143 and "Traceback" not in err
        line = runs.one_line(err)
        assert line == (
            f"swarmvec.sweep: SIGTERM; {saved} of {2 * TRIALS} trials are saved in "
            f"{out}; run the same command to resume"
        )
    assert (out / io.RUN_STATE).exists() and not (out / io.MANIFEST).exists()
    p = runs.command(*CMD, f"out={out}")
    stdout, err = p.communicate(timeout=300)
    assert p.returncode == 0, err
    assert "Traceback" not in err and err.strip() == "", err
    assert stdout.strip().splitlines()[-1].startswith(f"{2 * TRIALS - saved} trials computed in ")
    same_as(out, walk_ref)
    m = json.loads((out / "manifest.json").read_text())
    assert m["resumed_trials"] == saved and m["layout"] == "dataset"
    assert not list(out.rglob(".*tmp*")) and not (out / io.RUN_STATE).exists()


# ------------------------------------------------------------------ SLURM through dask-jobqueue

SBATCH = """#!/usr/bin/env bash
# a stand-in for SLURM's sbatch: runs the job script on this machine, in its own process
# group, and answers as sbatch does
set -e
script="${@: -1}"
copy="$FAKE_SLURM/job-$$.sh"
cp "$script" "$copy"
setsid bash "$copy" > "$FAKE_SLURM/job-$$.log" 2>&1 < /dev/null &
echo "$!" >> "$FAKE_SLURM/jobs"
echo "Submitted batch job $!"
"""
SCANCEL = """#!/usr/bin/env bash
# a stand-in for SLURM's scancel: ends the job's process group
for id in "$@"; do kill -TERM -- "-$id" 2>/dev/null || true; done
"""

# the one kernel left out of the node's cache below: the job compiles it and saves it there
# (it is called from Python, engine.scratch, so it is loaded or compiled on its own)
LEFT_OUT = "engine.interaction_radius-"


def _node_cache(tmp_path) -> Path:
    """Where the job's workers keep swarmvec's Numba cache: job_prologue's default under
    TMPDIR, in the directory Numba gives swarmvec's source there. Seeded with this process's
    compiled kernels, LEFT_OUT aside, as on a node that has run a shard before: the job's two
    workers then load the engine instead of each compiling it cold (2 x 60-115 s on this
    2-core machine, most of this test's time; a cold compile is compile_profile's and
    test_progress's). Stale or missing entries are compiled by the job as they would be."""
    from numba.core.caching import UserProvidedCacheLocator

    from swarmvec import engine

    node = tmp_path / f"numba-cache-{os.environ.get('USER', '')}"
    dest = node / UserProvidedCacheLocator.get_suitable_cache_subpath(engine.__file__)
    dest.mkdir(parents=True)
    for f in Path(engine._work.stats.cache_path).glob("*.nb[ic]"):
        if not f.name.startswith(LEFT_OUT):
            shutil.copy2(f, dest / f.name)
    return dest


@pytest.mark.slow
def test_cluster_slurm_runs_its_shards_in_batch_jobs(tmp_path, walk_ref):
    """cluster=slurm through dask-jobqueue, with sbatch and scancel standing in for SLURM's
    (they run the job script here): the job script one worker per core, one Numba thread
    each, the Numba cache on the node's disk; the tables are one batch's; the jobs are
    cancelled at the end."""
    fake = tmp_path / "slurm"
    (fake / "bin").mkdir(parents=True)
    for name, text in (("sbatch", SBATCH), ("scancel", SCANCEL)):
        (fake / "bin" / name).write_text(text)
        (fake / "bin" / name).chmod(0o755)
    env = dict(
        runs.env(),
        PATH=f"{fake / 'bin'}:{os.environ['PATH']}",
        FAKE_SLURM=str(fake),
        DASK_JOBQUEUE__SLURM__CORES="2",
        DASK_JOBQUEUE__SLURM__MEMORY="4GB",
        DASK_JOBQUEUE__SLURM__INTERFACE="lo",
        TMPDIR=str(tmp_path),
    )
    # the job script keeps a NUMBA_CACHE_DIR it is given (a developer's): test its default
    env.pop("NUMBA_CACHE_DIR", None)
    cache = _node_cache(tmp_path)
    import subprocess
    import sys

    out = tmp_path / "run"
    p = subprocess.run(
        [
            sys.executable,
            "-m",
            "swarmvec.sweep",
            *WALK,
            f"trials={TRIALS}",
            f"seed={SEED}",
            "quiet=true",
            "cluster=slurm",
            "workers=1",
            "shard_trials=8",
            f"out={out}",
        ],
        cwd=runs.ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert p.returncode == 0, p.stderr[-3000:]
    same_as(out, walk_ref)
    script = next(fake.glob("job-*.sh")).read_text()
    assert "--cpus-per-task=2" in script and "--nthreads 1" in script and "--nworkers 2" in script
    assert "export NUMBA_NUM_THREADS=1" in script and "numba-cache-" in script
    m = json.loads((out / "manifest.json").read_text())["cluster"]
    # the job's second worker may join after the first has run every shard
    assert m["kind"] == "slurm" and 1 <= len(m["workers"]) <= 2
    assert all(w["numba_threads"] == 1 and not w["hydra_imported"] for w in m["workers"].values())
    # the job's own cache directory: the kernel it compiled is saved there
    assert list(cache.glob(f"{LEFT_OUT}*.nbi")) and list(cache.glob(f"{LEFT_OUT}*.nbc"))
    # scancel ended the job: none of its processes is left
    jobs = [int(x) for x in (fake / "jobs").read_text().split()]
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and any(psutil.pid_exists(j) for j in jobs):
        time.sleep(0.2)
    assert not any(psutil.pid_exists(j) for j in jobs)
