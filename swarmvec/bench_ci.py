"""The benchmark's CI check: the job against a pinned revision's job, run alternately as
commands, and the micro and job figures as ratios to a reference kernel timed in the same
process, against experiments/bench_baseline.json.

    python -m swarmvec.bench --ci [--baseline FILE] [--out FILE]
    python -m swarmvec.bench --write-baseline FILE        (the same runs; writes FILE)

Machines differ and so does their load, so nothing here is a wall-clock threshold. The
reference (`bench._reference_kernel`, serial float work of the engine's kind) is timed
right before and right after every measurement, and each measurement is divided by the
mean of the two:

  micro  the bench (64 trials x 5 robots x 1000 steps of the search phase, 1 thread):
         robot-steps per CPU second / reference iterations per second
  job    the default sweep end to end in this process (bench_job, 8 trials per point,
         1 thread): robot-steps per CPU second of the whole run (compose, engine, tables,
         write, summary) / reference iterations per second

CPU seconds, not wall: on a shared machine the wall also counts the waits for a core. One
thread: the reference is serial, and the ratio then does not depend on the core count.
Each figure is the median over `reps` (3) repetitions; the check fails (exit 1) when
either is below its floor x its baseline.

The reference kernel does not slow down with the machine as the job does: on unchanged code
the job's ratio read 0.83-1.05 x its baseline in four CI runs of 2026-12-14/15, and its
repetitions within one run 0.0186-0.0255 (the kernel is arithmetic in registers; the job also
touches memory, the file system and the allocator). So the floor that catches a 20 % slower
job is the paired one:

  job vs pin  `python -m swarmvec.sweep prey_mass=3,4.5 recruit=on,off trials=8` as a
              command on 1 thread, from this checkout and from PIN_REV (extracted with
              revision.tree), alternately (this first on even pairs, the pin first on odd
              ones), after one untimed run of each (which compiles the pin's kernels on a
              fresh clone); CPU seconds of each command (interpreter start and imports
              included: the user's job); the figure is the median over PAIRS pairs of
              pin CPU / this CPU, and fails below PIN_FLOOR. Both must do the same work
              (equal robot-steps); if the physics changes, PIN_REV moves to a commit with it.

Both commands suffer the machine's state alike: pairs of identical code read 0.92-1.06
(10 pairs, median 1.00), 0.89-1.09 (7, median 1.01) and, in a fresh clone after its tests,
0.86-1.17 (9, median 0.99) on 2026-12-15, while the reference kernel ran anywhere from 41 to
68 M iterations per CPU s. A pair varies by up to 15 %, the median of 9 by a few per cent;
PIN_FLOOR (0.88) is well below 1 and above a 20 % slower job (0.80). The reference-kernel
figures stay, with looser floors, as the check that does not move with the pin
(TOLERANCE, MICRO_TOLERANCE; see their comments).
"""

from __future__ import annotations

import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

from .bench import PROG as BENCH
from .bench import wrote
from .cli import write_out
from .errors import error_line

# The job's speed as of this commit (the same physics as now). Move it to a newer commit
# when the work changes (the check refuses a pin whose job does other work), when a
# deliberate slowdown is accepted, or after a speed-up: the pin before this one (0e6a499)
# read 1.24-1.40 in CI, so a job 20 % slower than the engine of then would have passed.
# 11a1f51: the thesis world re-calibrated (issue 9), so the default sweep does other work
# (27,962,795 robot-steps, was 25,551,450); its engine is 3ea5127's and later's.
# f32be9e: the kernels the engine calls every step inlined by LLVM, the same work; against
# 11a1f51 it read 1.059 (9 pairs 1.037-1.093, 2026-12-16), so 11a1f51 would pass a job up to
# 17 % slower than this one.
PIN_REV = "f32be9e"
PROG = f"{BENCH} --ci"
PIN_FLOOR = 0.88
PAIRS = 9
# the job's floor against the reference kernel: unchanged code read 0.83 x (see above) and
# the kernel itself 41-68 M iterations per CPU s within one hour of 2026-12-15; like the
# micro figure's, it catches a 30 % slowdown that the pin moved along with
TOLERANCE = 0.70
# the micro figure's: on this machine it drifts with the machine's state more than the
# reference does. Unchanged code (0398103, which passed at 0.97) read 0.75-0.79 x on
# 2026-12-14 when the reference ran at 0.66 x its baseline speed and the engine at 0.49 x.
# The job, the headline, keeps the floor that catches a 20 % slowdown; this one a 30 % one.
MICRO_TOLERANCE = 0.70
JOB_TRIALS = 8
REPS = 3


def _reference(blocks: int = 5) -> float:
    """Reference iterations per CPU second: the median of `blocks` runs of ~0.08 s (one
    such run read as low as 0.74 x the others right after a job's run)."""
    from .bench import REF_ITERS, _reference_kernel

    n = REF_ITERS // 4
    rates = []
    for _ in range(blocks):
        t0 = time.process_time()
        _reference_kernel(n)
        rates.append(n / (time.process_time() - t0))
    return statistics.median(rates)


def _micro_once() -> float:
    from .batch import make_batch
    from .bench import ROBOTS, _advance, scenario_configs

    cfgs = scenario_configs(1000)
    b = make_batch(cfgs, 64, 0)
    c0 = time.process_time()
    _advance(b, 1000)
    return 64 * ROBOTS * 1000 / (time.process_time() - c0)


def _job_once() -> float:
    from .bench_job import job

    r = job(trials=JOB_TRIALS, threads=(1,), reps=1, command=False, verbose=False)
    ip = r["by_threads"]["1"]["in_process"]
    return ip["robot_steps"] / ip["cpu_s"]["median"]


def _sweep(root: Path, out: Path) -> tuple[float, int]:
    """(CPU seconds, robot-steps) of the default sweep, 8 trials per point on 1 thread, run
    as a command with `root` (a checkout or a revision.tree) first on the path."""
    from .bench_job import GRID, _command

    r = _command([*GRID, f"trials={JOB_TRIALS}", "seed=0", "quiet=true"], out, 1, root)
    return r["cpu_s"], r["robot_steps"]


def paired(rev: str = PIN_REV, pairs: int = PAIRS, run=_sweep, verbose: bool = True) -> dict:
    """This checkout's job against revision `rev`'s, alternately (see the module docstring):
    the median over `pairs` of (the pin's CPU seconds / this checkout's)."""
    from . import revision

    here, pin = revision.ROOT, revision.tree(rev)
    sha = revision.resolve(rev)
    with tempfile.TemporaryDirectory(prefix="swarmvec-bench-ci-") as tmp:
        tmp = Path(tmp)

        def both(i: int) -> tuple[float, float]:
            order = [("this", here), ("pin", pin)]
            got = {}
            for name, root in order if i % 2 == 0 else order[::-1]:
                got[name] = run(root, tmp / f"{name}-{i}")
            if got["this"][1] != got["pin"][1]:
                raise RuntimeError(
                    f"the pinned revision {sha[:10]} did other work than this checkout "
                    f"({got['pin'][1]} vs {got['this'][1]} robot-steps): the physics changed since; "
                    "pin a commit with this physics (bench_ci.PIN_REV)"
                )
            return got["this"][0], got["pin"][0]

        t0 = time.perf_counter()
        both(-1)  # untimed: loads both engines, compiling the pin's on a fresh clone
        if verbose:
            print(f"  pin  : {sha[:10]} loaded beside this checkout in {time.perf_counter() - t0:.1f} s")
        this_s, pin_s = zip(*(both(i) for i in range(pairs)))
    ratios = [p / t for t, p in zip(this_s, pin_s)]
    out = {
        "rev": sha,
        "pairs": pairs,
        "ratio": statistics.median(ratios),
        "ratios": ratios,
        "cpu_s": {"this": statistics.median(this_s), "pin": statistics.median(pin_s)},
    }
    if verbose:
        print(
            f"  job vs pin: {out['cpu_s']['this']:.2f} CPU s against {out['cpu_s']['pin']:.2f}, "
            f"ratio {out['ratio']:.3f} (pairs {', '.join(f'{r:.3f}' for r in ratios)})"
        )
    return out


def measure(reps: int = REPS, verbose: bool = True) -> dict:
    """Both figures (medians over `reps`), with each repetition's ratio."""
    import numba

    from .bench import _reference_kernel

    prev = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        _reference_kernel(10)
        _micro_once()  # compile or load the engine, untimed
        out = {}
        for name, once in (("micro", _micro_once), ("job", _job_once)):
            ratios, rates, refs = [], [], []
            for _ in range(reps):
                before = _reference()
                rate = once()
                ref = 0.5 * (before + _reference())
                ratios.append(rate / ref)
                rates.append(rate)
                refs.append(ref)
            out[name] = {
                "ratio": statistics.median(ratios),
                "ratios": ratios,
                "robot_steps_per_cpu_s": statistics.median(rates),
                "reference_ops_per_s": statistics.median(refs),
            }
            if verbose:
                print(
                    f"  {name:5s}: {out[name]['robot_steps_per_cpu_s'] / 1e6:.3f} M robot-steps per CPU s, "
                    f"ratio {out[name]['ratio']:.5g} (reps {', '.join(f'{r:.5g}' for r in ratios)})"
                )
    finally:
        numba.set_num_threads(prev)
    out["reps"] = reps
    out["job_trials_per_point"] = JOB_TRIALS
    return out


def check(
    res: dict, baseline: dict, tolerance: float = TOLERANCE, micro_tolerance: float = MICRO_TOLERANCE
) -> tuple[bool, list[str]]:
    """(passed, one line per figure) of `res` against `baseline`."""
    ok, lines = True, []
    if "pinned" in res:
        got = res["pinned"]["ratio"]
        passed = got >= PIN_FLOOR
        ok &= passed
        res["pinned"].update(floor=PIN_FLOOR, passed=passed)
        lines.append(
            f"  CI job vs pin {res['pinned']['rev'][:10]}: ratio {got:.3f} "
            f"(fails below {PIN_FLOOR}): {'PASS' if passed else 'FAIL'}"
        )
    for name in ("micro", "job"):
        tol = micro_tolerance if name == "micro" else tolerance
        got, base = res[name]["ratio"], float(baseline[name]["ratio"])
        floor = tol * base
        passed = got >= floor
        ok &= passed
        res[name].update(baseline_ratio=base, floor=floor, passed=passed)
        lines.append(
            f"  CI {name}: ratio {got:.5g} = {got / base:.3f} x baseline {base:.5g} "
            f"(fails below {tol} x = {floor:.5g}): {'PASS' if passed else 'FAIL'}"
        )
    return ok, lines


def baseline_error(path: str, writing: bool = False) -> str | None:
    """Why `path` is not a baseline --ci can check against (or, `writing`, one that
    --write-baseline may rewrite, keeping its notes: a file that does not exist yet is
    fine), as "PATH: ..." - or None. Asked before the minutes of measuring."""
    p = Path(path).expanduser()
    if writing and not p.is_file():
        return None  # none yet, or a device (/dev/full, /dev/zero: read, it never ends)
    try:
        obj = json.loads(p.read_text(encoding="utf-8"))
        ok = isinstance(obj, dict) and all(float(obj[k]["ratio"]) > 0 for k in ("micro", "job"))
    except OSError as e:
        return f"{path}: cannot read it ({e.strerror or e})"
    except (ValueError, KeyError, TypeError):
        ok = False
    if ok:
        return None
    what = "not a baseline of swarmvec.bench"
    if writing:
        return f"{path}: exists and is {what}; give a new file or an earlier baseline"
    return f"{path}: {what} (no micro and job ratios); write one with --write-baseline"


def main(baseline: str, write: str | None, out: str | None) -> int:
    from .revision import RevisionError, resolve

    def failed(e: Exception) -> int:  # no git checkout, an unknown pin, a sweep that failed
        print(error_line(PROG, e), file=sys.stderr)
        return 2

    if not write:
        try:
            resolve(PIN_REV)  # before the minute of measuring
        except RevisionError as e:
            return failed(e)
    print(
        f"swarmvec bench --ci: the job against {PIN_REV}'s, {PAIRS} pairs; micro and job "
        f"figures against the reference kernel, {REPS} reps"
    )
    res = measure()
    if not write:
        try:
            res["pinned"] = paired()
        except (RevisionError, RuntimeError) as e:
            return failed(e)
    rc, why = 0, None
    if write:
        prev = json.loads(Path(write).read_text()) if Path(write).is_file() else {}
        keep = {k: prev[k] for k in ("noise", "note") if k in prev}
        text = json.dumps({**res, **keep, "tolerance": TOLERANCE}, indent=1) + "\n"
        why = write_out(text, write, "--write-baseline")
        if not why:
            print(f"  wrote {write}")
    else:
        ok, lines = check(res, json.loads(Path(baseline).read_text()))
        print("\n".join(lines))
        res["passed"] = ok
        rc = 0 if ok else 1
    line = json.dumps(res)
    print(line)
    return wrote(PROG, line, out, rc, why)
