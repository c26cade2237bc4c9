"""swarmvec.bench end to end, tiny: the JSON line's keys, and the guard that every timed
trial made exactly the steps asked for."""

import json
import math
import os
import time
from pathlib import Path

import pytest
from runs import one_line

from swarmvec import bench

KEYS = {
    "robot_steps_per_s",
    "trials",
    "robots",
    "steps",
    "threads",
    "compile_s",
    "wall_s",
    "sim_s_per_s",
    "trials_per_s",
    "threading_layer",
    "peak_rss_mb",
    "robot_steps",
}


def test_bench_main_json(capsys, tmp_path):
    out = tmp_path / "bench.json"
    assert bench.main(["trials=4", "steps=50", "reps=1", "--out", str(out)]) == 0
    res = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert KEYS <= set(res)
    assert (res["trials"], res["robots"], res["steps"]) == (4, 5, 50)
    assert res["robot_steps_per_s"] > 0 and res["wall_s"] > 0
    assert json.loads(out.read_text()) == res


def test_bench_every_trial_makes_all_steps():
    """run_bench raises unless b.state.step == steps for every trial (none finished): it
    passes on the real engine and fails when a timed advance falls one step short."""
    res = bench.run_bench(trials=2, steps=30, threads=1, reps=1, verbose=False)
    assert res["threads"] == 1


def test_bench_refuses_a_run_that_made_fewer_steps(monkeypatch):
    real = bench._advance
    monkeypatch.setattr(bench, "_advance", lambda b, steps: real(b, steps - 1))
    with pytest.raises(RuntimeError, match="expected exactly 30"):
        bench.run_bench(trials=2, steps=30, threads=1, reps=1, verbose=False)


def test_job_bench_splits_the_sweep_into_its_stages():
    from swarmvec import bench_job

    res = bench_job.job(trials=1, threads=(1,), reps=1, command=False, verbose=False)
    ip = res["by_threads"]["1"]["in_process"]
    stages = ip["stages_s"]
    assert set(stages) == set(bench_job.STAGES)
    assert sum(stages.values()) == pytest.approx(ip["wall_s"]["median"], rel=1e-6)
    assert stages["engine"] > 0 and stages["write"] > 0 and stages["compose"] > 0
    # the parts (their tables and files) are made on the writer's thread, beside the engine
    beside = ip["beside_engine_s"]
    assert set(beside) == {"tables", "write"} and beside["tables"] > 0 and beside["write"] > 0
    # 4 grid points x 1 trial of the default sweep: real trials, tens of thousands of steps
    assert ip["robot_steps"] > 4 * 5 * 10_000
    assert ip["engine"]["robot_steps_per_s"]["median"] == pytest.approx(
        ip["robot_steps"] / stages["engine"], rel=1e-9
    )
    # one thread: about one core (not two); a few per cent over is the VM's CPU accounting
    # and Numba's idle pool threads (1.0505 in CI on 2026-12-15, with ~1 s of engine wall)
    assert 0 < ip["engine"]["cores_busy"]["median"] <= 1.2


def test_alternate_swaps_the_order_every_repetition():
    from swarmvec import bench_job

    calls = []
    a, b = bench_job.alternate(
        lambda: calls.append("a") or len(calls), lambda: calls.append("b") or -len(calls), 4
    )
    assert calls == ["a", "b", "b", "a", "a", "b", "b", "a"]
    assert a == [1, 4, 5, 8] and b == [-2, -3, -6, -7]


def test_machine_scaling_runs_the_reference_kernel_alone_and_on_threads_at_once():
    from swarmvec import bench, bench_job

    # with the GIL held the copies would take turns, and the machine would read 1x at best
    assert bench._reference_kernel.targetoptions["nogil"] is True
    # the arithmetic, on a stand-in whose duration the host's load cannot change: a sleep
    # needs no core, so k copies at once take as long as one, and the machine reads k x.
    # (Timing the real kernel here read 0.49 for one thread against itself in CI on
    # 2026-12-15: its 4 ms runs are within one scheduling stall of the shared host. 50 ms
    # sleeps read 1.01 for two copies in CI on 2026-12-17, the host loaded some 4x over: a
    # start delayed by a time slice. The sleeps are 0.2 s, and the bounds tell copies run
    # together from copies run in turn, which read 1x at most.)
    assert 0.8 < bench_job.machine_scaling(1, reps=3, iters=0.2, kernel=time.sleep) < 1.25
    assert 1.4 < bench_job.machine_scaling(2, reps=3, iters=0.2, kernel=time.sleep) < 2.5
    # the copies are started together, not one after another (that would read 1x)
    assert 1.8 < bench_job.machine_scaling(3, reps=3, iters=0.2, kernel=time.sleep) < 3.75
    # and the real kernel is timed: a figure, whatever the host is doing now
    two = bench_job.machine_scaling(2, reps=1, iters=300_000)
    assert 0 < two < math.inf


def test_job_bench_reports_the_machine_beside_its_scaling():
    from swarmvec import bench_job

    res = bench_job.job(trials=1, threads=(1, 2), reps=1, command=False, verbose=False, beside=(4, 300))
    assert set(res["scaling"]) == {"engine", "end_to_end"}
    m = res["machine_scaling"]
    # figures, whatever the shared host does meanwhile (machine_scaling's arithmetic is tested
    # above on a stand-in; a median of 0.35 s runs can read above 2 when the lone run is slowed)
    assert m["threads"] == 2 and 0.2 < m["before"] < 3.0 and 0.2 < m["after"] < 3.0
    assert set(res["beside_load"]) == {"alone_s", "beside_s", "slowdown", "load_calls"}


def test_beside_load_runs_the_engine_alone_and_beside_a_load_that_runs_meanwhile():
    import threading

    from swarmvec import bench_job

    before = threading.active_count()
    res = bench_job.beside_load(reps=2, trials=8, steps=600)
    assert threading.active_count() == before  # the load's thread is stopped and joined
    assert res["alone_s"] > 0 and res["beside_s"] > 0
    # the load ran while the engine did (without the GIL: it is not queued behind it), at
    # least once per loaded run
    assert res["load_calls"] >= 2
    assert 0.3 < res["slowdown"] < 5.0


@pytest.mark.slow
def test_sidebyside_runs_both_engines_on_the_same_trials():
    from swarmvec import bench_compare

    res = bench_compare.compare(trials=2, steps=60, threads=1, reps=2, starts=(0, 300), verbose=False)
    assert set(res["phases"]) == {"0", "300"}
    for ph in res["phases"].values():
        assert len(ph["ratios"]) == 2 and ph["ratio"] > 0
    assert res["ratio"] == min(ph["ratio"] for ph in res["phases"].values())


def test_ci_reference_checks_fail_a_30_percent_slowdown_and_pass_the_noise():
    import json

    from swarmvec import bench_ci

    base = json.loads(bench.BASELINE.read_text())
    noise = base["noise"]
    for name in ("micro", "job"):
        lo, hi = noise[f"{name}_spread"]
        assert lo > min(bench_ci.TOLERANCE, bench_ci.MICRO_TOLERANCE), name  # noise above the floors

    def res(f_micro, f_job):
        return {
            "micro": {"ratio": f_micro * base["micro"]["ratio"]},
            "job": {"ratio": f_job * base["job"]["ratio"]},
        }

    assert bench_ci.check(res(1.0, 1.0), base)[0]
    assert bench_ci.check(res(0.75, 1.0), base)[0]  # the micro's drift measured on 2026-12-14
    assert bench_ci.check(res(min(noise["micro_spread"]), min(noise["job_spread"])), base)[0]
    assert not bench_ci.check(res(0.68, 1.0), base)[0]  # a 32 % slower micro figure
    assert bench_ci.check(res(1.0, 0.826), base)[0]  # unchanged code in CI on 2026-12-15
    assert not bench_ci.check(res(1.0, 0.68), base)[0]  # a 32 % slower job (20 %: the pin's check)


def test_ci_job_against_the_pin_passes_the_noise_and_fails_a_20_percent_slowdown():
    import json

    from swarmvec import bench_ci

    base = json.loads(bench.BASELINE.read_text())
    ok = {k: {"ratio": base[k]["ratio"]} for k in ("micro", "job")}

    def res(pinned):
        return {**json.loads(json.dumps(ok)), "pinned": {"rev": "0" * 40, "ratio": pinned}}

    assert bench_ci.check(res(1.0), base)[0]
    # the lowest pair of identical code in the noise measured on 2026-12-15 (a median of 7 lies higher)
    assert bench_ci.check(res(min(base["noise"]["pinned_pairs"])), base)[0]
    assert not bench_ci.check(res(0.8), base)[0]  # a 20 % slower job
    passed, lines = bench_ci.check(res(0.8), base)
    assert any("job vs pin" in ln and "FAIL" in ln for ln in lines)


def test_ci_pairs_alternate_and_refuse_a_pin_that_does_other_work(tmp_path):
    from swarmvec import bench_ci, revision

    calls = []
    cpu = {"this": iter([9.0, 4.0, 4.0, 5.0]), "pin": iter([9.0, 4.4, 4.8, 5.0])}

    def run(root, out):
        name = "this" if root == revision.ROOT else "pin"
        calls.append(name)
        return next(cpu[name]), 1000

    r = bench_ci.paired(pairs=3, run=run, verbose=False)
    assert calls == ["pin", "this"] + ["this", "pin", "pin", "this", "this", "pin"]  # warm-up first
    assert r["ratios"] == pytest.approx([1.1, 1.2, 1.0])
    assert r["ratio"] == pytest.approx(1.1)
    assert r["rev"] == revision.resolve(bench_ci.PIN_REV)

    def other_work(root, out):
        return 1.0, 1000 if root == revision.ROOT else 999

    with pytest.raises(RuntimeError, match="did other work"):
        bench_ci.paired(pairs=1, run=other_work, verbose=False)


def test_the_pins_tree_runs_as_swarmvec_and_the_job_command_counts_its_work(tmp_path):
    """revision.tree's package is the one a command with it on PYTHONPATH imports; _sweep runs
    the job as a command and reads back the robot-steps of its trials."""
    import subprocess
    import sys

    import pandas as pd

    from swarmvec import bench_ci, revision

    t = revision.tree(bench_ci.PIN_REV)
    assert (t / "swarmvec" / "__init__.py").is_file() and (t / "conf" / "config.yaml").is_file()
    got = subprocess.run(
        [sys.executable, "-c", "import swarmvec; print(swarmvec.__file__)"],
        env={**os.environ, "PYTHONPATH": str(t)},
        cwd=t,
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()
    assert Path(got).resolve().is_relative_to(t.resolve())

    cpu, steps = bench_ci._sweep(revision.ROOT, tmp_path / "job")
    tr = pd.read_parquet(tmp_path / "job" / "trials.parquet")
    assert len(tr) == 4 * bench_ci.JOB_TRIALS and set(tr["n_robots"]) == {5}
    assert steps == int((tr["steps"] * tr["n_robots"]).sum()) and cpu > 0


def test_ci_with_a_pin_that_is_not_a_commit_fails_at_once_in_one_line(monkeypatch, capsys):
    from swarmvec import bench_ci

    monkeypatch.setattr(bench_ci, "PIN_REV", "no-such-commit")
    monkeypatch.setattr(bench_ci, "measure", lambda: pytest.fail("measured before checking the pin"))
    assert bench_ci.main(str(bench.BASELINE), None, None) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert (
        len(err) == 1
        and err[0].startswith("swarmvec.bench --ci: error: git rev-parse")
        and "no-such-commit" in err[0]
    )


def test_vcpu_probe_times_the_kernels_and_the_engine_in_every_case(capsys, monkeypatch):
    probe = _experiment("vcpu_probe")  # experiments/vcpu_probe.py
    # shorter timed work, every case still timed: each kernel's run is its ~10 ms load unit
    # (not ~0.4 s), and this process's engine runs stop at 2000 steps (the second process
    # runs the script as it is)
    monkeypatch.setattr(probe, "KERNELS", {k: (f, unit, unit) for k, (f, _, unit) in probe.KERNELS.items()})
    configs = probe._configs

    def short():
        cfgs = configs()
        for c in cfgs:
            c["sim"]["max_steps"] = 2000
        return cfgs

    monkeypatch.setattr(probe, "_configs", short)
    assert probe.main(["--trials", "1", "--reps", "1"]) == 0
    out = capsys.readouterr().out
    for name in probe.KERNELS:
        assert f"  {name} " in out
        assert f"beside {name} " in out
    # the second process's run is read from its output: a child that printed nothing fails
    assert "two processes" in out and "two threads, 2x work" in out
    assert out.count("x slower") == len(probe.KERNELS) + 2


def _experiment(name: str):
    import importlib.util

    from swarmvec import bench

    spec = importlib.util.spec_from_file_location(name, bench.BASELINE.parent / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_compile_profile_takes_each_callees_compile_out_of_its_caller():
    prof = _experiment("compile_profile")
    # _work (0-10 s) types look (1-3 s, which types ray, 1.5-2 s) and solve (4-5 s); look again later
    events = [
        (0.0, True, "_work"),
        (1.0, True, "look"),
        (1.5, True, "ray"),
        (2.0, False, "ray"),
        (3.0, False, "look"),
        (4.0, True, "solve"),
        (5.0, False, "solve"),
        (10.0, False, "_work"),
        (11.0, True, "look"),
        (11.5, False, "look"),
    ]
    own = prof.exclusive(events)
    assert own == pytest.approx({"_work": 7.0, "look": 2.0, "ray": 0.5, "solve": 1.0})
    assert sum(own.values()) == pytest.approx(10.0 + 0.5)  # the wall the compiles took
    with pytest.raises(ValueError, match="out of order"):
        prof.exclusive([(0.0, True, "a"), (1.0, True, "b"), (2.0, False, "a")])
    assert prof.held([(0.0, True), (2.0, False), (5.0, True), (5.5, False)]) == pytest.approx(2.5)
    with pytest.raises(SystemExit, match="Numba is imported already"):
        prof.main([])  # in this process Numba is loaded: the compile would not be cold


# compile_profile.main with a stand-in for swarmvec.warm (no compile): it writes into the cold
# cache, then ends as asked; the temporary directory must be gone after each ending
_COLD_PROBE = """
import os, signal, sys, types
sys.path.insert(0, sys.argv[1])
import compile_profile

def warm():
    with open(os.path.join(os.environ["NUMBA_CACHE_DIR"], "index.nbi"), "w") as f:
        f.write("cache")
    end = sys.argv[2]
    if end == "error":
        raise RuntimeError("a compile failed")
    if end == "interrupt":
        raise KeyboardInterrupt
    if end == "sigterm":
        os.kill(os.getpid(), signal.SIGTERM)
    return 0.0

sys.modules["swarmvec.warm"] = types.SimpleNamespace(warm=warm)
sys.exit(compile_profile.main([]))
"""


@pytest.mark.parametrize("end,code", [("done", 0), ("error", 1), ("interrupt", 130), ("sigterm", 143)])
def test_compile_profile_removes_its_temporary_cache_however_it_ends(tmp_path, end, code):
    import subprocess
    import sys

    import runs

    from swarmvec import bench

    temp = tmp_path / "tmp"
    temp.mkdir()
    env = dict(runs.env(), TMPDIR=str(temp))
    env.pop("NUMBA_CACHE_DIR", None)
    p = subprocess.run(
        [sys.executable, "-c", _COLD_PROBE, str(bench.BASELINE.parent), end],
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert p.returncode == code, p.stderr
    assert list(temp.iterdir()) == []
    if end == "done":
        assert "functions compiled" in p.stdout


def test_bench_calls_the_first_advance_warm_once_the_engine_is_in_numbas_cache(monkeypatch, tmp_path):
    """`compile` is "warm" when Numba's on-disk cache holds the engine (engine._work, what
    engine.advance runs), "cold" when the cache holds none; it read "cold" always while it
    looked for an entry of a function that no longer exists (engine._advance)."""
    bench.run_bench(trials=1, steps=2, threads=1, reps=1, verbose=False)  # the engine is now cached
    assert bench.run_bench(trials=1, steps=2, threads=1, reps=1, verbose=False)["compile"] == "warm"
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))  # an empty cache
    assert not bench._cache_has_engine()


def test_warm_help_prints_its_usage_and_an_argument_is_refused_without_compiling(capsys, monkeypatch):
    """`python -m swarmvec.warm --help` compiled instead of saying what it does."""
    from swarmvec import warm

    monkeypatch.setattr(warm, "warm", lambda: pytest.fail("compiled"))
    assert warm.main(["--help"]) == 0
    assert capsys.readouterr().out.startswith("Compile the engine into Numba's on-disk cache")
    assert warm.main(["trials=3"]) == 2
    err = capsys.readouterr().err
    assert err == "swarmvec.warm: error: unexpected argument 'trials=3': it takes none (--help)\n"


# every bad argument of every bench mode: (arguments, what the one stderr line names)
BAD_ARGS = {
    "unknown key": (["trals=5"], "trals: unknown key; did you mean trials?"),
    "not a number": (["trials=x"], "trials=x: must be a whole number >= 1"),
    "reps=0": (["reps=0"], "reps=0: must be a whole number >= 1"),
    "too many threads": (["threads=999"], "threads=999: must be a whole number in 1.."),
    "negative seed": (["seed=-1"], "seed=-1: must be a whole number in [0, 2**63)"),
    "negative start": (["start=-1"], "start=-1: must be a whole number >= 0"),
    "unknown word": (["nosuch"], "'nosuch': unknown argument; give KEY=VALUE"),
    "mode not first": (["trials=5", "job"], "job: a mode comes first"),
    "unknown option": (["--frob"], "--frob: unknown option; options: -h/--help, --version, --ci"),
    "--out without a file": (["--out"], "--out: needs a file"),
    "--out a directory": (["--out", "DIR"], "is a directory; give a file"),
    "--out in no directory": (["--out", "DIR/no/such.json"], "is not a directory; give a file in one"),
    "a key with --ci": (["--ci", "trials=3"], "trials=3: not with --ci"),
    "--baseline without --ci": (["--baseline", "DIR/b.json"], "--baseline: only with --ci"),
    "--baseline missing": (["--ci", "--baseline", "DIR/none.json"], "cannot read it"),
    "--baseline not one": (["--ci", "--baseline", "DIR/other.txt"], "not a baseline of swarmvec.bench"),
    "--write-baseline over another file": (
        ["--write-baseline", "DIR/other.txt"],
        "exists and is not a baseline",
    ),
    "job threads=x": (["job", "threads=x"], "threads=x: must be whole numbers in 1.."),
    "job threads twice": (["job", "threads=1,1"], "threads=1,1: lists 1 twice"),
    "job reps=0": (["job", "reps=0"], "reps=0: must be a whole number >= 1"),
    "job unknown word": (["job", "nosuch"], "'nosuch': unknown argument"),
    "job unknown option": (["job", "--frob"], "--frob: unknown option"),
    "job --out": (["job", "--out"], "--out: needs a file"),
    "sidebyside no such rev": (["sidebyside", "rev=nonexistent"], "rev=nonexistent: git rev-parse"),
    "sidebyside empty rev": (["sidebyside", "rev="], "rev=: empty; give a git revision"),
    "sidebyside reps=0": (["sidebyside", "reps=0"], "reps=0: must be a whole number >= 1"),
    "sidebyside start=x": (["sidebyside", "start=0,x"], "start=0,x: must be whole numbers >= 0"),
    "sidebyside start twice": (["sidebyside", "start=0,0"], "start=0,0: lists 0 twice"),
    "sidebyside --min-ratio x": (["sidebyside", "--min-ratio", "x"], "--min-ratio x: must be a number >= 0"),
    "sidebyside --min-ratio missing": (["sidebyside", "--min-ratio"], "--min-ratio: needs a number"),
    # a negative number is the option's value, refused as such (it said "needs a number")
    "sidebyside --min-ratio -1": (
        ["sidebyside", "--min-ratio", "-1"],
        "--min-ratio -1: must be a number >= 0",
    ),
    "sidebyside --out then an option": (["sidebyside", "--out", "--min-ratio", "1"], "--out: needs a file"),
}


@pytest.mark.parametrize("case", list(BAD_ARGS))
def test_every_bad_argument_of_every_mode_is_one_line_exit_2_before_anything_runs(
    case, tmp_path, monkeypatch, capsys
):
    """A bad key, value, word or option of the bench, its job, its side-by-side or its CI
    check is one stderr line naming it and what is allowed, exit 2, with nothing printed,
    measured or written. They were two lines (the error, then a usage line), and the bench's
    own exited 1 (SystemExit with the text); sidebyside rev=... printed its banner and
    reps=0 compiled both engines before failing; a --baseline that --ci cannot read failed
    after the minute of measuring, and --write-baseline overwrote any file."""
    from swarmvec import bench_ci, bench_compare, bench_job

    for mod, name in (
        (bench, "run_bench"),
        (bench_job, "job"),
        (bench_compare, "compare"),
        (bench_ci, "measure"),
    ):
        monkeypatch.setattr(mod, name, lambda *a, _n=name, **k: pytest.fail(f"{_n} ran"))
    (tmp_path / "other.txt").write_text("not a baseline\n")
    argv, words = BAD_ARGS[case]
    argv = [a.replace("DIR", str(tmp_path)) for a in argv]
    before = sorted(os.listdir(tmp_path))
    try:
        rc = bench.main(argv)
    except SystemExit as e:
        rc = e.code
    out, err = capsys.readouterr()
    prog = "swarmvec.bench" + (f" {argv[0]}" if argv[0] in ("job", "sidebyside") else "")
    assert rc == 2, (rc, err)
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"{prog}: error: ") and words in lines[0], err
    assert out == ""
    assert sorted(os.listdir(tmp_path)) == before
    assert (tmp_path / "other.txt").read_text() == "not a baseline\n"


def test_the_bench_command_with_a_bad_argument_exits_2_in_one_line():
    """As a command: exit 2 (it was 1, the exit code of a SystemExit with a message)."""
    from runs import process

    p = process("-m", "swarmvec.bench", "nosuch", timeout=120)
    assert p.returncode == 2 and p.stdout == "", p
    assert p.stderr.count("\n") == 1 and p.stderr.startswith("swarmvec.bench: error: 'nosuch'"), p.stderr


@pytest.mark.parametrize(
    "code, words",
    [
        ("raise ValueError('bad thing')", "exited 1: ValueError: bad thing"),
        (
            "import sys; sys.exit('swarmvec.sweep: error: trials=0: must be >= 1')",
            "exited 1: swarmvec.sweep: error: trials=0",
        ),
        ("import os; os._exit(74)", "exited 74 and said nothing"),
        ("import os, signal; os.kill(os.getpid(), signal.SIGKILL)", "was killed by signal 9"),
    ],
    ids=["traceback", "its-error", "silent", "killed"],
)
def test_a_job_command_that_fails_is_said_in_one_line(code, words, tmp_path):
    """The job's sweep run as a command (bench job, bench --ci's pinned job) that fails: one
    line with its exit and the last line it wrote (a traceback's exception, or its own
    error). It was the last 500 characters of its stderr, a traceback's many lines."""
    from swarmvec import bench_job

    tree = tmp_path / "tree"
    (tree / "swarmvec").mkdir(parents=True)
    (tree / "swarmvec" / "__init__.py").write_text("")
    (tree / "swarmvec" / "sweep.py").write_text(code + "\n")
    with pytest.raises(bench_job.CommandFailed) as e:
        bench_job._command([], tmp_path / "out", 1, root=tree, who="swarmvec.bench job")
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith(f"swarmvec.bench job: the command from {tree} "), msg
    assert words in msg, msg


# every --out FILE of the bench's modes: (arguments, the option, who refuses it, who writes it)
OUT_ARGS = {
    "bench": (["trials=1", "steps=10", "reps=1", "--out"], "--out", "swarmvec.bench", "swarmvec.bench"),
    "job": (["job", "--out"], "--out", "swarmvec.bench job", "swarmvec.bench job"),
    "sidebyside": (["sidebyside", "--out"], "--out", *["swarmvec.bench sidebyside"] * 2),
    "ci": (["--ci", "--out"], "--out", "swarmvec.bench", "swarmvec.bench --ci"),
    "write-baseline": (["--write-baseline"], "--write-baseline", "swarmvec.bench", "swarmvec.bench --ci"),
}


def _out_case(mode: str, target: str, fidelity):
    """(main, argv, the option, who refuses it, who writes it) of `mode` with `target`."""
    if mode == "fidelity":
        return fidelity.main, ["--out", target], "argument --out:", "fidelity", "fidelity"
    argv, option, refuses, writes = OUT_ARGS[mode]
    return bench.main, [*argv, target], option, refuses, writes


def _fake_runs(monkeypatch):
    """Every bench mode's and fidelity's measuring replaced by a small result, no run."""
    from swarmvec import bench_ci, bench_compare, bench_job, revision

    monkeypatch.setattr(bench, "run_bench", lambda *a, **k: {"robot_steps_per_s": 1.0})
    monkeypatch.setattr(bench_job, "job", lambda *a, **k: {"wall_s": 1.0})
    monkeypatch.setattr(bench_compare, "compare", lambda *a, **k: {"ratio": 1.0})
    monkeypatch.setattr(bench_ci, "measure", lambda *a, **k: {"micro": {"ratio": 1.0}, "job": {"ratio": 1.0}})
    monkeypatch.setattr(bench_ci, "paired", lambda *a, **k: {})
    monkeypatch.setattr(bench_ci, "check", lambda *a, **k: (True, []))
    monkeypatch.setattr(revision, "resolve", lambda rev: "0" * 40)
    fidelity = _experiment("fidelity")
    monkeypatch.setattr(fidelity, "run", lambda *a, **k: (None, None))
    monkeypatch.setattr(fidelity, "report", lambda *a, **k: ("the report", True))
    return fidelity


@pytest.mark.parametrize("mode", [*OUT_ARGS, "fidelity"])
def test_an_out_where_no_file_can_be_made_is_refused_before_the_run(mode, monkeypatch, capsys):
    """/proc, where os.access says yes to root: the bench ran, then died with a traceback of
    FileNotFoundError (exit 1). Now a file is tried there first: one line, exit 2, no run."""
    from swarmvec import bench_ci, bench_compare, bench_job

    fidelity = _experiment("fidelity")
    for mod, name in (
        (bench, "run_bench"),
        (bench_job, "job"),
        (bench_compare, "compare"),
        (bench_ci, "measure"),
        (fidelity, "run"),
    ):
        monkeypatch.setattr(mod, name, lambda *a, _n=name, **k: pytest.fail(f"{_n} ran"))
    monkeypatch.setattr(os, "access", lambda *a, **k: True)  # as root sees it, whoever runs this
    target = "/proc/swarmvec-out.json"
    main, argv, option, prog, _ = _out_case(mode, target, fidelity)
    try:
        rc = main(argv)
    except SystemExit as e:
        rc = e.code
    out, err = capsys.readouterr()
    assert rc == 2, (rc, err)
    want = f"{prog}: error: {option} {target}: cannot write there (a new file in /proc: "
    assert one_line(err).startswith(want), err
    assert "swarmvec bench" not in out  # no banner: nothing ran


def test_the_bench_command_refuses_an_out_in_proc_at_once():
    from runs import process

    p = process(
        "-m", "swarmvec.bench", "trials=1", "steps=10", "reps=1", "--out", "/proc/x.json", timeout=120
    )
    assert p.returncode == 2 and p.stdout == "", p
    want = "swarmvec.bench: error: --out /proc/x.json: cannot write there"
    assert one_line(p.stderr).startswith(want), p.stderr


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="needs Linux's /dev/full")
@pytest.mark.parametrize("mode", [*OUT_ARGS, "fidelity"])
def test_an_out_that_fails_at_the_end_is_one_line_exit_74(mode, monkeypatch, capsys):
    """/dev/full: writable until written, as a disk that fills during the run. It was a
    traceback of OSError after the results were printed; now one line naming the option."""
    fidelity = _fake_runs(monkeypatch)
    main, argv, option, _, prog = _out_case(mode, "/dev/full", fidelity)
    option = option.removeprefix("argument ").removesuffix(":")
    rc = main(argv)
    out, err = capsys.readouterr()
    assert rc == 74, (rc, err)
    what = "the report" if mode == "fidelity" else "the JSON line"
    want = f"{prog}: error: {option} /dev/full: cannot write it (No space left on device); {what} is above"
    assert one_line(err) == want, err
    last = out.strip().splitlines()[-1]  # the results, printed before the write
    if mode == "fidelity":
        assert last == "the report", out
    else:
        assert isinstance(json.loads(last), dict), out


def test_write_out_leaves_an_earlier_file_whole_when_the_write_fails(tmp_path, monkeypatch):
    from swarmvec import cli

    f = tmp_path / "bench.json"
    f.write_text("earlier\n")
    f.chmod(0o640)

    def full(fd):
        raise OSError(28, "No space left on device")

    with monkeypatch.context() as m:
        m.setattr(os, "fsync", full)
        assert cli.write_out("new\n", str(f)) == f"--out {f}: cannot write it (No space left on device)"
    assert f.read_text() == "earlier\n" and sorted(os.listdir(tmp_path)) == ["bench.json"]
    assert cli.write_out("new\n", str(f)) is None
    assert f.read_text() == "new\n" and (f.stat().st_mode & 0o777) == 0o640
    assert sorted(os.listdir(tmp_path)) == ["bench.json"]
    (tmp_path / "link.json").symlink_to(f)  # written through, the link kept
    assert cli.write_out("linked\n", str(tmp_path / "link.json")) is None
    assert (tmp_path / "link.json").is_symlink() and f.read_text() == "linked\n"
