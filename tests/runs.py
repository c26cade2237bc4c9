"""Small runs for the reliability tests (ownership of out, parts, faults, failures).

The scenario's three grid points stop at 25, 50 and 75 s of simulated time, so with the
default chunk of 2500 steps its trials finish in three different chunks: every table gets
three parts, and every kind of write happens more than once."""

from __future__ import annotations

import copy
import functools
import os
import subprocess
import sys
from pathlib import Path

import pandas as pd

from swarmvec import api
from swarmvec.config import expand

ROOT = Path(__file__).resolve().parent.parent
OVERRIDES = ["sim.max_steps=2500,5000,7500", "prey.x_m=9.0", "prey.y_m=4.0"]
TRIALS, SEED = 2, 4
N_TRIALS = 3 * TRIALS
ARGS = [*OVERRIDES, f"trials={TRIALS}", f"seed={SEED}", "quiet=true"]
TABLES = ("trials", "trajectories")


@functools.lru_cache(maxsize=16)
def _plan(overrides: tuple):
    return expand(list(overrides))


def execute(out, overrides=OVERRIDES, trials=TRIALS, seed=SEED, record=None, **kw):
    """api.execute of the scenario (what the command runs), into `out`. The grid is
    composed once per process (execute writes into its plan: a copy each time)."""
    plan = copy.deepcopy(_plan(tuple(overrides)))
    given = {
        "trials": trials,
        "seed": seed,
        "out": None if out is None else str(out),
        "quiet": True,
        "record": record,
    }
    return api.execute(plan, api.settle(plan, given), **kw)


def tables_of(out: Path, names=TABLES) -> dict:
    return {t: pd.read_parquet(Path(out) / f"{t}.parquet") for t in names}


def assert_same_tables(got: Path, want: Path, names=TABLES) -> None:
    """Bit for bit, every row once."""
    g, w = tables_of(got, names), tables_of(want, names)
    for t in names:
        pd.testing.assert_frame_equal(g[t], w[t], check_exact=True)
    assert not g["trials"][["point", "trial"]].duplicated().any()


def finished_files(names=TABLES) -> list[str]:
    return sorted(["config.yaml", "manifest.json", *[f"{t}.parquet" for t in names]])


def files(out: Path) -> list[str]:
    """Every file and directory under `out`, relative, sorted."""
    out = Path(out)
    return sorted(str(p.relative_to(out)) for p in out.rglob("*"))


def interrupt_after(n_parts: int):
    """An on_chunk hook raising KeyboardInterrupt once `n_parts` chunks wrote parts."""
    seen = []

    def hook(info):
        if info.get("new"):
            seen.append(info["chunk"])
            if len(seen) >= n_parts:
                raise KeyboardInterrupt

    return hook


def env() -> dict:
    return dict(os.environ, PYTHONPATH=str(ROOT), PYTHONUNBUFFERED="1")


def command(*args, cwd=None, **kw) -> subprocess.Popen:
    """`python -m swarmvec.sweep ARGS` as a real process."""
    return subprocess.Popen(
        [sys.executable, "-m", "swarmvec.sweep", *args],
        cwd=cwd or ROOT,
        env=env(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        **kw,
    )


def process(*argv: str, timeout: float = 300, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    """`python ARGV` as a real process (python -m swarmvec.X ..., python experiments/X.py ...),
    in `cwd` (the repository), its output captured."""
    return subprocess.run(
        [sys.executable, *argv],
        cwd=cwd,
        env=env(),
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def python(code: str, *args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    """`python -c CODE ARGS` as a real process, in the repository, its output captured."""
    return process("-c", code, *args, timeout=timeout)


def imported_at_exit(module: str, names: tuple[str, ...]) -> str:
    """Code for python(): `python -m MODULE ARGS`, printing on stderr at its exit which of
    the modules `names` it had imported ("imported: [...]", sorted)."""
    return (
        "import atexit, runpy, sys\n"
        f"atexit.register(lambda: print('imported:', sorted(m for m in {names!r} "
        "if m in sys.modules), file=sys.stderr))\n"
        f"sys.argv = [{module!r}, *sys.argv[1:]]\n"
        f"runpy.run_module({module!r}, run_name='__main__', alter_sys=True)\n"
    )


def one_line(err: str) -> str:
    """The single stderr line of a failed command (asserting there is exactly one)."""
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and "Traceback" not in err, err[-3000:]
    return lines[0]


def not_runs(run: Path, tmp_path: Path) -> list[tuple[Path, str]]:
    """(directory, what analysis says of it) for six that a reading command must refuse
    as analysis does: none there, an empty one, an interrupted copy of `run` (run.json,
    no manifest, robots not merged), a run stopped before its first saved trial
    (run.json alone: what a run compiling the engine has), a table of `run` given for the
    directory, and a directory inside a copy of `run` given for it."""
    import shutil

    (tmp_path / "empty").mkdir()
    stopped = tmp_path / "stopped"
    shutil.copytree(run, stopped)
    (stopped / "manifest.json").unlink()
    (stopped / "robots.parquet").unlink()
    (stopped / "run.json").write_text('{"n_trials": 8}')
    started = tmp_path / "started"
    started.mkdir()
    (started / "run.json").write_text('{"n_trials": 8}')
    whole = tmp_path / "whole"
    shutil.copytree(run, whole)
    (whole / "figures").mkdir(exist_ok=True)
    return [
        (tmp_path / "nope", "no such results directory"),
        (tmp_path / "empty", "not a swarmvec results directory"),
        (stopped, "an incomplete run ("),
        (started, "an incomplete run (0 of 8 trials done"),
        (run / "trials.parquet", f"{run / 'trials.parquet'}: a file; give the results directory ({run})"),
        (
            whole / "figures",
            f"{whole / 'figures'}: a directory inside a results directory; "
            f"give the results directory ({whole})",
        ),
    ]
