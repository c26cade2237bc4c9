"""Throughput benchmark of the batch engine on the full thesis scenario, and its CI check.

    python -m swarmvec.bench [trials=256] [steps=2000] [threads=N] [reps=5] [seed=0] [start=0]
                             [--out FILE] [--ci] [--baseline FILE] [--write-baseline FILE]
    python -m swarmvec.bench job ...  |  python -m swarmvec.bench sidebyside ...   (--help: theirs)
    python -m swarmvec.bench --version   (swarmvec's version, git commit and libraries)

A `trials=` whose batches would not fit in the memory available (limits.check_engine) is
refused in one line, exit 2, before anything is allocated.

start=S first advances every trial S steps untimed (start=6000: 60 s in, most robots at
the prey and pushing, the costlier phase: contacts, camera LEDs, IR and bumpers all busy).

Scenario: the composed default config (conf/) with prey_mass=3, recruit=true, n_robots=5,
the thesis controller. `sim.max_steps` is set to steps + 1 so no trial stops on the step
cap, and within a few thousand steps no trial transports the prey (it starts far from the
robots and the nest), so every trial makes exactly `steps` steps. That is checked on
`b.state.step` after every repetition (a mismatch is an error, not a silent miscount).

Measurement:
  * compile_s: the first `engine.advance` call of the process, on a 1-trial, 2-step batch.
    It is "cold" (Numba compiles) when the on-disk cache held no entry of the engine
    (`engine._work`, which `engine.advance` runs) before the call, otherwise "warm" (Numba
    loads the cached machine code).
  * then `reps` repetitions, each on a fresh batch (make_batch is not timed); only the
    `engine.advance(...)` call is timed (time.perf_counter).

Definitions (per repetition, wall = seconds of the advance call):
  robot_steps_per_s = trials * robots * steps / wall
  sim_s_per_s       = trials * steps * dt / wall          simulated trial-seconds per wall s
  trials_per_s      = (trials * steps / 50_000) / wall    full 50,000-step (500 s) trial
                                                          equivalents per wall second
The printed figures are the median over repetitions, with min/max as the spread; `wall_s`
in the JSON is the median wall time of one repetition.

The last line printed is one JSON object (also written to --out FILE; exit 74, in one line, when
that write fails).

Modes: `python -m swarmvec.bench job` (the default sweep end to end: bench_job.py),
`python -m swarmvec.bench sidebyside` (this engine against another git revision's, in one
process: bench_compare.py), `--ci` and `--write-baseline FILE` (the CI check of the micro
and job figures against a reference kernel timed in the same process: bench_ci.py).
"""

from __future__ import annotations

import argparse
import difflib
import json
import os
import resource
import statistics
import sys
import time
from pathlib import Path

import numba
import numpy as np
from numba import njit

from . import jitflags  # noqa: F401  (Numba's cache saved under a lock: cachelock.py)
from .errors import error_line

ROBOTS = 5
FULL_TRIAL_STEPS = 50_000
BASELINE = Path(__file__).resolve().parent.parent / "experiments" / "bench_baseline.json"
REF_ITERS = 20_000_000
PROG = "python -m swarmvec.bench"


@njit(cache=True, nogil=True)
def _reference_kernel(n):
    """A fixed amount of serial float work: n iterations of a dependent chain of
    multiply-adds, one sqrt, one sin and one cos (the engine's kind of arithmetic).
    Without the GIL, so that several threads can run it at once (bench_job.machine_scaling)."""
    x = 0.5
    y = 0.25
    acc = 0.0
    for i in range(n):
        x = x * 0.999 + 0.001 * y
        y = np.sqrt(x * x + 1.0) - 0.5
        acc += np.sin(x + i * 1e-9) * np.cos(y)
    return acc


def scenario_configs(steps: int, start: int = 0) -> list[dict]:
    """The thesis scenario as one composed config (plain values; readable by older revisions too)."""
    try:  # the typed schema, where the checkout has one (config.py also registers it)
        from . import schema

        schema.register()
    except ImportError:
        pass
    from .config import compose_one

    cfg = compose_one(
        ["prey_mass=3", "recruit=true", f"n_robots={ROBOTS}", f"sim.max_steps={start + steps + 1}"]
    )
    # revisions before the strategy files (conf/strategy/) named the strategy here; this
    # checkout reads cfg["strategy"] and ignores the key
    cfg["controller"]["strategy"] = "thesis"
    return [cfg]


def _cache_has_engine() -> bool:
    """Whether Numba's on-disk cache already holds the engine (-> a 'warm' load): an index of
    the jitted function engine.advance calls, engine._work (`engine._work-<line>.py<ver>.nbi`)."""
    from . import engine

    root = os.environ.get("NUMBA_CACHE_DIR")
    dirs = [Path(root)] if root else [Path(engine.__file__).resolve().parent / "__pycache__"]
    index = f"engine.{engine._work.py_func.__qualname__}-*.nbi"
    return any(any(d.rglob(index)) for d in dirs if d.is_dir())


def _advance(b, steps: int) -> float:
    from .engine import advance

    t0 = time.perf_counter()
    advance(b.params, b.state, b.rec, b.point, b.seeds, steps)
    return time.perf_counter() - t0


def run_bench(
    trials: int = 256,
    steps: int = 2000,
    threads: int | None = None,
    reps: int = 5,
    seed: int = 0,
    verbose: bool = True,
    start: int = 0,
) -> dict:
    """Measure; returns the result dict (see the module docstring for the definitions)."""
    from . import limits
    from .batch import make_batch

    if trials < 1 or steps < 1 or reps < 1:
        raise ValueError("trials, steps and reps must be >= 1")
    n_cores = numba.config.NUMBA_NUM_THREADS
    threads = n_cores if threads is None else int(threads)
    if not 1 <= threads <= n_cores:
        raise ValueError(f"threads={threads}: must be in 1..{n_cores}")
    prev_threads = numba.get_num_threads()
    numba.set_num_threads(threads)
    try:
        cfgs = scenario_configs(steps, start)
        limits.check_engine(cfgs, trials)  # before a batch of 10**8 trials is allocated
        dt = float(cfgs[0]["sim"]["dt_s"])
        cache = "warm" if _cache_has_engine() else "cold"
        tiny = make_batch(cfgs, 1, seed)
        compile_s = _advance(tiny, 2)
        walls = []
        for _ in range(reps):
            b = make_batch(cfgs, trials, seed)
            if start:
                _advance(b, start)  # untimed: robots found the prey, transport under way
            walls.append(_advance(b, start + steps))
            done = b.state.step - start
            if not (done == steps).all() or b.state.done.any():
                raise RuntimeError(
                    f"trials made {sorted(set(done.tolist()))} steps "
                    f"(done={int(b.state.done.sum())}), expected exactly {steps}"
                )
        layer = numba.threading_layer()
    finally:
        numba.set_num_threads(prev_threads)

    robot_steps = trials * ROBOTS * steps
    rs = [robot_steps / w for w in walls]
    ss = [trials * steps * dt / w for w in walls]
    ts = [trials * steps / FULL_TRIAL_STEPS / w for w in walls]
    maxrss_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # KiB on Linux
    res = {
        "robot_steps_per_s": statistics.median(rs),
        "robot_steps_per_s_min": min(rs),
        "robot_steps_per_s_max": max(rs),
        "sim_s_per_s": statistics.median(ss),
        "trials_per_s": statistics.median(ts),
        "trials": trials,
        "robots": ROBOTS,
        "steps": steps,
        "start": start,
        "reps": reps,
        "robot_steps": robot_steps,
        "threads": threads,
        "cores": n_cores,
        "threading_layer": layer,
        "compile_s": compile_s,
        "compile": cache,
        "wall_s": statistics.median(walls),
        "wall_s_all": walls,
        "peak_rss_mb": maxrss_mb,
    }
    if verbose:
        print(
            f"swarmvec bench: {trials} trials x {ROBOTS} robots x {steps} steps, "
            f"threads={threads}/{n_cores} ({layer}), reps={reps}"
        )
        print(f"  compile/load ({cache}): {compile_s:.2f} s")
        print(f"  robot-steps/s : {res['robot_steps_per_s']:.4g}  (min {min(rs):.4g}, max {max(rs):.4g})")
        print(f"  sim_s/s       : {res['sim_s_per_s']:.4g}  (min {min(ss):.4g}, max {max(ss):.4g})")
        print(
            f"  trials/s      : {res['trials_per_s']:.4g}  (50,000-step trial equivalents; "
            f"min {min(ts):.4g}, max {max(ts):.4g})"
        )
        print(f"  wall/rep      : {res['wall_s']:.3f} s median; peak RSS {maxrss_mb:.0f} MB")
    return res


class Usage(ValueError):
    """A bad argument of a bench command: str() is one line naming it and what is allowed."""


def usage(prog: str, e) -> int:
    """Print the usage error `e` of the bench command `prog` as its one line; the exit code."""
    print(error_line(prog, f"{e} (see {prog} --help)"), file=sys.stderr)
    return 2


def read_args(
    argv: list[str], keys: dict, options: dict | None = None, switches: tuple = (), modes: tuple = ()
) -> dict:
    """A bench command's arguments: KEY=VALUE of the `keys` (name -> reader of the value:
    an argparse type, e.g. cli.whole, raising ArgumentTypeError),
    the `options` that take the next word (--name -> (reader, what it needs, e.g. "a file"))
    and the `switches` (--name); `modes`: the bench's, named when a word is none of these.
    Returns what was given by name (the options' and switches' without their --); Usage for
    anything else, or a value its reader refuses, before anything has run. A key or option
    given twice: the last one, as the sweep's keys."""
    options = options or {}
    got, it = {}, iter(argv)
    for a in it:
        if a in switches:
            got[a[2:].replace("-", "_")] = True
        elif a in options:
            read, what = options[a]
            v = next(it, None)
            # a word of an option's own is missing its value; -1 is a value, for the reader to refuse
            if v is None or (v.startswith("-") and not v[1:2].isdigit() and not v.startswith("-.")):
                raise Usage(f"{a}: needs {what}")
            try:
                got[a[2:].replace("-", "_")] = read(v)
            except argparse.ArgumentTypeError as e:
                raise Usage(f"{a} {e}") from None
        elif a.startswith("-"):
            flags = [*switches, *(f"{k} {w.split()[-1].upper()}" for k, (_, w) in options.items())]
            raise Usage(f"{a}: unknown option; options: {', '.join(['-h/--help', '--version', *flags])}")
        elif "=" in a:
            k, v = a.split("=", 1)
            if k not in keys:
                near = difflib.get_close_matches(k, keys, n=1)
                hint = f"did you mean {near[0]}? " if near else ""
                raise Usage(f"{k}: unknown key; {hint}keys: {', '.join(keys)}")
            try:
                got[k] = keys[k](v)
            except argparse.ArgumentTypeError as e:
                raise Usage(f"{k}={e}") from None
        else:
            first = f" or a mode first: {', '.join(modes)}" if modes else ""
            raise Usage(f"{a!r}: unknown argument; give KEY=VALUE (keys: {', '.join(keys)}){first}")
    return got


MODES = ("job", "sidebyside")


def _parse(argv: list[str]) -> dict:
    """The bench's own arguments (no mode): its options, the defaults filled in; Usage."""
    from . import cli

    mode = next((a for a in argv if a in MODES), None)
    if mode is not None:
        raise Usage(f"{mode}: a mode comes first: {PROG} {mode} [KEY=VALUE ...]")
    keys = {
        "trials": cli.whole(1),
        "steps": cli.whole(1),
        "threads": cli.threads(),
        "reps": cli.whole(1),
        "seed": cli.SEED,
        "start": cli.whole(0),
    }
    files = {"--out": (cli.out_file, "a file"), "--baseline": (cli.path, "a file")}
    files["--write-baseline"] = (cli.out_file, "a file")
    o = read_args(argv, keys, files, ("--ci",), MODES)
    ci = o.get("ci") or "write_baseline" in o
    if ci:
        given = next((k for k in keys if k in o), None)
        flag = "--write-baseline" if "write_baseline" in o else "--ci"
        if given:
            raise Usage(f"{given}={o[given]}: not with {flag}, which runs sizes of its own; drop one of them")
        if "baseline" in o and "write_baseline" in o:
            raise Usage("--baseline and --write-baseline: give one (--ci checks against --baseline)")
        from .bench_ci import baseline_error

        writing = "write_baseline" in o
        why = baseline_error(o["write_baseline"] if writing else o.get("baseline", str(BASELINE)), writing)
        if why:
            raise Usage(f"{'--write-baseline' if writing else '--baseline'} {why}")
    elif "baseline" in o:
        raise Usage("--baseline: only with --ci (the file --ci checks against)")
    return {
        "trials": 256,
        "steps": 2000,
        "threads": None,
        "reps": 5,
        "seed": 0,
        "start": 0,
        "out": None,
        "ci": False,
        "baseline": str(BASELINE),
        "write_baseline": None,
        **o,
    }


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if "--version" in argv:  # of bench, job and sidebyside alike
        from .about import show

        return show()
    if argv and argv[0] == "sidebyside":
        from . import bench_compare

        return bench_compare.main(argv[1:])
    if argv and argv[0] == "job":
        from . import bench_job

        return bench_job.main(argv[1:])
    if "-h" in argv or "--help" in argv:
        print(__doc__)
        return 0
    try:
        o = _parse(argv)
    except Usage as e:
        return usage(PROG, e)
    if o["ci"] or o["write_baseline"]:
        from . import bench_ci

        return bench_ci.main(o["baseline"], o["write_baseline"], o["out"])
    try:
        res = run_bench(o["trials"], o["steps"], o["threads"], o["reps"], o["seed"], start=o["start"])
    except (ValueError, RuntimeError) as e:
        print(error_line(PROG, e), file=sys.stderr)
        return 2
    line = json.dumps(res)
    print(line)
    return wrote(PROG, line, o["out"])


def wrote(prog: str, line: str, out: str | None, rc: int = 0, why: str | None = None) -> int:
    """Write the JSON `line` to --out `out` (if given) once it is printed; the exit code: `rc`,
    or 74 (sysexits EX_IOERR, as the sweep's) with one line when a write failed: `why`, an
    earlier one's (cli.write_out), else this one's."""
    from . import cli

    failed = cli.write_out(line + "\n", out) if out else None
    why = why or failed
    if why:
        print(error_line(prog, f"{why}; the JSON line is above"), file=sys.stderr)
        return 74
    return rc


if __name__ == "__main__":
    sys.exit(main())
