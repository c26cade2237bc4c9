"""Interruption without loss: trials are written in chunks (atomic part files) as they
finish; an interrupted run (Ctrl-C, SIGTERM, kill -9) resumed with the same command and
out gives the tables of an uninterrupted run, bit for bit, no row missing or twice."""

from __future__ import annotations

import _thread
import errno
import json
import os
import shlex
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pandas as pd
import pytest
from runs import interrupt_after

import swarmvec
from swarmvec import api, checkpoint, io
from swarmvec import sweep as sweep_cli
from swarmvec.config import ConfigError, expand
from swarmvec.errors import OutputError

ROOT = Path(__file__).resolve().parent.parent
# point 0 stops at 20 s, point 1 runs the thesis controller (transports end between ~150
# and 300 s): trials finish in many different chunks
OVERRIDES = ["sim.max_steps=2000,30000", "prey.x_m=9.0", "prey.y_m=4.0"]
TRIALS, SEED = 4, 3
TABLES = ("trials", "trajectories")


def tables_of(out: Path) -> dict:
    return {t: pd.read_parquet(out / f"{t}.parquet") for t in TABLES}


def assert_same_tables(got: Path | dict, want: Path | dict):
    got = tables_of(got) if isinstance(got, Path) else got
    want = tables_of(want) if isinstance(want, Path) else want
    for t in TABLES:
        pd.testing.assert_frame_equal(got[t], want[t], check_exact=True)
        assert not got[t].duplicated().any()
    ids = got["trials"][["point", "trial"]]
    assert not ids.duplicated().any()


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The uninterrupted run, written and in memory (no out)."""
    out = tmp_path_factory.mktemp("ref") / "run"
    swarmvec.run(OVERRIDES, trials=TRIALS, seed=SEED, out=out)
    t, tj = swarmvec.run(OVERRIDES, trials=TRIALS, seed=SEED)
    return out, {"trials": t, "trajectories": tj}


class Stop(Exception):
    pass


def execute(out, chunk_steps=1000, on_chunk=None, overrides=OVERRIDES, trials=TRIALS, seed=SEED):
    plan = expand(overrides)
    settings = api.settle(plan, {"trials": trials, "seed": seed, "out": str(out), "quiet": True})
    return api.execute(plan, settings, chunk_steps=chunk_steps, on_chunk=on_chunk)


def test_the_reference_has_trials_ending_in_several_chunks(reference):
    out, mem = reference
    steps = mem["trials"]["steps"]
    assert steps[mem["trials"]["point"] == 0].eq(2000).all()
    assert steps[mem["trials"]["point"] == 1].nunique() >= 2
    assert_same_tables(out, mem)  # writing in chunks == the tables built in one go
    m = json.loads((out / "manifest.json").read_text())
    assert m["n_trials"] == 2 * TRIALS and m["resumed_trials"] == 0
    assert sorted(os.listdir(out)) == [
        "config.yaml",
        "manifest.json",
        "trajectories.parquet",
        "trials.parquet",
    ]


def test_interrupted_in_process_then_resumed_equals_uninterrupted(reference, tmp_path):
    out = tmp_path / "run"
    with pytest.raises(api.Interrupted) as e:
        execute(out, on_chunk=interrupt_after(1))
    assert e.value.out == out and 0 < e.value.done < 2 * TRIALS
    assert (out / io.RUN_STATE).is_file() and not (out / io.MANIFEST).exists()
    assert io.count_saved(out) == e.value.done
    # a second interruption, later, then the rest
    with pytest.raises(api.Interrupted) as e2:
        execute(out, on_chunk=interrupt_after(1))
    assert e2.value.done > e.value.done
    res = execute(out)
    assert res.manifest["resumed_trials"] == e2.value.done
    assert_same_tables(out, reference[0])
    assert_same_tables({"trials": res.trials, "trajectories": res.trajectories}, reference[1])
    assert sorted(os.listdir(out)) == [
        "config.yaml",
        "manifest.json",
        "trajectories.parquet",
        "trials.parquet",
    ]


def test_a_different_chunk_size_on_resume_changes_nothing(reference, tmp_path):
    out = tmp_path / "run"
    with pytest.raises(api.Interrupted):
        execute(out, chunk_steps=700, on_chunk=interrupt_after(2))
    execute(out, chunk_steps=3100)
    assert_same_tables(out, reference[0])


def test_interruption_before_any_trial_finished_leaves_nothing(tmp_path):
    out = tmp_path / "run"

    def hook(info):
        raise KeyboardInterrupt

    with pytest.raises(api.Interrupted) as e:
        execute(out, on_chunk=hook)
    assert e.value.out is None and e.value.done == 0
    assert not out.exists()


def _slow_parts(monkeypatch, then):
    """io.write_part on the writer thread, slowed so that the engine's next chunk runs
    meanwhile; `then(k)` is called on that thread before part k's trials are written."""
    real = io.write_part
    threads = set()

    def write_part(out, table, k, *a, **kw):
        threads.add(threading.current_thread().name)
        if table == "trials":
            then(k)
            time.sleep(0.3)
        return real(out, table, k, *a, **kw)

    monkeypatch.setattr(io, "write_part", write_part)
    return threads


def test_ctrl_c_while_a_part_is_written_saves_that_part(reference, tmp_path, monkeypatch, fresh_signals):
    """The parts are written on a thread of their own while the next chunk runs: a Ctrl-C
    that reaches the main thread meanwhile still saves the part in flight, the count is
    what is on disk, and the same command finishes the run bit for bit."""
    out = tmp_path / "run"
    asked = []

    def then(k):
        if k == 1:  # Ctrl-C in the main thread, while this part is being written
            asked.append(k)
            _thread.interrupt_main()

    threads = _slow_parts(monkeypatch, then)
    with pytest.raises(api.Interrupted) as e:
        execute(out)
    monkeypatch.undo()
    assert asked == [1] and threads == {checkpoint.PARTS_THREAD}
    assert sorted(io.part_files(out, "trials")) == [0, 1]  # part 1 was in flight
    assert e.value.done == io.count_saved(out) > 0
    execute(out)
    assert_same_tables(out, reference[0])


def test_ctrl_c_while_a_part_is_handed_to_the_writer_still_saves_it(
    reference, tmp_path, monkeypatch, fresh_signals
):
    """A Ctrl-C that arrives while a chunk's part is handed to the writer's thread is held
    off until the hand-over is complete: the part is then written and waited for before the
    run counts what it saved and lets go of its out, never after."""
    out = tmp_path / "run"
    real_init = checkpoint.ChunkWriter.__init__
    handed = []

    def init(self, *a, **kw):
        real_init(self, *a, **kw)
        clear = self._idle.clear  # called once per hand-over, inside it

        def handing_over():
            handed.append(self.k)
            if self.k == 1:
                signal.raise_signal(signal.SIGINT)  # Ctrl-C, in the middle of the hand-over
            clear()

        self._idle.clear = handing_over

    monkeypatch.setattr(checkpoint.ChunkWriter, "__init__", init)
    with pytest.raises(api.Interrupted) as e:
        execute(out)
    monkeypatch.undo()
    assert handed == [0, 1]
    assert sorted(io.part_files(out, "trials")) == [0, 1]  # the part handed over is saved
    assert e.value.done == io.count_saved(out) > 0
    execute(out)
    assert_same_tables(out, reference[0])


def test_an_error_of_the_part_writer_is_the_runs_one_line_error(tmp_path, monkeypatch):
    """A full disk met by the writer thread stops the run at the next chunk with the
    one-line account of what is saved, as it did when parts were written in between."""
    out = tmp_path / "run"

    def then(k):
        if k == 1:
            raise OSError(errno.ENOSPC, "No space left on device")

    _slow_parts(monkeypatch, then)
    with pytest.raises(OutputError) as e:
        execute(out)
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith(f"out={out}: no space left on device")
    assert e.value.saved == io.count_saved(out) > 0
    assert f"{e.value.saved} of {2 * TRIALS} trials are saved" in msg


def test_a_kill_between_the_part_writes_of_a_chunk_is_repaired(reference, tmp_path):
    """Killed after a chunk's trajectories part, before its trials part: that chunk's
    trials are not finished, their stray trajectories part is dropped, they run again."""
    out = tmp_path / "run"
    with pytest.raises(api.Interrupted):
        execute(out, on_chunk=interrupt_after(2))
    last = max(io.part_files(out, "trials"))
    io.part_files(out, "trials")[last].unlink()
    (out / "trials.parts" / ".part-000099.parquet.tmp-1").write_bytes(b"half a file")
    execute(out)
    assert_same_tables(out, reference[0])


def test_a_kill_while_merging_is_resumed(reference, tmp_path):
    out = tmp_path / "run"
    with pytest.raises(api.Interrupted):
        execute(out, on_chunk=interrupt_after(1))

    real = io.merge_sorted
    calls = []

    def merge_then_die(o, table, keys, tag=None, kept=None, frame=True):
        calls.append(table)
        df = real(o, table, keys, tag, kept, frame)
        if table == "trials":
            raise KeyboardInterrupt  # trials.parquet written, trajectories not
        return df

    io.merge_sorted = merge_then_die
    try:
        with pytest.raises(api.Interrupted):
            execute(out)
    finally:
        io.merge_sorted = real
    assert (out / "trials.parquet").exists() and not (out / io.MANIFEST).exists()
    execute(out)
    assert_same_tables(out, reference[0])


def test_a_finished_out_is_not_resumed_but_refused(reference, tmp_path):
    out = reference[0]
    with pytest.raises(ConfigError, match="already holds results"):
        execute(out)


@pytest.mark.parametrize(
    "change,where",
    [
        (dict(seed=SEED + 1), "seed"),
        (dict(trials=TRIALS + 1), "trials"),
        (dict(overrides=OVERRIDES + ["prey_mass=4.5"]), "prey_mass"),
        (dict(overrides=["sim.max_steps=2000,30001", *OVERRIDES[1:]]), "max_steps"),
    ],
)
def test_resuming_with_another_config_is_a_one_line_error(tmp_path, change, where, capsys):
    out = tmp_path / "run"
    with pytest.raises(api.Interrupted):
        execute(out, on_chunk=interrupt_after(1))
    before = sorted(p.name for p in out.rglob("*"))
    with pytest.raises(ConfigError, match=f"different config .*{where}"):
        execute(out, **change)
    assert sorted(p.name for p in out.rglob("*")) == before
    # the command says so in one line, exit code 2
    kw = {"trials": TRIALS, "seed": SEED, "overrides": OVERRIDES, **change}
    rc = sweep_cli.main(
        [*kw["overrides"], f"trials={kw['trials']}", f"seed={kw['seed']}", f"out={out}", "quiet=true"]
    )
    err = capsys.readouterr().err
    assert rc == 2 and len(err.strip().splitlines()) == 1 and "different config" in err
    assert sorted(p.name for p in out.rglob("*")) == before


@pytest.mark.parametrize(
    "first,again",
    [
        (
            ["prey_mass=3,4.5", "recruit=on,off"],
            [["recruit=on,off", "prey_mass=3,4.5"], ["prey_mass=4.5,3", "recruit=on,off"]],
        ),
        (["recruit=off,on", "n_robots=range(3,5)"], [["n_robots=range(3,5)", "recruit=on,off"]]),
    ],
)
def test_resuming_with_the_grid_in_another_order_says_so_and_the_order_that_resumes(
    tmp_path, capsys, first, again
):
    """The grid points are numbered in the order the keys (and each key's values) are given:
    the same grid in another order is refused, in one line saying that the order is the only
    difference and giving the order that resumes, exit 2, nothing written; that order resumes."""
    out = tmp_path / "run"
    fast = ["sim.max_steps=10", "trials=1", "quiet=true", f"out={out}", f"seed={SEED}"]
    with pytest.raises(api.Interrupted):
        execute(out, on_chunk=interrupt_after(1), overrides=[*first, fast[0]], trials=1)
    before = sorted(p.name for p in out.rglob("*"))
    hint = f" or resume with {shlex.join(first)}"
    for grid in again:
        rc = sweep_cli.main([*grid, *fast])
        err = capsys.readouterr().err
        assert rc == 2 and len(err.strip().splitlines()) == 1, err
        assert "the same grid in another order" in err and err.rstrip().endswith(hint), err
        assert sorted(p.name for p in out.rglob("*")) == before
    # another seed as well: not only the order differs
    rc = sweep_cli.main([*again[0], *fast[:-1], f"seed={SEED + 1}"])
    err = capsys.readouterr().err
    assert rc == 2 and "different config (it differs in seed" in err and "another order" not in err, err
    assert sweep_cli.main([*first, *fast]) == 0
    assert "4 found already done in out (resumed)" in capsys.readouterr().out


def test_quiet_may_differ_on_resume(reference, tmp_path):
    out = tmp_path / "run"
    with pytest.raises(api.Interrupted):
        execute(out, on_chunk=interrupt_after(1))
    plan = expand(OVERRIDES)
    settings = api.settle(plan, {"trials": TRIALS, "seed": SEED, "out": str(out), "quiet": False})
    api.execute(plan, settings)
    assert_same_tables(out, reference[0])


def test_a_corrupt_run_json_is_a_clear_error(tmp_path):
    out = tmp_path / "run"
    with pytest.raises(api.Interrupted):
        execute(out, on_chunk=interrupt_after(1))
    (out / io.RUN_STATE).write_text("{not json")
    with pytest.raises(ConfigError, match="run.json is unreadable"):
        execute(out)


# ------------------------------------------------------------------ real processes, killed


def command(*args):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.Popen(
        [sys.executable, "-m", "swarmvec.sweep", *args],
        cwd=ROOT,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


# 30 trials per point: the second point runs for a few seconds of wall time after the first
# point's trials are written (at 20 s of simulated time)
KILL_OVERRIDES = ["sim.max_steps=2000,40000", "trials=30", "seed=9", "quiet=true"]


@pytest.fixture(scope="module")
def kill_reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("killref") / "run"
    rc = sweep_cli.main([*KILL_OVERRIDES, f"out={out}"])
    assert rc == 0
    return out


def n_parts(out: Path) -> int:
    return len(io.part_files(out, "trials"))


def run_until_parts(out: Path, parts: int, sig: int, timeout=120):
    """Start the command, send `sig` once `parts` trials parts exist; return (rc, err)."""
    p = command(*KILL_OVERRIDES, f"out={out}")
    t0 = time.monotonic()
    while p.poll() is None and n_parts(out) < parts and time.monotonic() - t0 < timeout:
        time.sleep(0.01)
    assert p.poll() is None, f"finished before the kill: {p.communicate()[1][-2000:]}"
    p.send_signal(sig)
    _, err = p.communicate(timeout=timeout)
    return p.returncode, err


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL])
def test_killed_command_resumes_to_the_uninterrupted_tables(kill_reference, tmp_path, sig):
    out = tmp_path / "run"
    kills = 0
    for parts in (1, 3):  # killed twice: after the first chunk, then later
        if n_parts(out) >= parts if out.exists() else False:
            continue
        rc, err = run_until_parts(out, parts, sig)
        kills += 1
        if sig == signal.SIGTERM:
            assert rc == 128 + signal.SIGTERM, err
            line = err.strip().splitlines()[-1]
            assert "SIGTERM" in line and "trials are saved in" in line and "Traceback" not in err
        else:
            assert rc == -signal.SIGKILL
        assert (out / io.RUN_STATE).is_file() and not (out / io.MANIFEST).exists()
    assert kills == 2
    p = command(*KILL_OVERRIDES, f"out={out}")
    out_text, err = p.communicate(timeout=300)
    assert p.returncode == 0, err
    assert_same_tables(out, kill_reference)
    m = json.loads((out / "manifest.json").read_text())
    assert m["resumed_trials"] > 0 and m["n_trials"] == 60
    assert not list(out.rglob(".*tmp*")) and not list(out.glob("*.parts"))
