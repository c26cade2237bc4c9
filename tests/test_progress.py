"""Progress is never silent unless quiet: a ticking bar on a terminal (also while the engine
compiles), plain lines at a bounded rate otherwise, a one-time line when the engine is
about to be compiled; and the sweep, plots and replay commands show it."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from swarmvec import params as P
from swarmvec import progress
from swarmvec.progress import Frames, Progress

ROOT = Path(__file__).resolve().parent.parent


class FakeFile:
    def __init__(self, tty: bool):
        self.text = ""
        self.tty = tty

    def isatty(self):
        return self.tty

    def write(self, s):
        self.text += s

    def flush(self):
        pass


def fake_batch(done):
    from types import SimpleNamespace

    return SimpleNamespace(state=SimpleNamespace(done=np.array(done)))


def phys(max_steps=50_000):
    ph = np.zeros(1, P.POINT)
    ph["sim"]["dt_s"], ph["sim"]["max_steps"] = 0.01, max_steps
    return ph


@pytest.fixture
def warm(monkeypatch):
    monkeypatch.setattr(progress, "engine_needs_compiling", lambda: False)


def test_the_bar_shows_trials_done_simulated_time_and_eta(warm):
    tty = FakeFile(True)
    with Progress(4, phys(), quiet=False, file=tty) as prog:
        prog(fake_batch([False] * 4), 1000)
        prog(fake_batch([True, False, False, False]), 2000)
    last = tty.text.replace("\r", "\n").strip().splitlines()[-1]
    assert "1/4 trials" in last and "sim 20/500 s" in last and "ETA <" in last


def test_a_run_capped_under_10_s_shows_its_simulated_time_in_hundredths(warm):
    """sim.max_steps=10 read "sim 0/0 s": whole seconds of a 0.1 s cap."""
    tty = FakeFile(True)
    with Progress(2, phys(10), quiet=False, file=tty) as prog:
        prog(fake_batch([False, False]), 5)
    last = tty.text.replace("\r", "\n").strip().splitlines()[-1]
    assert "sim 0.05/0.10 s" in last, last


def test_the_bar_keeps_ticking_while_no_chunk_has_finished(warm):
    """Before the first callback (the compile), the heartbeat refreshes the elapsed time."""
    tty = FakeFile(True)
    with Progress(2, phys(), quiet=False, file=tty):
        time.sleep(2.5)  # the GIL is free, as during Numba's compile
    frames = [f for f in tty.text.replace("\r", "\n").splitlines() if "trials" in f]
    assert any("00:02" in f for f in frames), frames


def test_quiet_is_silent(warm):
    f = FakeFile(True)
    with Progress(2, phys(1000), quiet=True, file=f) as prog:
        prog(fake_batch([True, True]), 1000)
    assert f.text == ""


def test_not_a_terminal_gives_plain_lines_at_a_bounded_rate(warm):
    f = FakeFile(False)
    with Progress(40, phys(), quiet=False, file=f, every_s=0.3) as prog:
        t0 = time.perf_counter()
        for k in range(40):  # 40 chunks within ~1.2 s
            prog(fake_batch([True] * k + [False] * (40 - k)), 100 * (k + 1))
            time.sleep(0.03)
        wall = time.perf_counter() - t0
        prog(fake_batch([True] * 40), 4100)
    lines = f.text.splitlines()
    assert "\r" not in f.text and all(ln.startswith("swarmvec: running: ") for ln in lines)
    assert lines[0].startswith("swarmvec: running: 0/40 trials (0%)")
    assert lines[-1].startswith("swarmvec: running: 40/40 trials (100%)")
    # one at the start, one at the end, and at most one per every_s in between
    assert 3 <= len(lines) <= 2 + wall / 0.3 + 1, lines
    assert any("sim " in ln and "ETA <" in ln for ln in lines[1:-1])


def test_not_a_terminal_keeps_reporting_while_nothing_finishes(warm):
    f = FakeFile(False)
    with Progress(3, phys(), quiet=False, file=f, every_s=0.5):
        time.sleep(2.2)
    lines = f.text.splitlines()
    assert len(lines) >= 4, lines  # start, heartbeats at ~1 s and ~2 s, where it stopped
    assert all("0/3 trials" in ln for ln in lines)


@pytest.mark.parametrize("cold", [True, False])
def test_a_one_time_line_says_the_engine_is_being_compiled(monkeypatch, cold):
    monkeypatch.setattr(progress, "engine_needs_compiling", lambda: cold)
    for tty in (True, False):
        f = FakeFile(tty)
        with Progress(2, phys(), quiet=False, file=f) as prog:
            prog(fake_batch([True, True]), 1000)
        assert (f.text.count("compiling the engine (once, 15-30 s on a quiet machine") == 1) == cold
        assert f.text.startswith("swarmvec: compiling the engine") == cold
        f = FakeFile(tty)
        with Progress(2, phys(), quiet=True, file=f):
            pass
        assert f.text == ""


def test_no_compile_line_for_a_resumed_run_with_nothing_left(monkeypatch):
    monkeypatch.setattr(progress, "engine_needs_compiling", lambda: True)
    f = FakeFile(False)
    with Progress(2, phys(), quiet=False, file=f, already=2):
        pass
    assert "compiling" not in f.text and "2/2 trials" in f.text


def test_frames_progress(warm):
    f = FakeFile(False)
    with Frames(5, "rendering test.mp4", file=f, every_s=100) as fr:
        for k in range(1, 6):
            fr.update(k)
    lines = f.text.splitlines()
    assert lines == [lines[0], lines[-1]] and "rendering test.mp4: 0/5 frames" in lines[0]
    assert "5/5 frames (100%)" in lines[-1]


def test_engine_needs_compiling_reads_numbas_cache(tmp_path):
    """In fresh processes: True with an empty cache directory; False once the engine has
    run (in that process) and in a new process that finds Numba's cache. The default cache
    is used for the run, so this costs no compile the rest of the suite does not need."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    check = "from swarmvec import progress; print(progress.engine_needs_compiling())"
    run = (
        "from swarmvec import batch, config, progress;"
        "b = batch.make_batch([config.compose_one(['sim.max_steps=2'])], 1, 0);"
        "batch.run(b); print(progress.engine_needs_compiling())"
    )
    cold = subprocess.run(
        [sys.executable, "-c", check],
        capture_output=True,
        text=True,
        timeout=300,
        env={**env, "NUMBA_CACHE_DIR": str(tmp_path)},
    )
    outs = [
        subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=900)
        for code in (run, check)
    ]
    assert [o.stdout.split() for o in [cold, *outs]] == [["True"], ["False"], ["False"]], [
        o.stderr[-500:] for o in [cold, *outs]
    ]


def test_the_sweep_reports_progress_into_a_pipe(tmp_path):
    """stderr not a terminal (tee, nohup, CI): plain lines, the last at 100 %."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    p = subprocess.run(
        [sys.executable, "-m", "swarmvec.sweep", "sim.max_steps=300", "trials=2", f"out={tmp_path / 'o'}"],
        env=env,
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert p.returncode == 0, p.stderr
    lines = p.stderr.splitlines()
    assert "\r" not in p.stderr and lines and all(ln.startswith("swarmvec: ") for ln in lines)
    assert lines[-1].startswith("swarmvec: running: 2/2 trials (100%)"), lines
