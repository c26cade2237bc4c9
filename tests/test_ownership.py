"""One run per `out`: an exclusive lock held for the whole run, a second run refused at once
with one line (exit 75), and cleanup that removes only what the stopped run wrote - never
another run's results, never a directory it did not create, never other people's files."""

from __future__ import annotations

import json
import os
import signal
import time
from pathlib import Path

import pytest
import runs
from runs import (
    ARGS,
    N_TRIALS,
    assert_same_tables,
    command,
    execute,
    files,
    finished_files,
    interrupt_after,
    one_line,
)

from swarmvec import api, io
from swarmvec import sweep as sweep_cli


@pytest.fixture(scope="module")
def reference_seed9(tmp_path_factory):
    out = tmp_path_factory.mktemp("ref9") / "run"
    execute(out, seed=9)
    return out


def test_a_finished_run_leaves_only_its_results(reference):
    assert files(reference) == finished_files()  # no lock file, parts or run.json


@pytest.mark.parametrize(
    "second",
    [ARGS, [*runs.OVERRIDES, "trials=2", "seed=9", "quiet=true"]],
    ids=["same config", "another config"],
)
def test_a_second_run_on_a_busy_out_is_refused_at_once_in_one_line(reference, tmp_path, capsys, second):
    out = tmp_path / "run"
    seen = {}

    def hook(info):
        if "rc" not in seen:  # while the first run holds out, start another on it
            before = files(out)
            seen["rc"] = sweep_cli.main([*second, f"out={out}"])
            seen["err"] = capsys.readouterr().err
            seen["unchanged"] = files(out) == before

    execute(out, on_chunk=hook)
    assert seen["rc"] == sweep_cli.EXIT_BUSY == 75
    line = one_line(seen["err"])
    assert f"out={out}: another swarmvec run (pid {os.getpid()} since" in line
    assert "wait until it has finished (then the same command resumes it if it was stopped, " in line
    assert "or says it is finished)" in line and seen["unchanged"]  # it does not "find its results"
    assert_same_tables(out, reference)  # the first run was not disturbed
    assert files(out) == finished_files()


def test_the_lock_is_per_directory_not_per_process(tmp_path):
    """Two outs at once from one process are fine; the lock of a finished run is gone."""
    a, b = tmp_path / "a", tmp_path / "b"
    inner = {}

    def hook(info):
        if not inner:
            inner["res"] = execute(b)

    execute(a, on_chunk=hook)
    assert files(a) == finished_files() and files(b) == finished_files()


@pytest.mark.slow
def test_a_run_paused_while_another_arrives_then_finishes_alone(reference, tmp_path):
    """Real processes: A holds out (stopped with SIGSTOP mid-run), B with another config
    is refused with exit 75 and one line, A continues (SIGCONT) to the tables of an
    undisturbed run, and B's config is nowhere in out."""
    out = tmp_path / "run"
    a = command(*ARGS, f"out={out}")
    t0 = time.monotonic()
    while not (out / io.RUN_STATE).exists() and a.poll() is None and time.monotonic() - t0 < 120:
        time.sleep(0.005)
    a.send_signal(signal.SIGSTOP)
    try:
        b = command(*runs.OVERRIDES, "trials=2", "seed=9", "quiet=true", f"out={out}")
        _, err = b.communicate(timeout=120)
        assert b.returncode == 75, err
        assert "another swarmvec run (pid" in one_line(err)
    finally:
        a.send_signal(signal.SIGCONT)
    _, err = a.communicate(timeout=120)
    assert a.returncode == 0, err
    assert_same_tables(out, reference)
    m = json.loads((out / "manifest.json").read_text())
    assert m["master_seed"] == runs.SEED and files(out) == finished_files()


@pytest.mark.slow
def test_two_configs_started_together_on_one_out_leave_one_whole_run(reference, reference_seed9, tmp_path):
    """Started at the same moment, three times: exactly one run owns out and finishes; the
    other is refused in one line (busy, or - if it came after - already holds results);
    the manifest and every table are the winner's."""
    for k in range(3):
        out = tmp_path / f"run{k}"
        procs = {
            seed: command(*runs.OVERRIDES, "trials=2", f"seed={seed}", "quiet=true", f"out={out}")
            for seed in (runs.SEED, 9)
        }
        done = {seed: p.communicate(timeout=180) + (p.returncode,) for seed, p in procs.items()}
        rcs = sorted(rc for _, _, rc in done.values())
        assert rcs in ([0, 2], [0, 75]), done
        winner = next(seed for seed, (_, _, rc) in done.items() if rc == 0)
        loser = next(seed for seed in done if seed != winner)
        line = one_line(done[loser][1])
        assert "another swarmvec run" in line or "already holds results" in line
        m = json.loads((out / "manifest.json").read_text())
        assert m["master_seed"] == winner
        assert_same_tables(out, reference if winner == runs.SEED else reference_seed9)
        assert files(out) == finished_files()


# ------------------------------------------------------------------ cleanup of a stopped run


def test_a_stopped_run_never_removes_a_parent_holding_another_runs_results(tmp_path):
    """A creates parent/ and parent/a; while A runs, B writes its results to parent/b; A is
    stopped before it saved anything: A's own directory goes, parent/ and B stay."""
    parent = tmp_path / "parent"

    def hook(info):
        execute(parent / "b")  # another run, finished inside A's parent
        raise KeyboardInterrupt

    with pytest.raises(api.Interrupted) as e:
        execute(parent / "a", overrides=["sim.max_steps=3000"], on_chunk=hook)
    assert e.value.out is None and e.value.done == 0
    assert not (parent / "a").exists()
    assert files(parent / "b") == finished_files()


def test_a_stopped_run_leaves_files_it_did_not_write(tmp_path):
    out = tmp_path / "new"

    def hook(info):
        (out / "notes.txt").write_text("mine, not swarmvec's")
        raise KeyboardInterrupt

    with pytest.raises(api.Interrupted):
        execute(out, overrides=["sim.max_steps=3000"], on_chunk=hook)
    assert files(out) == ["notes.txt"]


def test_an_empty_existing_out_stopped_early_is_left_as_it_was(tmp_path, capsys, monkeypatch):
    """It says "nothing written", and nothing is: no run.json, no lock file, no parts."""
    out = tmp_path / "empty"
    out.mkdir()
    (out / ".keep").write_text("")  # a hidden file is not 'other files'

    def stopped(b, chunk_steps, progress):
        raise KeyboardInterrupt

    monkeypatch.setattr(api.B, "run", stopped)
    rc = sweep_cli.main([*ARGS, f"out={out}"])
    assert rc == 130
    assert one_line(capsys.readouterr().err) == "swarmvec.sweep: interrupted; nothing written"
    assert files(out) == [".keep"]


def test_stopped_after_the_manifest_it_says_finished_and_the_rerun_agrees(
    reference, tmp_path, capsys, monkeypatch
):
    """Interrupted after manifest.json was written (while deleting its parts): the run is
    complete, so the message must not say "resume"; the same command then says it already
    holds results, and the leftover parts are gone."""
    out = tmp_path / "run"
    real = io.drop_parts
    calls = []

    def interrupted(o):
        calls.append(o)
        if len(calls) == 1:
            raise KeyboardInterrupt
        return real(o)

    monkeypatch.setattr(io, "drop_parts", interrupted)
    rc = sweep_cli.main([*ARGS, f"out={out}"])
    line = one_line(capsys.readouterr().err)
    assert rc == 130 and "resume" not in line
    assert line == (
        f"swarmvec.sweep: interrupted after the run had finished: all {N_TRIALS} trials are in {out}"
    )
    assert (out / io.MANIFEST).exists()
    rc = sweep_cli.main([*ARGS, f"out={out}"])
    assert rc == 2 and "already holds results" in one_line(capsys.readouterr().err)
    assert_same_tables(out, reference)
    assert files(out) == finished_files()


def test_an_interrupted_run_keeps_its_parts_and_no_lock(tmp_path):
    out = tmp_path / "run"
    with pytest.raises(api.Interrupted) as e:
        execute(out, on_chunk=interrupt_after(1))
    assert e.value.out == out and e.value.done == 2
    names = files(out)
    assert io.RUN_STATE in names and ".swarmvec.lock" not in names
    assert not [n for n in names if ".tmp-" in n]


def test_claim_of_a_path_under_a_file_names_it(tmp_path):
    (tmp_path / "f").write_text("x")
    with pytest.raises(api.ConfigError, match="is a file"):
        execute(tmp_path / "f" / "run")
    assert files(tmp_path) == ["f"]


def test_the_unique_default_out_never_reuses_a_directory(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    os.makedirs("results")
    monkeypatch.setattr(sweep_cli, "default_out", lambda root="results": Path(root) / "sweep-x")
    (tmp_path / "results" / "sweep-x").mkdir()  # someone's empty directory
    assert sweep_cli.main(ARGS) == 0
    assert sweep_cli.main(ARGS) == 0
    assert sorted(os.listdir(tmp_path / "results")) == ["sweep-x", "sweep-x-2", "sweep-x-3"]
    assert os.listdir(tmp_path / "results" / "sweep-x") == []
