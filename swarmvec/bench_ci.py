"""The benchmark's CI check: the micro figure and the job figure, each as a ratio to a
reference kernel timed in the same process, against experiments/bench_baseline.json.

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
either is below its floor x its baseline. TOLERANCE (the job's) is set from the noise
measured on this machine (see the baseline's "noise"): low enough that the noise stays above
it, high enough that a 20 % slower job falls below it. MICRO_TOLERANCE is lower: the micro
figure drifts further with the machine's state (see its comment).
"""

from __future__ import annotations

import json
import statistics
import time
from pathlib import Path

TOLERANCE = 0.86  # the job's floor
# the micro figure's: on this machine it drifts with the machine's state more than the
# reference does. Unchanged code (0398103, which passed at 0.97) read 0.75-0.79 x on
# 2026-12-14 when the reference ran at 0.66 x its baseline speed and the engine at 0.49 x.
# The job, the headline, keeps the floor that catches a 20 % slowdown; this one a 30 % one.
MICRO_TOLERANCE = 0.70
JOB_TRIALS = 8
REPS = 3


def _reference() -> float:
    from .bench import REF_ITERS, _reference_kernel

    t0 = time.process_time()
    _reference_kernel(REF_ITERS // 4)
    return (REF_ITERS // 4) / (time.process_time() - t0)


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


def main(baseline: str, write: str | None, out: str | None) -> int:
    print(f"swarmvec bench --ci: micro and job figures against the reference kernel, {REPS} reps")
    res = measure()
    rc = 0
    if write:
        prev = json.loads(Path(write).read_text()) if Path(write).is_file() else {}
        keep = {k: prev[k] for k in ("noise", "note") if k in prev}
        Path(write).write_text(json.dumps({**res, **keep, "tolerance": TOLERANCE}, indent=1) + "\n")
        print(f"  wrote {write}")
    else:
        ok, lines = check(res, json.loads(Path(baseline).read_text()))
        print("\n".join(lines))
        res["passed"] = ok
        rc = 0 if ok else 1
    line = json.dumps(res)
    print(line)
    if out:
        Path(out).write_text(line + "\n")
    return rc
