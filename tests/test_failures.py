"""Every failure is one line that says what to do, with a stated exit code; the API checks
its arguments with the same one-line errors, is safe from several threads and from spawned
processes (and refuses, in one line, in a child forked after the engine ran); limits are
honest; and the messages that used to mislead now tell the truth."""

from __future__ import annotations

import json
import os
import pickle
import shlex
import signal
import subprocess
import sys
import textwrap
import threading
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import runs
from runs import ARGS, N_TRIALS, ROOT, execute, interrupt_after, one_line

import swarmvec
from swarmvec import analysis, api, io, limits
from swarmvec import sweep as sweep_cli
from swarmvec.config import ConfigError

SMALL = ["sim.max_steps=300"]


class Hang(Exception):
    pass


def no_hang(seconds=120):
    """Raise Hang instead of hanging (SIGALRM in the main thread)."""

    def alarm(*_):
        raise Hang

    prev = signal.signal(signal.SIGALRM, alarm)
    signal.alarm(seconds)

    def done():
        signal.alarm(0)
        signal.signal(signal.SIGALRM, prev)

    return done


# ------------------------------------------------------------------ the API's arguments


@pytest.mark.parametrize(
    "kwargs,fragment",
    [
        (dict(chunk_steps=0), "chunk_steps=0: must be a whole number >= 1"),
        (dict(chunk_steps=-5), "chunk_steps=-5: must be a whole number >= 1"),
        (dict(chunk_steps=2.5), "chunk_steps=2.5: must be a whole number, not a float"),
        (dict(chunk_steps=True), "chunk_steps=True: must be a whole number, not a bool"),
        (dict(overrides="prey_mass=3,4.5"), "overrides='prey_mass=3,4.5': must be a list of strings"),
        (dict(overrides=[3]), "overrides[0]=3: must be a string like 'key=value'"),
        (dict(overrides=["prey_mass=3", None]), "overrides[1]=None: must be a string"),
        (dict(overrides=["prey_mass=3", 4.5]), "overrides[1]=4.5: must be a string"),
        (dict(overrides=42), "overrides=42: must be a list of strings"),
        (dict(trials=2.0), "trials=2.0: must be a whole number, not a float"),
        (dict(trials="10"), "trials='10': must be a whole number, not a str"),
        (dict(trials=0), "trials=0: must be a whole number >= 1"),
        (dict(seed=np.float64(1)), "seed=np.float64(1.0): must be a whole number"),
        (dict(seed=-1), "seed=-1: must be a whole number in [0, 2**63)"),
        (dict(seed=2**63), "seed=9223372036854775808: must be a whole number in [0, 2**63)"),
        (dict(quiet="yes"), "quiet='yes': must be True or False"),
        (dict(out=3), "out=3: must be a directory path"),
        (dict(record=1), "record=1: must be a string"),
        (dict(record="all"), "record='all': must be one of prey, robots"),
    ],
)
def test_the_api_rejects_bad_arguments_in_one_line(kwargs, fragment):
    done = no_hang(60)
    try:
        with pytest.raises(ConfigError) as e:
            swarmvec.run(**{"overrides": SMALL, "trials": 1, **kwargs})
    finally:
        done()
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith(fragment.split(":")[0]) and fragment in msg, msg


@pytest.mark.parametrize(
    "trials,seed", [(np.int64(2), np.int64(3)), (np.int32(2), np.uint64(3)), (np.int8(2), np.int16(3))]
)
def test_numpy_integers_are_accepted_for_trials_and_seed(trials, seed):
    want = swarmvec.run(SMALL, trials=2, seed=3)
    got = swarmvec.run(SMALL, trials=trials, seed=seed, quiet=np.bool_(True))
    pd.testing.assert_frame_equal(got.trials, want.trials, check_exact=True)
    assert got.manifest["master_seed"] == 3 and type(got.manifest["master_seed"]) is int


def test_run_returns_everything_it_made_and_still_unpacks_as_two_tables(tmp_path):
    out = tmp_path / "run"
    res = swarmvec.run(SMALL, trials=2, seed=1, out=out, record="robots")
    trials, traj = res  # the form users already write
    assert trials is res.trials and traj is res.trajectories and len(res) == 2
    pd.testing.assert_frame_equal(res.robots, pd.read_parquet(out / "robots.parquet"), check_exact=True)
    pd.testing.assert_frame_equal(trials, pd.read_parquet(out / "trials.parquet"), check_exact=True)
    assert res.manifest == json.loads((out / "manifest.json").read_text())
    assert res.out == out and res.plan.points[0].config["sim"]["max_steps"] == 300
    back = pickle.loads(pickle.dumps(res))
    assert back.out == out and back.manifest == res.manifest
    pd.testing.assert_frame_equal(back.robots, res.robots)
    t2, _ = back
    pd.testing.assert_frame_equal(t2, trials)
    mem = swarmvec.run(SMALL, trials=2, seed=1)
    assert mem.out is None and mem.robots is None and mem.manifest["n_trials"] == 2
    assert "2 trials" in repr(mem)


# ------------------------------------------------------------------ threads and processes


def test_several_threads_may_run_at_once(tmp_path):
    """Four threads, started together: no ConfigError about GlobalHydra, and each result is
    that of the same call made alone."""
    alone = {s: swarmvec.run(SMALL + ["prey_mass=3,4.5"], trials=2, seed=s) for s in range(4)}
    got, errors = {}, []
    start = threading.Barrier(4)

    def work(s):
        try:
            start.wait()
            out = tmp_path / f"t{s}" if s % 2 else None
            got[s] = swarmvec.run(SMALL + ["prey_mass=3,4.5"], trials=2, seed=s, out=out)
        except BaseException as e:  # noqa: BLE001
            errors.append(f"{type(e).__name__}: {e}")

    threads = [threading.Thread(target=work, args=(s,)) for s in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=300)
    assert not errors, errors
    for s in range(4):
        pd.testing.assert_frame_equal(got[s].trials, alone[s].trials, check_exact=True)
        pd.testing.assert_frame_equal(got[s].trajectories, alone[s].trajectories, check_exact=True)


def test_run_inside_an_application_that_uses_hydra_itself(tmp_path):
    """A user's own Hydra (initialize_config_dir on their conf) is set aside and restored."""
    from hydra import compose, initialize_config_dir

    conf = tmp_path / "myconf"
    conf.mkdir()
    (conf / "app.yaml").write_text("lr: 0.1\n")
    with initialize_config_dir(config_dir=str(conf), version_base="1.3"):
        res = swarmvec.run(SMALL, trials=1)
        assert len(res.trials) == 1
        assert compose(config_name="app").lr == 0.1  # theirs still works


MP_SCRIPT = textwrap.dedent("""
    import multiprocessing as mp, sys, json
    import swarmvec
    from swarmvec.config import ConfigError

    def one(seed):
        return swarmvec.run(["sim.max_steps=300"], trials=2, seed=seed)

    def same(res, here):
        return all(r.trials.equals(h.trials) and r.trajectories.equals(h.trajectories)
                   for r, h in zip(res, here))

    if __name__ == "__main__":
        method = sys.argv[1]
        report = {}
        if method == "fork-before":          # forked before this process ran the engine
            with mp.get_context("fork").Pool(2) as pool:
                res = pool.map_async(one, [1, 2]).get(timeout=120)
            report["same"] = same(res, [one(s) for s in (1, 2)])
        else:
            here = [one(s) for s in (1, 2)]       # the engine runs in this process first
            with mp.get_context("spawn" if method == "spawn" else "fork").Pool(2) as pool:
                try:
                    report["same"] = same(pool.map_async(one, [1, 2]).get(timeout=120), here)
                except ConfigError as e:
                    report["error"] = str(e)
                except mp.TimeoutError:
                    report["error"] = "hang"
        print(json.dumps(report))
""")


@pytest.mark.slow
@pytest.mark.parametrize("method", ["spawn", "fork-after", "fork-before"])
def test_multiprocessing_spawn_works_and_fork_after_a_run_is_refused(tmp_path, method):
    script = tmp_path / "mp_run.py"
    script.write_text(MP_SCRIPT)
    p = subprocess.run(
        [sys.executable, str(script), method],
        env=runs.env(),
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert p.returncode == 0, p.stderr[-3000:]
    report = json.loads(p.stdout.strip().splitlines()[-1])
    if method in ("spawn", "fork-before"):
        assert report == {"same": True}
    else:
        assert "forked" in report["error"] and "get_context('spawn')" in report["error"]
        assert "\n" not in report["error"]


# ------------------------------------------------------------------ one-line failures


def test_a_very_long_out_is_one_line_and_exit_2(tmp_path, capsys):
    out = tmp_path / ("x" * 4000)
    rc = sweep_cli.main([*ARGS, f"out={out}"])
    line = one_line(capsys.readouterr().err)
    assert rc == 2 and "file name too long" in line.lower() and len(line) < 400
    assert os.listdir(tmp_path) == []


def test_the_memory_estimate_counts_the_state_of_every_trial():
    from conftest import compose

    from swarmvec import state as S

    cfg = compose("sim.max_steps=1")
    est = limits.estimate([cfg], 1000, "prey", 3)
    per_state = sum(a.nbytes for a in S.allocate(1, 5, len(cfg["strategy"]["states"])))
    assert est.state == 1000 * per_state and per_state > 500
    assert est.n_samples == 1  # one sample (t = 0) within one step
    assert est.records == 1000 * sum(a.nbytes for a in S.allocate_records(1, 1, 5, False))
    assert est.peak >= 2 * est.state + 2 * est.records
    robots = limits.estimate([compose("sim.max_steps=1000")], 10, "robots", 3)
    assert robots.n_samples == 101
    assert robots.records == 10 * sum(a.nbytes for a in S.allocate_records(1, 101, 5, True))
    with pytest.raises(ConfigError, match=r"trials=1000: 1000 trials need ~.* \(state "):
        limits.check([cfg], 1000, "prey", 3, have=(est.peak, "the cgroup memory limit"))
    limits.check([cfg], 1000, "prey", 3, have=(2 * est.peak, "MemAvailable"))


@pytest.mark.slow
def test_a_hundred_million_tiny_trials_are_refused_before_anything_is_allocated(tmp_path):
    """sim.max_steps=1 makes the records tiny; the state alone does not fit. A real process
    with its address space capped, so a missed check fails instead of swapping."""
    code = (
        "import resource, sys; resource.setrlimit(resource.RLIMIT_AS, (6 * 2**30, 6 * 2**30));"
        "from swarmvec import sweep; sys.exit(sweep.main(sys.argv[1:]))"
    )
    p = subprocess.run(
        [
            sys.executable,
            "-c",
            code,
            "trials=100000000",
            "sim.max_steps=1",
            f"out={tmp_path / 'o'}",
            "quiet=true",
        ],
        env=runs.env(),
        capture_output=True,
        text=True,
        timeout=300,
    )
    line = one_line(p.stderr)
    assert p.returncode == 2 and "trials=100000000: 100000000 trials need" in line
    assert "state" in line and "available" in line and not (tmp_path / "o").exists()


def test_a_benchmarks_batches_are_counted_without_tables():
    """bench and bench sidebyside build batches and no tables: State and Records, two or
    four batches at once."""
    from swarmvec import bench

    cfgs = bench.scenario_configs(2000)
    est = limits.estimate(cfgs, 256, "none", 0)
    assert limits.check_engine(cfgs, 256) == 2 * (est.state + est.records)
    assert limits.check_engine(cfgs, 256, batches=4, have=(10 * 2**30, "x")) == 4 * (est.state + est.records)
    need = 2 * (est.state + est.records)
    limits.check_engine(cfgs, 256, have=(int(need / limits.SHARE) + 1, "MemAvailable"))
    line = r"^trials=256: 2 batches of 256 trials need ~.* \(state .* each\), "
    with pytest.raises(ConfigError, match=line):
        limits.check_engine(cfgs, 256, have=(int(need / limits.SHARE) - 1, "MemAvailable"))


@pytest.mark.parametrize("mode", [[], ["sidebyside"]])
def test_a_bench_too_big_for_memory_is_one_line_before_anything_is_allocated(mode):
    """Under a capped address space, so that a missed check fails (MemoryError) instead of
    swapping; sidebyside refuses before it loads (and compiles) the old engine."""
    code = (
        "import resource, sys; resource.setrlimit(resource.RLIMIT_AS, (6 * 2**30, 6 * 2**30));"
        "from swarmvec import bench; sys.exit(bench.main(sys.argv[1:]))"
    )
    p = subprocess.run(
        [sys.executable, "-c", code, *mode, "trials=100000000", "steps=10"],
        env=runs.env(),
        capture_output=True,
        text=True,
        timeout=300,
    )
    line = one_line(p.stderr)
    assert p.returncode == 2, p.stderr
    assert "trials=100000000: " in line and " batches of 100000000 trials need" in line
    assert "available" in line and line.endswith("lower trials")


def _tree(root: Path, files: dict) -> Path:
    for rel, text in files.items():
        p = root / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text)
    return root


MEMINFO = "MemTotal: 16000000 kB\nMemFree: 1000000 kB\nMemAvailable: 8000000 kB\n"


@pytest.mark.parametrize(
    "cgroup,sysfs,want",
    [
        # no limit: MemAvailable (8 GB of 16 GB total: what is free, not what is installed)
        ("0::/user.slice\n", {"user.slice/memory.max": "max\n"}, (8000000 * 1024, "MemAvailable")),
        # cgroup v2 limit of 2 GB with 0.5 GB used, under a parent without one
        (
            "0::/job/x\n",
            {
                "job/x/memory.max": f"{2 * 2**30}\n",
                "job/x/memory.current": f"{2**29}\n",
                "job/memory.max": "max\n",
            },
            (2 * 2**30 - 2**29, "the cgroup memory limit"),
        ),
        # the tighter limit is the parent's
        (
            "0::/job/x\n",
            {
                "job/x/memory.max": f"{4 * 2**30}\n",
                "job/x/memory.current": "0\n",
                "job/memory.max": f"{2**30}\n",
                "job/memory.current": f"{2**28}\n",
            },
            (2**30 - 2**28, "the cgroup memory limit"),
        ),
        # cgroup v1, path not visible inside the container: the mount's root holds the limit
        (
            "4:memory:/docker/abc\n3:cpu:/\n",
            {"memory/memory.limit_in_bytes": f"{3 * 2**30}\n", "memory/memory.usage_in_bytes": f"{2**30}\n"},
            (2 * 2**30, "the cgroup memory limit"),
        ),
        # cgroup v1 "unlimited" (~2**63)
        (
            "4:memory:/\n",
            {"memory/memory.limit_in_bytes": "9223372036854771712\n"},
            (8000000 * 1024, "MemAvailable"),
        ),
    ],
)
def test_the_memory_available_is_the_least_of_memavailable_and_the_cgroup_room(tmp_path, cgroup, sysfs, want):
    proc = _tree(tmp_path / "proc", {"meminfo": MEMINFO, "self/cgroup": cgroup})
    sys_fs = _tree(tmp_path / "cg", sysfs)
    assert limits.available(proc, sys_fs) == want


def test_output_to_a_closed_pipe_is_quiet(tmp_path):
    """`| head` / `| true`: the reader has gone when the table is printed."""
    for reader in ("head -1", "true"):
        out = tmp_path / reader.split()[0]
        cmd = (
            f"{sys.executable} -m swarmvec.sweep {' '.join(ARGS)} out={out} 2>{tmp_path}/err"
            f" | {reader} >/dev/null; echo ${{PIPESTATUS[0]}}"
        )
        p = subprocess.run(
            ["bash", "-c", cmd], env=runs.env(), cwd=ROOT, capture_output=True, text=True, timeout=300
        )
        err = (tmp_path / "err").read_text()
        assert "Traceback" not in err and "BrokenPipe" not in err and err.strip() == "", err
        assert p.stdout.strip() in ("0", "141"), p.stdout
        assert (out / "manifest.json").exists()


IMPORT_INTERRUPT = textwrap.dedent("""
    import runpy, sys
    TARGET = sys.argv[1]
    class Finder:
        def find_spec(self, name, path=None, target=None):
            if name == TARGET:
                raise KeyboardInterrupt        # Ctrl-C while this module loads
            return None
    sys.meta_path.insert(0, Finder())
    sys.argv = ["swarmvec.sweep", *sys.argv[2:]]
    runpy.run_module("swarmvec.sweep", run_name="__main__", alter_sys=True)
""")


@pytest.mark.parametrize("module", ["numba", "hydra", "pandas", "pyarrow"])
def test_ctrl_c_during_the_imports_is_one_line(tmp_path, module):
    script = tmp_path / "run.py"
    script.write_text(IMPORT_INTERRUPT)
    p = subprocess.run(
        [sys.executable, str(script), module, *ARGS, f"out={tmp_path / 'o'}"],
        env=runs.env(),
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert p.returncode == 130, p.stderr[-2000:]
    assert one_line(p.stderr) == "swarmvec.sweep: interrupted; nothing written"
    assert not (tmp_path / "o").exists()


def test_the_command_module_imports_nothing_heavy_until_main_runs():
    """What lets a Ctrl-C during the imports be caught: they happen inside main()."""
    code = (
        "import sys, swarmvec, swarmvec.sweep; "
        "print(sorted(m for m in ('numba', 'hydra', 'pandas', 'pyarrow', 'numpy') "
        "if m in sys.modules))"
    )
    p = subprocess.run(
        [sys.executable, "-c", code], env=runs.env(), capture_output=True, text=True, timeout=120
    )
    assert p.stdout.strip() == "[]", p.stdout + p.stderr


# ------------------------------------------------------------------ messages that misled


def test_a_resumed_run_counts_what_it_computed_and_what_it_found(tmp_path, capsys):
    out = tmp_path / "run"
    with pytest.raises(api.Interrupted):
        execute(out, on_chunk=interrupt_after(1))  # 2 of 6 saved
    assert sweep_cli.main([*ARGS, f"out={out}"]) == 0
    last = capsys.readouterr().out.strip().splitlines()[-1]
    assert last.startswith("4 trials computed in ") and last.endswith(
        f" s, 2 found already done in out (resumed); {N_TRIALS} in all; results in {out}"
    )
    m = json.loads((out / "manifest.json").read_text())
    assert (m["computed_trials"], m["resumed_trials"], m["n_trials"]) == (4, 2, N_TRIALS)


def test_a_fresh_run_says_how_many_trials_it_ran(tmp_path, capsys):
    assert sweep_cli.main([*SMALL, "trials=1", "quiet=true", f"out={tmp_path / 'o'}"]) == 0
    last = capsys.readouterr().out.strip().splitlines()[-1]
    assert last.startswith("1 trial in ") and last.endswith(f"; results in {tmp_path / 'o'}")


def test_the_rerun_line_holds_the_values_an_interpolation_gave(tmp_path, monkeypatch):
    monkeypatch.setenv("SWARMVEC_TEST_MASS", "4")
    res = swarmvec.run(
        [*SMALL, "prey_mass=${oc.env:SWARMVEC_TEST_MASS},3", "sim.time_limit_s_per_kg=${prey_mass}"],
        trials=1,
        out=tmp_path / "o",
    )
    rerun = res.manifest["rerun"]
    assert "${oc.env" not in rerun and "prey_mass=4.0,3.0" in rerun, rerun
    # an interpolation of a swept key resolves per point: it is kept as written
    assert "'sim.time_limit_s_per_kg=${prey_mass}'" in rerun
    assert rerun in (tmp_path / "o" / "config.yaml").read_text()
    # the line repeats the run, with the variable gone
    monkeypatch.delenv("SWARMVEC_TEST_MASS")
    again = swarmvec.run(shlex.split(rerun)[3:])
    pd.testing.assert_frame_equal(again.trials, res.trials, check_exact=True)


def test_analysis_of_an_incomplete_run_is_refused_naming_done_and_total(tmp_path, capsys):
    out = tmp_path / "run"
    with pytest.raises(api.Interrupted):
        execute(out, on_chunk=interrupt_after(2))  # 4 of 6 saved
    assert analysis.main([str(out)]) == 2
    line = one_line(capsys.readouterr().err)
    assert f"an incomplete run (4 of {N_TRIALS} trials done, no manifest.json)" in line
    with pytest.raises(io.ResultsError, match="4 of 6 trials done"):
        analysis.load(out)
    with pytest.warns(UserWarning, match="incomplete run: 4 of 6 trials done"):
        trials, _ = analysis.load(out, partial=True)
    assert len(trials) == 4


def test_an_interrupted_run_with_every_trial_done_is_no_biased_sample(tmp_path, capsys):
    """Stopped after its last trial was saved and before its manifest: its trials are all there,
    so it is not called a biased sample (it was: '6 of 6 trials done ... a biased sample')."""
    out = tmp_path / "run"
    with pytest.raises(api.Interrupted):
        execute(out, on_chunk=interrupt_after(3))  # 6 of 6 saved
    assert analysis.main([str(out)]) == 2
    line = one_line(capsys.readouterr().err)
    assert f"an incomplete run ({N_TRIALS} of {N_TRIALS} trials done, no manifest.json)" in line
    assert "biased" not in line and "run the same sweep command again to finish it" in line
    with pytest.warns(UserWarning, match="incomplete run: 6 of 6 trials done, no manifest.json yet") as w:
        trials, _ = analysis.load(out, partial=True)
    assert not any("biased" in str(x.message) for x in w) and len(trials) == N_TRIALS


@pytest.mark.slow
def test_multirun_with_out_writes_only_there(tmp_path):
    """-m ... out=DIR: the jobs' results in DIR/0, DIR/1, Hydra's records in DIR/.hydra, and
    nothing (no multirun/ tree) in the working directory; overrides may come before -m."""
    work = tmp_path / "cwd"
    work.mkdir()
    p = runs.command("prey_mass=3,4.5", "-m", *SMALL, "trials=1", "quiet=true", "out=res", cwd=work)
    out, err = p.communicate(timeout=300)
    assert p.returncode == 0, err
    assert sorted(os.listdir(work)) == ["res"]
    assert sorted(os.listdir(work / "res")) == [".hydra", "0", "1"]
    for k, mass in ((0, 3.0), (1, 4.5)):
        t = pd.read_parquet(work / "res" / str(k) / "trials.parquet")
        assert t["prey_mass"].tolist() == [mass]


@pytest.mark.parametrize(
    "exc,fragment",
    [
        (MemoryError(), "out of memory while running"),
        (RuntimeError("boom"), "unexpected RuntimeError: boom (a bug in swarmvec"),
    ],
)
def test_an_unexpected_error_is_one_line_too(tmp_path, capsys, monkeypatch, exc, fragment):
    def broken(*a, **kw):
        raise exc

    monkeypatch.setattr(api.B, "run", broken)
    rc = sweep_cli.main([*ARGS, f"out={tmp_path / 'o'}"])
    assert rc == sweep_cli.EXIT_BUG == 70
    assert fragment in one_line(capsys.readouterr().err)
    assert not (tmp_path / "o").exists()  # it had saved nothing: nothing is left
