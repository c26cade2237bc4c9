"""Job benchmark: the user's main job, the default sweep, end to end.

    python -m swarmvec.bench job [trials=50] [threads=1,2] [reps=3] [seed=0] [--no-command]
                                 [--out FILE]

Each repetition runs `python -m swarmvec.sweep prey_mass=3,4.5 recruit=on,off` (4 grid
points x `trials` trials, quiet, into a temporary out directory) twice:

  * in this process, through `swarmvec.sweep.main`, with the time spent in each stage
    taken where it happens: compose (config.expand), setup (batch.make_batch: parameters,
    seeds, start poses), engine (engine.advance, wall and CPU), tables (tables.frames),
    write (the io functions that write and merge Parquet and JSON), summary (the printed
    tables) and other (the rest: checks, manifest, progress), all on the main thread (they
    add up to the wall time); beside them, the tables and write time of the part writer's
    thread, which runs while the engine computes the next chunk (checkpoint.ChunkWriter);
  * as the command itself, in a new process (`--no-command` skips it): the wall time a
    user waits, interpreter start and imports included, and the CPU time it used.

One warm-up run first (one trial per point) loads or compiles every kernel, so the
figures are of a warm cache. Definitions:

  robot_steps        sum over trials of steps x robots (the work)
  robot_steps_per_s  robot_steps / wall
  cores_busy         CPU seconds of the process (all threads; os.times) / wall
  engine cores_busy  CPU seconds during engine.advance / its wall: how well the workers
                     share the trials (2.0 = both cores busy to the end)

Medians over repetitions, min and max beside them. With threads=1,2 both counts are run
and `scaling` = engine wall on 1 thread / on 2, beside `machine_scaling`: what this
machine allows, measured in the same run (before and after the job's runs) as k x a serial
reference kernel's time alone / the time of k copies of it on k threads at once. A
neighbour on the host shows there as less than k. Two virtual CPUs that are hyperthreads of
one physical core may not: the reference kernel needs little of a core, and two copies of
it run side by side at nearly full speed. `beside_load` shows that case: the engine on one
thread alone and beside the reference kernel on another; slower beside it, the cores share
hardware, and 2 / slowdown bounds the engine's scaling (on this machine, 2026-12-15: 1.3-1.45x
slower, although lscpu reports one thread per core). The last line printed is one JSON object.
"""

from __future__ import annotations

import contextlib
import io as _io
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numba

from .bench import PROG as BENCH
from .errors import error_line

GRID = ["prey_mass=3,4.5", "recruit=on,off"]
STAGES = ("compose", "setup", "engine", "tables", "write", "summary", "other")
PROG = f"{BENCH} job"


def _cpu() -> float:
    t = os.times()
    return t.user + t.system


def _hooks():
    """(function, stage) of every function timed, as (module, attribute name) pairs."""
    from . import analysis, batch, config, engine, io, tables

    pairs = [
        (config, "expand", "compose"),
        (batch, "make_batch", "setup"),
        (engine, "advance", "engine"),
        (tables, "frames", "tables"),
    ]
    pairs += [
        (io, name, "write")
        for name in ("prepare_out", "write_part", "merge_sorted", "write_json", "write_text", "drop_parts")
        if hasattr(io, name)
    ]
    pairs += [
        (analysis, name, "summary")
        for name in ("summary", "format_summary", "recruit_effect", "format_recruit_effect")
        if hasattr(analysis, name)
    ]
    return pairs


def _parts_cpu() -> float:
    """CPU seconds of the part-writer threads alive now (they run beside the engine)."""
    from .checkpoint import PARTS_THREAD

    total = 0.0
    for t in threading.enumerate():
        if t.name == PARTS_THREAD and t.ident is not None:
            try:
                total += time.clock_gettime(time.pthread_getcpuclockid(t.ident))
            except (OSError, ProcessLookupError):  # ended meanwhile
                pass
    return total


class Timers:
    """Wrap each hooked function wherever a swarmvec module refers to it (so that
    `from .io import write_part` is timed too), accumulating wall (and for the engine,
    CPU) seconds per stage; restore everything on exit. Time spent on the part writer's
    thread (tables and write, while the engine runs the next chunk) goes to `beside`, not
    to the stages, which are the main thread's and add up to the wall time; the engine's
    CPU is the process's during engine.advance less the writer's."""

    def __init__(self):
        self.wall = dict.fromkeys(STAGES, 0.0)
        self.beside = {"tables": 0.0, "write": 0.0}
        self.engine_cpu = 0.0
        self._undo = []

    def _wrap(self, fn, stage):
        def timed(*a, **k):
            main = threading.current_thread() is threading.main_thread()
            t0, c0, p0 = time.perf_counter(), _cpu(), _parts_cpu() if stage == "engine" else 0.0
            try:
                return fn(*a, **k)
            finally:
                dt = time.perf_counter() - t0
                if main:
                    self.wall[stage] += dt
                else:
                    self.beside[stage] = self.beside.get(stage, 0.0) + dt
                if stage == "engine":
                    self.engine_cpu += (_cpu() - c0) - (_parts_cpu() - p0)

        return timed

    def __enter__(self):
        from . import api, sweep  # noqa: F401  (loaded, so that their references are found)

        hooks = _hooks()
        mods = [
            m for name, m in list(sys.modules.items()) if name == "swarmvec" or name.startswith("swarmvec.")
        ]
        for mod, attr, stage in hooks:
            fn = getattr(mod, attr)
            timed = self._wrap(fn, stage)
            for m in mods:
                for k, v in list(vars(m).items()):
                    if v is fn:
                        setattr(m, k, timed)
                        self._undo.append((m, k, fn))
        return self

    def __exit__(self, *exc):
        for m, k, fn in reversed(self._undo):
            setattr(m, k, fn)
        return False


def _robot_steps(out: Path) -> int:
    import pandas as pd

    tr = pd.read_parquet(out / "trials.parquet", columns=["steps", "n_robots"])
    return int((tr["steps"] * tr["n_robots"]).sum())


def _in_process(args: list[str], out: Path) -> dict:
    from . import sweep

    buf = _io.StringIO()
    with Timers() as tm, contextlib.redirect_stdout(buf):
        t0, c0 = time.perf_counter(), _cpu()
        rc = sweep.main(args + [f"out={out}"])
        wall, cpu = time.perf_counter() - t0, _cpu() - c0
    if rc != 0:
        raise RuntimeError(f"the sweep exited {rc}")
    stages = dict(tm.wall)
    stages["other"] = max(wall - sum(v for k, v in stages.items() if k != "other"), 0.0)
    rs = _robot_steps(out)
    eng = stages["engine"]
    return {
        "wall_s": wall,
        "cpu_s": cpu,
        "cores_busy": cpu / wall,
        "robot_steps": rs,
        "robot_steps_per_s": rs / wall,
        "stages_s": stages,
        "beside_engine_s": dict(tm.beside),
        "engine": {
            "wall_s": eng,
            "cpu_s": tm.engine_cpu,
            "cores_busy": tm.engine_cpu / eng,
            "robot_steps_per_s": rs / eng,
            "robot_steps_per_cpu_s": rs / tm.engine_cpu,
        },
    }


class CommandFailed(RuntimeError):
    """The sweep run as a command (_command) exited `returncode` (negative: killed by that
    signal); `stderr` is what it wrote there, `root` the checkout or revision tree it ran."""

    def __init__(self, msg: str, returncode: int, stderr: str, root: Path | None):
        super().__init__(msg)
        self.returncode, self.stderr, self.root = returncode, stderr, root


def ended(returncode: int, stderr: str) -> str:
    """How a command ended, in one line: "exited 2: <the last line it wrote on stderr>" (a
    swarmvec command's one-line error, or a traceback's exception), "exited 74 and said
    nothing", "was killed by signal 9" (returncode -9)."""
    if returncode < 0:
        return f"was killed by signal {-returncode}"
    said = [line.strip() for line in stderr.splitlines() if line.strip()]
    return f"exited {returncode}: {said[-1]}" if said else f"exited {returncode} and said nothing"


def _command(
    args: list[str], out: Path, threads: int, root: Path | None = None, who: str | None = None
) -> dict:
    """The sweep as a new process on `threads` threads; with `root` (a checkout or a
    revision.tree), that one's swarmvec, first on the path (bench_ci's pinned job). `who`:
    the caller's name to begin its error with (bench's commands print theirs before it)."""
    env = dict(os.environ, NUMBA_NUM_THREADS=str(threads))
    if root is not None:
        env["PYTHONPATH"] = os.pathsep.join(
            [str(root)] + ([env["PYTHONPATH"]] if env.get("PYTHONPATH") else [])
        )
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-m", "swarmvec.sweep", *args, f"out={out}"],
        env=env,
        cwd=root,
        capture_output=True,
        text=True,
        timeout=3600,
    )
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        where = f" from {root}" if root is not None else ""
        head = f"{who}: " if who else ""
        raise CommandFailed(
            f"{head}the command{where} {ended(proc.returncode, proc.stderr)}",
            proc.returncode,
            proc.stderr,
            root,
        )
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    rs = _robot_steps(out)
    return {
        "wall_s": wall,
        "cpu_s": cpu,
        "cores_busy": cpu / wall,
        "robot_steps": rs,
        "robot_steps_per_s": rs / wall,
    }


def _median(runs: list[dict], path: str):
    vals = []
    for r in runs:
        v = r
        for k in path.split("."):
            v = v[k]
        vals.append(v)
    return statistics.median(vals), min(vals), max(vals)


def _summary(runs: list[dict]) -> dict:
    """Medians (with min and max) of the per-repetition figures."""

    def agg(path):
        m, lo, hi = _median(runs, path)
        return {"median": m, "min": lo, "max": hi}

    out = {k: agg(k) for k in ("wall_s", "cpu_s", "cores_busy", "robot_steps_per_s")}
    out["robot_steps"] = runs[0]["robot_steps"]
    if "engine" in runs[0]:
        out["engine"] = {k: agg("engine." + k) for k in runs[0]["engine"]}
        out["stages_s"] = {k: _median(runs, "stages_s." + k)[0] for k in STAGES}
        beside = runs[0]["beside_engine_s"]
        out["beside_engine_s"] = {k: _median(runs, "beside_engine_s." + k)[0] for k in beside}
    return out


MACHINE_ITERS = 10_000_000  # reference-kernel iterations per thread (~0.35 s here: shorter read above 2x)


def machine_scaling(k: int, reps: int = 5, iters: int = MACHINE_ITERS, kernel=None) -> float:
    """k x (the reference kernel's wall time alone) / (wall time of k copies on k threads at
    once), median over `reps`: the speed-up a perfectly parallel serial workload of the
    engine's kind of arithmetic gets from k threads on this machine, now. `kernel(iters)`
    replaces the reference kernel (the tests time a stand-in whose duration is known)."""
    if kernel is None:
        from .bench import _reference_kernel as kernel

        kernel(10)  # compiled or loaded before timing
    out = []
    for _ in range(reps):
        t0 = time.perf_counter()
        kernel(iters)
        alone = time.perf_counter() - t0
        out.append(k * alone / at_once(kernel, (iters,), k))
    return statistics.median(out)


def alternate(a, b, reps: int) -> tuple[list, list]:
    """a() and b() `reps` times each, in alternating order (a first on even repetitions), so
    that a drift of the machine falls on both alike: ([a's results], [b's results])."""
    ra, rb = [], []
    for r in range(reps):
        if r % 2 == 0:
            ra.append(a())
            rb.append(b())
        else:
            rb.append(b())
            ra.append(a())
    return ra, rb


def at_once(f, args: tuple, k: int) -> float:
    """Wall seconds of k threads each calling f(*args), started together (f should release
    the GIL, or the threads take turns)."""
    workers = [threading.Thread(target=f, args=args) for _ in range(k)]
    t0 = time.perf_counter()
    for w in workers:
        w.start()
    for w in workers:
        w.join()
    return time.perf_counter() - t0


# the engine's share of beside_load: ~1.5 s on one thread (runs of 0.3 s read about 1.0x
# where runs of 1.5-4 s read 1.2-1.3x: the slowdown shows only once the load has run a while)
BESIDE_TRIALS, BESIDE_STEPS = 128, 4000


def run_beside(run, load, args: tuple, calls: list | None = None):
    """run()'s result, with load(*args) called again and again on another thread meanwhile
    (from before run() starts until it returns; `load` should release the GIL and take
    milliseconds, so that the thread stops soon after). calls[0], if given, gains the
    number of load calls made."""
    stop, started = threading.Event(), threading.Event()

    def loop():
        started.set()
        while not stop.is_set():
            load(*args)
            if calls is not None:
                calls[0] += 1

    th = threading.Thread(target=loop, daemon=True)
    th.start()
    started.wait()
    try:
        return run()
    finally:
        stop.set()
        th.join()


def beside_load(reps: int = 3, trials: int = BESIDE_TRIALS, steps: int = BESIDE_STEPS) -> dict:
    """The engine on one thread alone, and again while another thread runs the reference
    kernel (one dependent chain of arithmetic: it touches no memory and leaves most of a
    core idle), alternately, `reps` times each on a fresh batch of `trials` trials x `steps`
    steps of the bench's scenario. Returns the median wall times and `slowdown`, the median
    of (beside / alone).

    Two cores of their own run the engine as fast beside such a load as alone (1.0x). Two
    virtual CPUs that are hyperthreads of one physical core share its execution resources,
    and the engine slows beside anything the other one runs, while the reference kernel,
    which needs little of a core, still reads about k x in machine_scaling: so
    2 / slowdown bounds what the engine can gain from a second thread."""
    from . import batch, engine
    from .bench import _reference_kernel, scenario_configs

    cfgs = scenario_configs(steps)
    _reference_kernel(10)
    prev = numba.get_num_threads()
    numba.set_num_threads(1)
    try:

        def run() -> float:
            b = batch.make_batch(cfgs, trials, 0)
            t0 = time.perf_counter()
            engine.advance(b.params, b.state, b.rec, b.point, b.seeds, steps)
            return time.perf_counter() - t0

        calls = [0]

        def loaded() -> float:  # ~10 ms a call: it stops soon after the engine
            return run_beside(run, _reference_kernel, (300_000,), calls)

        run()  # the engine compiled or loaded before timing
        alone, beside = alternate(run, loaded, reps)
    finally:
        numba.set_num_threads(prev)
    return {
        "alone_s": statistics.median(alone),
        "beside_s": statistics.median(beside),
        "slowdown": statistics.median(b / a for a, b in zip(alone, beside)),
        "load_calls": calls[0],  # the load's kernel calls (~10 ms each) while the engine ran
    }


def job(
    trials: int = 50,
    threads=(None,),
    reps: int = 3,
    seed: int = 0,
    command: bool = True,
    verbose: bool = True,
    beside: tuple[int, int] = (BESIDE_TRIALS, BESIDE_STEPS),
) -> dict:
    """Run the benchmark (see the module docstring); returns the result dict. `beside`:
    trials and steps of beside_load's engine runs."""
    n_cores = numba.config.NUMBA_NUM_THREADS
    counts = [n_cores if t is None else int(t) for t in threads]
    for t in counts:
        if not 1 <= t <= n_cores:
            raise ValueError(f"threads={t}: must be in 1..{n_cores}")
    args = GRID + [f"trials={trials}", f"seed={seed}", "quiet=true"]
    res = {"grid": GRID, "trials_per_point": trials, "reps": reps, "cores": n_cores, "by_threads": {}}
    prev = numba.get_num_threads()
    top = max(counts)
    machine = [machine_scaling(top)] if top > 1 else []
    with tempfile.TemporaryDirectory(prefix="swarmvec-bench-job-") as tmp:
        root = Path(tmp)
        _in_process(GRID + ["trials=1", "seed=0", "quiet=true"], root / "warm-up")
        for t in counts:
            numba.set_num_threads(t)
            try:
                inproc, cmd = [], []
                for r in range(reps):
                    inproc.append(_in_process(args, root / f"t{t}-r{r}"))
                    if command:
                        cmd.append(_command(args, root / f"t{t}-c{r}", t))
            finally:
                numba.set_num_threads(prev)
            entry = {"in_process": _summary(inproc)}
            if command:
                entry["command"] = _summary(cmd)
            res["by_threads"][str(t)] = entry
            if verbose:
                _print(t, entry)
    if machine:
        machine.append(machine_scaling(top))
        res["machine_scaling"] = {"threads": top, "before": machine[0], "after": machine[1]}
        res["beside_load"] = beside_load(trials=beside[0], steps=beside[1])
    if len(counts) > 1 and "1" in res["by_threads"]:
        one = res["by_threads"]["1"]["in_process"]
        best = res["by_threads"][str(top)]["in_process"]
        res["scaling"] = {
            "engine": one["engine"]["wall_s"]["median"] / best["engine"]["wall_s"]["median"],
            "end_to_end": one["wall_s"]["median"] / best["wall_s"]["median"],
        }
        if verbose:
            print(
                f"  scaling 1 -> {top} threads: engine {res['scaling']['engine']:.2f}x, "
                f"end to end {res['scaling']['end_to_end']:.2f}x"
            )
    if machine and verbose:
        print(
            f"  the machine, 1 -> {top} threads (a serial reference kernel alone and {top} copies "
            f"at once): {machine[0]:.2f}x before the runs, {machine[1]:.2f}x after"
        )
        bl = res["beside_load"]
        print(
            f"  the engine on one thread beside the reference kernel on another: "
            f"{bl['slowdown']:.2f}x slower ({bl['alone_s']:.2f} s alone, {bl['beside_s']:.2f} s beside); "
            f"2 threads can gain at most {2 / bl['slowdown']:.2f}x"
        )
    return res


def _print(t: int, e: dict) -> None:
    ip = e["in_process"]
    eng = ip["engine"]
    rs = ip["robot_steps"]
    print(f"  threads={t}: {rs / 1e6:.1f} M robot-steps")
    if "command" in e:
        c = e["command"]
        print(
            f"    command  : {c['wall_s']['median']:.2f} s wall (min {c['wall_s']['min']:.2f}, "
            f"max {c['wall_s']['max']:.2f}) = {c['robot_steps_per_s']['median'] / 1e6:.2f} M "
            f"robot-steps/s; {c['cores_busy']['median']:.2f} cores busy"
        )
    print(
        f"    in-process: {ip['wall_s']['median']:.2f} s wall = "
        f"{ip['robot_steps_per_s']['median'] / 1e6:.2f} M robot-steps/s; "
        f"{ip['cores_busy']['median']:.2f} cores busy"
    )
    print(
        f"    engine   : {eng['wall_s']['median']:.2f} s (min {eng['wall_s']['min']:.2f}, "
        f"max {eng['wall_s']['max']:.2f}) = {eng['robot_steps_per_s']['median'] / 1e6:.2f} M "
        f"robot-steps/s, {eng['robot_steps_per_cpu_s']['median'] / 1e6:.2f} M per CPU s; "
        f"{eng['cores_busy']['median']:.2f} cores busy"
    )
    print("    stages   : " + ", ".join(f"{k} {v:.2f} s" for k, v in ip["stages_s"].items()))
    print(
        "    beside   : on the part writer's thread, while the engine ran: "
        + ", ".join(f"{k} {v:.2f} s" for k, v in ip["beside_engine_s"].items())
    )


def main(argv: list[str]) -> int:
    from . import cli
    from .bench import Usage, read_args, usage, wrote

    if "-h" in argv or "--help" in argv:
        print(__doc__)
        return 0
    keys = {
        "trials": cli.whole(1),
        "threads": cli.threads(many=True),
        "reps": cli.whole(1),
        "seed": cli.SEED,
    }
    try:
        given = read_args(argv, keys, {"--out": (cli.out_file, "a file")}, ("--no-command",))
    except Usage as e:
        return usage(PROG, e)
    opts = {"trials": 50, "threads": (None,), "reps": 3, "seed": 0, "no_command": False, "out": None, **given}
    print(
        f"swarmvec bench job: python -m swarmvec.sweep {' '.join(GRID)} trials={opts['trials']}, "
        f"reps={opts['reps']}"
    )
    try:
        res = job(opts["trials"], opts["threads"], opts["reps"], opts["seed"], not opts["no_command"])
    except (ValueError, RuntimeError) as e:
        print(error_line(PROG, e), file=sys.stderr)
        return 2
    line = json.dumps(res)
    print(line)
    return wrote(PROG, line, opts["out"])
