"""Side-by-side benchmark: this checkout's engine against the engine of another git
revision (default: revision.BASELINE_REV, the monolithic engine this one was
restructured from), in one process, on the same batches.

    python -m swarmvec.bench sidebyside [rev=REV] [trials=64] [steps=1000] [threads=1]
                                        [reps=5] [start=0,6000] [seed=0] [--min-ratio 0.95]

For each start offset (0: the search phase; 6000: 60 s in, gathering and pushing) and
each repetition, both engines advance a fresh batch of the bench scenario (bench.py)
from `start` (untimed) by `steps` steps (timed), in alternating order (old first on
even repetitions, new first on odd ones) so that drifts in the machine's load fall on
both alike. After every pair the two final states must be equal bit for bit (a
difference is an error: the comparison would be of different work). The figure is the
median over repetitions of new/old throughput per CPU second of the process (on a
shared machine wall time also counts the waits for a core; the wall-time ratio is
printed beside it), with min and max; the command fails
(exit 1) when a phase's median ratio is below --min-ratio.

threads=1 by default: the old engine splits trials statically over threads and the new
one hands them out one at a time, so at 2 threads the ratio also measures load balance
(which the job bench shows better); at 1 thread it is the cost of one robot-step alone.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time

import numba
import numpy as np

from . import batch as B
from . import limits, revision
from .bench import PROG as BENCH
from .bench import ROBOTS, scenario_configs
from .errors import ConfigError, error_line

PROG = f"{BENCH} sidebyside"


def revision_name(text: str) -> str:
    """rev=: a git revision's name (resolved before the run, in main)."""
    if not text.strip():
        raise argparse.ArgumentTypeError(f"{text}: empty; give a git revision (a commit, tag or branch)")
    return text


def _timed(adv, b, start: int, steps: int) -> tuple[float, float]:
    """(wall s, CPU s of the process) of advancing b from `start` by `steps` steps."""
    if start:
        adv(b.params, b.state, b.rec, b.point, b.seeds, start)
    t0, c0 = time.perf_counter(), time.process_time()
    adv(b.params, b.state, b.rec, b.point, b.seeds, start + steps)
    return time.perf_counter() - t0, time.process_time() - c0


def same_state(a, b) -> bool:
    """Every State field the two batches share equal, bit for bit (a newer engine may keep
    more per-robot memory)."""
    fa, fb = a.state._asdict(), b.state._asdict()
    return all(
        np.ascontiguousarray(fa[k]).tobytes() == np.ascontiguousarray(fb[k]).tobytes() for k in fa if k in fb
    )


def compare(
    rev: str = revision.BASELINE_REV,
    trials: int = 64,
    steps: int = 1000,
    threads: int = 1,
    reps: int = 5,
    starts=(0, 6000),
    seed: int = 0,
    verbose: bool = True,
) -> dict:
    old = revision.load(rev)
    prev = numba.get_num_threads()
    numba.set_num_threads(threads)
    out = {
        "rev": old.sha,
        "trials": trials,
        "robots": ROBOTS,
        "steps": steps,
        "threads": threads,
        "reps": reps,
        "phases": {},
    }
    try:
        for start in starts:
            cfgs = scenario_configs(steps, start)
            engines = {"old": (old.batch.make_batch, old.engine.advance), "new": (B.make_batch, B.advance)}
            for make, adv in engines.values():  # compile or load, untimed
                _timed(adv, make(cfgs, 1, seed), 0, 2)
            walls = {"old": [], "new": []}
            cpus = {"old": [], "new": []}
            for r in range(reps):
                order = ("old", "new") if r % 2 == 0 else ("new", "old")
                done = {}
                for name in order:
                    make, adv = engines[name]
                    b = make(cfgs, trials, seed)
                    wall, cpu = _timed(adv, b, start, steps)
                    walls[name].append(wall)
                    cpus[name].append(cpu)
                    done[name] = b
                if not same_state(done["old"], done["new"]):
                    raise RuntimeError(
                        f"the engines' states differ at start={start}, "
                        f"repetition {r}: they do not compute the same trials"
                    )
            # the ratio of CPU time: on a shared machine wall time also counts the waits for
            # a core (with 1 thread, CPU time is the engine's own); wall time beside it
            ratios = [o / n for o, n in zip(cpus["old"], cpus["new"])]
            wall_ratios = [o / n for o, n in zip(walls["old"], walls["new"])]
            rs = trials * ROBOTS * steps
            ph = {
                "ratio": statistics.median(ratios),
                "ratio_min": min(ratios),
                "ratio_max": max(ratios),
                # each engine's fastest repetition: the least disturbed by other load
                "best_ratio": min(cpus["old"]) / min(cpus["new"]),
                "wall_ratio": statistics.median(wall_ratios),
                "old_robot_steps_per_cpu_s": statistics.median([rs / c for c in cpus["old"]]),
                "new_robot_steps_per_cpu_s": statistics.median([rs / c for c in cpus["new"]]),
                "ratios": ratios,
                "wall_ratios": wall_ratios,
            }
            out["phases"][str(start)] = ph
            if verbose:
                print(
                    f"  start={start:>5}: new/old = {ph['ratio']:.3f} (min {ph['ratio_min']:.3f}, "
                    f"max {ph['ratio_max']:.3f}; best/best {ph['best_ratio']:.3f}; "
                    f"wall {ph['wall_ratio']:.3f}); "
                    f"old {ph['old_robot_steps_per_cpu_s'] / 1e6:.2f} M, "
                    f"new {ph['new_robot_steps_per_cpu_s'] / 1e6:.2f} M robot-steps per CPU s"
                )
    finally:
        numba.set_num_threads(prev)
    out["ratio"] = min(ph["ratio"] for ph in out["phases"].values())
    return out


def main(argv: list[str]) -> int:
    from . import cli
    from .bench import Usage, read_args, usage, wrote

    if "-h" in argv or "--help" in argv:
        print(__doc__)
        return 0
    keys = {
        "rev": revision_name,
        "trials": cli.whole(1),
        "steps": cli.whole(1),
        "threads": cli.threads(),
        "reps": cli.whole(1),
        "start": cli.wholes(0),
        "seed": cli.SEED,
    }
    options = {"--min-ratio": (cli.number(0), "a number"), "--out": (cli.out_file, "a file")}
    try:
        given = read_args(argv, keys, options)
    except Usage as e:
        return usage(PROG, e)
    opts = {
        "rev": revision.BASELINE_REV,
        "trials": 64,
        "steps": 1000,
        "threads": 1,
        "reps": 5,
        "start": (0, 6000),
        "seed": 0,
        "min_ratio": 0.95,
        "out": None,
        **given,
    }
    min_ratio, out_file = opts.pop("min_ratio"), opts.pop("out")
    try:
        revision.resolve(opts["rev"])  # before anything is printed or compiled
    except revision.RevisionError as e:
        print(error_line(PROG, f"rev={opts['rev']}: {e}"), file=sys.stderr)
        return 2
    try:  # an old and a new engine's batch, and the repetition before's: 4 at once
        limits.check_engine(scenario_configs(opts["steps"], max(opts["start"])), opts["trials"], batches=4)
    except ConfigError as e:
        print(error_line(PROG, e), file=sys.stderr)
        return 2
    print(
        f"swarmvec bench sidebyside: this checkout vs {opts['rev']}, {opts['trials']} trials x "
        f"{ROBOTS} robots x {opts['steps']} steps, threads={opts['threads']}, reps={opts['reps']}"
    )
    try:
        res = compare(
            opts["rev"],
            opts["trials"],
            opts["steps"],
            opts["threads"],
            opts["reps"],
            opts["start"],
            opts["seed"],
        )
    except (revision.RevisionError, RuntimeError) as e:
        print(error_line(PROG, e), file=sys.stderr)
        return 2
    ok = res["ratio"] >= min_ratio
    res.update(min_ratio=min_ratio, passed=ok)
    print(
        f"  slowest phase: new/old = {res['ratio']:.3f} (required >= {min_ratio}): {'PASS' if ok else 'FAIL'}"
    )
    line = json.dumps(res)
    print(line)
    return wrote(PROG, line, out_file, 0 if ok else 1)
