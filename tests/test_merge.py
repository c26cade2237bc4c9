"""`-m` works end to end with Hydra's basic and joblib launchers (with and without out=),
and `python -m swarmvec.merge` combines runs of one study - -m jobs, master seeds, sharded
and one-process runs - into one dataset whose summary has one row per grid point (pooled
over seeds, with the spread between them), refusing runs that cannot be merged."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import runs
from runs import one_line

import swarmvec
from swarmvec import analysis, api, io, merge
from swarmvec.errors import ConfigError, ResultsError

SMALL = ["sim.max_steps=3000", "prey.x_m=4.0", "prey.y_m=3.0"]  # some trials succeed
GRID = ["prey_mass=3,4.5", "recruit=on,off"]
T = 3


def merge_cli(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "swarmvec.merge", *map(str, args)],
        cwd=cwd,
        env=runs.env(),
        capture_output=True,
        text=True,
        timeout=300,
    )


@pytest.fixture(scope="module")
def batch(tmp_path_factory):
    """The grid as one batch (the numbers every -m job and merge must reproduce)."""
    out = tmp_path_factory.mktemp("batch") / "run"
    swarmvec.run([*GRID, *SMALL], trials=T, seed=0, out=out)
    return analysis.load(out)[0]


def same_trials(merged: pd.DataFrame, batch: pd.DataFrame) -> None:
    """The merged trials are the batch's (apart from the columns the merge adds)."""
    got = merged.drop(columns=[c for c in merged.columns if c not in batch.columns])
    assert list(got.columns) == list(batch.columns)
    pd.testing.assert_frame_equal(got, batch, check_exact=True)


@pytest.mark.slow
@pytest.mark.parametrize("launcher,with_out", [("basic", False), ("joblib", False), ("joblib", True)])
def test_multirun_jobs_run_and_merge_into_one_row_per_point(batch, tmp_path, launcher, with_out):
    work = tmp_path / "cwd"
    work.mkdir()
    args = ["-m", *GRID, *SMALL, f"trials={T}", "quiet=true", f"hydra/launcher={launcher}"]
    if with_out:
        args.append("out=res")
    p = runs.command(*args, cwd=work)
    _, err = p.communicate(timeout=600)
    assert p.returncode == 0, err[-3000:]
    assert "error" not in err.lower(), err[-3000:]
    sweep_dir = work / "res" if with_out else next((work / "multirun").glob("*/*"))
    jobs = sorted(d for d in sweep_dir.iterdir() if d.name.isdigit())
    assert [d.name for d in jobs] == ["0", "1", "2", "3"]
    for d in jobs:
        assert (d / "manifest.json").is_file() and (d / "trials.parquet").is_file()
        if not with_out:  # Hydra's records and log beside the results
            assert (d / ".hydra").is_dir() and (d / "sweep.log").is_file()
    # each job numbers its one grid point 0: pooled naively they would be one row
    assert analysis.summary(pd.concat([analysis.load(d)[0] for d in jobs]))["point"].nunique() == 1
    r = merge_cli(sweep_dir, "--into", tmp_path / "merged")
    assert r.returncode == 0, r.stderr
    trials, _ = analysis.load(tmp_path / "merged")
    s = analysis.summary(trials)
    assert len(s) == 4 and s["n_trials"].tolist() == [T] * 4
    assert s[["prey_mass", "recruit"]].values.tolist() == [
        [3.0, True],
        [3.0, False],
        [4.5, True],
        [4.5, False],
    ]
    same_trials(trials, batch)
    assert "4 runs, 4 grid points" in r.stdout


def test_a_multirun_sweeps_grid_keys_are_the_keys_it_varies():
    from swarmvec.config import multirun_grid_keys

    assert multirun_grid_keys(["prey_mass=3,4.5", "sim.max_steps=500"]) == ["prey_mass"]
    assert multirun_grid_keys(
        [
            "sim.max_steps=500",
            "robot.motor.gear_ratio=interval(20,30)",  # a sweeper plugin's: it varies too
            "seed=0,1",  # a run setting: never a grid column
            "n_robots=4,5",
            "n_robots=5",  # a later single value replaces the sweep
            "strategy=thesis,random_walk",
            "hydra/launcher=joblib",
            "hydra.sweep.dir=/tmp/x",
            "+hydra.sweeper.params.prey_mass='3,4.5'",  # a param: given as one (below)
        ]
    ) == ["robot.motor.gear_ratio", "strategy"]
    # a sweeper's params (sweeper_params), which every job gets before the command line's:
    # those that sweep are grid keys, a single value is config too
    params = ["prey_mass=3,4.5", "sim.max_steps=400", "n_robots=range(4,6)", "recruit=on"]
    assert multirun_grid_keys(["recruit=on,off", "n_robots=5"], params) == ["prey_mass", "recruit"]


SWEEPER = "_target_: hydra._internal.core_plugins.basic_sweeper.BasicSweeper\nmax_batch_size: null\n"
PARAMS = "+hydra.sweeper.params"


def sweeper_files(conf: Path, params: str) -> Path:
    """conf/hydra/sweeper/file.yaml with `params` (YAML) and empty.yaml with none (set on
    the command line, +hydra.sweeper.params.KEY=...)."""
    d = conf / "hydra" / "sweeper"
    d.mkdir(parents=True)
    (d / "file.yaml").write_text(f"{SWEEPER}params:\n{params}")
    (d / "empty.yaml").write_text(f"{SWEEPER}params: {{}}\n")
    return conf


def test_a_sweepers_params_give_the_same_grid_keys_from_its_file_or_the_command_line(tmp_path):
    """The same params in a sweeper's config file or as +hydra.sweeper.params.KEY=... on the
    command line: the same params for the jobs and the same grid keys, those that sweep, in
    the order the jobs get them. A single value was a grid key from the command line alone."""
    from swarmvec.config import config_dirs, multirun_grid_keys, sweeper_params

    conf = sweeper_files(
        tmp_path / "conf",
        "  prey_mass: 3,4.5\n  recruit: 'off'\n  n_robots: range(4,6)\n  record_every_s: 0.2\n",
    )
    rest = ["strategy=thesis,random_walk", "sim.max_steps=500"]
    ways = {
        "file": ["hydra/sweeper=file", *rest],
        "command line": [
            "hydra/sweeper=empty",
            f"{PARAMS}.prey_mass='3,4.5'",
            f"{PARAMS}.recruit=off",
            f"{PARAMS}.n_robots='range(4,6)'",
            f"{PARAMS}.record_every_s=0.2",
            *rest,
        ],
    }
    with config_dirs([conf]):
        for way, overrides in ways.items():
            params = [swept for _, swept in sweeper_params(overrides)]
            assert params == [
                "prey_mass=3,4.5",
                "recruit=off",
                "n_robots=range(4,6)",
                "record_every_s=0.2",
            ], way
            assert multirun_grid_keys(overrides, params) == ["prey_mass", "n_robots", "strategy"], way


@pytest.mark.slow
def test_a_sweepers_single_valued_param_is_config_from_its_file_or_the_command_line(tmp_path):
    """-m with params {prey_mass: '3,4.5', record_every_s: 0.2}, in the sweeper's config file
    or on the command line: the same jobs, the same manifests (but for the command and the
    times) and tables; record_every_s, given one value, is their config, not a grid column,
    as record_every_s=0.2 on the command line is (it was a column from the command line)."""
    conf = sweeper_files(tmp_path / "conf", "  prey_mass: 3,4.5\n  record_every_s: 0.2\n")
    rest = ["sim.max_steps=300", "trials=1", "quiet=true"]
    ways = {
        "file": ["hydra/sweeper=file"],
        "cli": ["hydra/sweeper=empty", f"{PARAMS}.prey_mass='3,4.5'", f"{PARAMS}.record_every_s=0.2"],
    }
    procs = {
        way: runs.command("-m", "--config-dir", str(conf), *a, *rest, f"out={tmp_path / way}")
        for way, a in ways.items()
    }
    for p in procs.values():
        _, err = p.communicate(timeout=600)
        assert p.returncode == 0, err[-3000:]

    def job(way: str, n: str):
        man = json.loads((tmp_path / way / n / "manifest.json").read_text())
        for k in ("command", "out", "started_utc", "wall_time_s"):
            man.pop(k)
        for point in man["points"]:
            point["config"].pop("out")
        return man, pd.read_parquet(tmp_path / way / n / "trials.parquet")

    for n, mass in (("0", 3.0), ("1", 4.5)):
        (man, trials), (cli_man, cli_trials) = job("file", n), job("cli", n)
        assert man == cli_man
        assert man["grid_keys"] == ["prey_mass"] and man["grid_columns"] == list(merge.ALWAYS)
        assert man["points"][0]["grid"] == {"prey_mass": mass}
        assert man["points"][0]["config"]["record_every_s"] == 0.2
        pd.testing.assert_frame_equal(trials, cli_trials, check_exact=True)
        assert "record_every_s" not in trials


@pytest.mark.slow
def test_a_multiruns_single_valued_overrides_are_its_config_not_grid_columns(tmp_path):
    """`-m prey_mass=3,4.5 sim.max_steps=300`: each job's grid columns are those of the same
    sweep without -m (sim.max_steps is the shared config, not a column), and a run that
    differs only in sim.max_steps is refused beside them, as between two plain runs."""
    short = ["sim.max_steps=300", "trials=1", "quiet=true"]
    p = runs.command("-m", "prey_mass=3,4.5", *short, f"out={tmp_path / 'm'}")
    _, err = p.communicate(timeout=600)
    assert p.returncode == 0, err[-3000:]
    for job in ("0", "1"):
        man = json.loads((tmp_path / "m" / job / "manifest.json").read_text())
        assert man["grid_keys"] == ["prey_mass"] and man["grid_columns"] == list(merge.ALWAYS)
        assert "sim.max_steps" not in pd.read_parquet(tmp_path / "m" / job / "trials.parquet")
    r = merge_cli(tmp_path / "m", "--into", tmp_path / "merged")
    assert r.returncode == 0, r.stderr
    assert analysis.grid_columns(analysis.load(tmp_path / "merged")[0]) == list(merge.ALWAYS)
    other = _run(tmp_path, "other", ["prey_mass=3", "sim.max_steps=400"], seed=1)
    r = merge_cli(tmp_path / "m", other, "--into", tmp_path / "bad")
    line = one_line(r.stderr)
    assert r.returncode == 2 and not (tmp_path / "bad").exists()
    assert (
        "are both prey_mass=3.0, recruit=True, n_robots=5 but their configs differ in sim.max_steps" in line
    )
    r = merge_cli(tmp_path / "m", other, "--into", tmp_path / "ok", "--grid", "sim.max_steps")
    assert r.returncode == 0, r.stderr


@pytest.mark.slow
def test_a_multirun_jobs_thesis_numbers_follow_its_config(tmp_path, capsys):
    """-m: each job's manifest says how its point differs from the default config, so the
    job at gear ratio 40 prints no thesis line and the one at the default's 20 does; their
    merge keeps it."""
    out = tmp_path / "m"
    args = ["prey_mass=3", "robot.motor.gear_ratio=20,40", "trials=1", "sim.max_steps=300", "quiet=true"]
    p = runs.command("-m", *args, f"out={out}")
    stdout, err = p.communicate(timeout=600)
    assert p.returncode == 0, err[-3000:]
    assert stdout.count("48/50") == 1, stdout
    mans = [json.loads((out / j / "manifest.json").read_text()) for j in "01"]
    keys = [m["points"][0]["differs_from_default"] for m in mans]
    assert keys == [["sim.max_steps"], ["sim.max_steps", "robot.motor.gear_ratio"]]
    for job, shown in (("0", True), ("1", False)):
        assert analysis.main([str(out / job)]) == 0
        assert ("48/50" in capsys.readouterr().out) is shown
    r = merge_cli(out, "--into", tmp_path / "merged")
    assert r.returncode == 0, r.stderr
    assert r.stdout.count("48/50") == 1, r.stdout
    man = json.loads((tmp_path / "merged" / "manifest.json").read_text())
    assert [q["differs_from_default"] for q in man["points"]] == keys


@pytest.mark.slow
def test_an_interrupted_multirun_resumes_keeping_the_jobs_that_finished(tmp_path):
    """Ctrl-C during job 1 of `-m prey_mass=3,4.5`: one line saying how many of job 1's
    trials are saved; the same command again keeps job 0 as it is (it had finished; it used
    to be refused as a finished run, which stopped the sweep) and resumes job 1 from its parts."""
    import signal
    import time

    out = tmp_path / "m"
    args = ["-m", "prey_mass=3,4.5", "trials=120", "quiet=true", f"out={out}"]
    p = runs.command(*args)
    parts = out / "1" / "trials.parts"
    deadline = time.monotonic() + 600
    while not any(parts.glob("part-*.parquet")) and p.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=600)
    assert p.returncode == 130, err[-3000:]
    line = one_line(err)
    assert "trials of job 1 are saved in" in line and "run the same command to resume" in line, line
    assert "nothing written" not in err
    before = {f: (out / "0" / f).read_bytes() for f in ("manifest.json", "trials.parquet")}
    p = runs.command(*args)
    got, err = p.communicate(timeout=900)
    assert p.returncode == 0, err[-3000:]
    assert f"results in {out / '0'} (finished before)" in got
    assert {f: (out / "0" / f).read_bytes() for f in before} == before
    man = json.loads((out / "1" / "manifest.json").read_text())
    assert man["resumed_trials"] > 0 and man["resumed_trials"] + man["computed_trials"] == 120
    t = pd.read_parquet(out / "1" / "trials.parquet")
    assert sorted(t["trial"]) == list(range(120)) and set(t["prey_mass"]) == {4.5}


# job 1 of this sweep (sim.max_steps=8000) ends its trials in two chunks: some succeed
# before step 7500, the rest after it (a resume that has work left)
RERUN_SWEEP = ["-m", "sim.max_steps=2500,8000", "prey.x_m=4.0", "prey.y_m=3.0", "trials=8", "quiet=true"]
STOP_JOB_1 = """
import sys
import swarmvec.api as api
from swarmvec import sweep
real = api.execute
def execute(plan, settings, **kw):
    if plan.points[0].config["sim"]["max_steps"] == 8000:
        def stop(info):
            if info["new"]:
                raise KeyboardInterrupt
        kw["on_chunk"] = stop
    return real(plan, settings, **kw)
api.execute = execute
sys.exit(sweep.main(sys.argv[1:]))
"""


@pytest.mark.slow
def test_a_multirun_jobs_rerun_line_repeats_the_job_and_resumes_its_directory(tmp_path):
    """A job's recorded re-run line (manifest.json's rerun, config.yaml's) is that job's run:
    with out= the job's interrupted directory it resumes it, bit for bit as the job, and the
    sweep's own command then finds the job finished. It wrote the job's value of a swept key
    as a single value (a run without that grid key), which the directory refused as another
    config's run."""
    import shlex

    whole, cut = tmp_path / "whole", tmp_path / "cut"
    p = runs.command(*RERUN_SWEEP, f"out={whole}")
    _, err = p.communicate(timeout=600)
    assert p.returncode == 0, err[-3000:]
    r = runs.python(STOP_JOB_1, *RERUN_SWEEP, f"out={cut}", timeout=600)
    assert r.returncode == 130 and "trials of job 1 are saved in" in r.stderr, r.stderr[-3000:]
    assert (cut / "1" / io.RUN_STATE).is_file() and not (cut / "1" / io.MANIFEST).exists()
    man = json.loads((whole / "1" / io.MANIFEST).read_text())
    rerun = man["rerun"]
    assert f"# re-run: {rerun}\n" in (whole / "1" / "config.yaml").read_text()
    args = shlex.split(rerun)[3:]
    assert shlex.split(rerun)[:3] == ["python", "-m", "swarmvec.sweep"]

    p = runs.command(*args, "quiet=true", f"out={cut / '1'}")  # the user's resume of job 1
    got, err = p.communicate(timeout=600)
    assert p.returncode == 0, err[-3000:]
    assert "found already done in out (resumed)" in got
    assert "sim.max_steps=choice(8000)" in args  # the job's point of the sweep's grid
    again = json.loads((cut / "1" / io.MANIFEST).read_text())
    assert again["resumed_trials"] > 0 and again["computed_trials"] > 0
    assert again["fingerprint"] == man["fingerprint"] and again["grid_keys"] == ["sim.max_steps"]
    for t in ("trials", "trajectories"):
        pd.testing.assert_frame_equal(
            pd.read_parquet(cut / "1" / f"{t}.parquet"),
            pd.read_parquet(whole / "1" / f"{t}.parquet"),
            check_exact=True,
        )
    p = runs.command(*RERUN_SWEEP, f"out={cut}")  # the sweep: both jobs are done
    got, err = p.communicate(timeout=600)
    assert p.returncode == 0, err[-3000:]
    assert got.count("(finished before)") == 2, got


# ------------------------------------------------------------------ seeds


@pytest.fixture(scope="module")
def seeds(tmp_path_factory):
    """The grid under master seeds 0, 1, 2: one run each (seed 1 sharded), and their merge."""
    root = tmp_path_factory.mktemp("seeds")
    outs = []
    for s in (0, 1, 2):
        out = root / f"seed{s}"
        kw = {"cluster": "local", "workers": 2, "shard_trials": 2} if s == 1 else {}
        swarmvec.run([*GRID, *SMALL], trials=T, seed=s, out=out, **kw)
        outs.append(out)
    man = merge.merge(outs, root / "merged")
    return outs, root / "merged", man


def test_a_seed_sweep_merges_into_one_summary_across_seeds(seeds):
    outs, merged, man = seeds
    trials, traj = analysis.load(merged)
    assert man["master_seeds"] == [0, 1, 2] and man["n_points"] == 4 and len(trials) == 36
    assert list(trials.columns[:4]) == ["point", "trial", "seed", "master_seed"]
    # each seed's trials are that run's, bit for bit
    for s, out in enumerate(outs):
        t, tj = analysis.load(out)
        mine = trials[trials["master_seed"] == s].drop(columns="master_seed").reset_index(drop=True)
        pd.testing.assert_frame_equal(mine, t, check_exact=True)
        mtj = traj[traj["master_seed"] == s].drop(columns="master_seed").reset_index(drop=True)
        pd.testing.assert_frame_equal(mtj, tj, check_exact=True)
    s = analysis.summary(trials)
    per = [analysis.summary(analysis.load(o)[0]) for o in outs]
    assert len(s) == 4 and s["n_seeds"].tolist() == [3] * 4
    assert s["n_trials"].tolist() == [3 * T] * 4
    assert s["n_success"].tolist() == [sum(p["n_success"][i] for p in per) for i in range(4)]
    rates = pd.DataFrame([p["success_rate"] for p in per])
    assert s["seed_success_rate_min"].tolist() == rates.min().tolist()
    assert s["seed_success_rate_max"].tolist() == rates.max().tolist()
    assert s["seed_success_rate_sd"].round(12).tolist() == rates.std(ddof=1).round(12).tolist()
    by_seed = analysis.summary_by_seed(trials)
    assert len(by_seed) == 12
    for k, p in enumerate(per):
        rows = by_seed[by_seed["master_seed"] == k].reset_index(drop=True)
        for c in ("n_trials", "n_success", "transport_time_mean_s", "path_efficiency"):
            pd.testing.assert_series_equal(rows[c], p[c], check_names=False)
    # pairs are (master seed, trial): every trial of every seed is paired
    e = analysis.recruit_effect(trials)
    assert e["n_trials"].tolist() == [3 * T, 3 * T]
    text = analysis.format_summary(s)
    assert "Merged runs: each row pools its point's master seeds" in text and "3 seeds" in text


def test_robots_of_a_merged_dataset_that_recorded_none_say_how_to_get_them(seeds, capsys):
    """replay and view of a merged dataset without robots.parquet: one line saying to re-run
    its runs with record=robots and merge again. Its manifest's rerun is None (no one command
    made it), and the line said "e.g.: None record=robots"."""
    from swarmvec import replay

    _, merged, _ = seeds
    with pytest.raises(ResultsError) as e:
        analysis.load_robots(merged)
    msg = str(e.value)
    assert "None" not in msg and "the merged runs did not record robots" in msg, msg
    assert f"{merged}/runs/RUN/manifest.json" in msg and "merge them again" in msg, msg
    assert replay.main([str(merged), "--trial", "0", "--out", str(merged.parent / "x.mp4")]) == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and "the merged runs did not record robots" in err, err
    assert not (merged.parent / "x.mp4").exists()


def test_the_merge_keeps_every_runs_manifest_and_says_where_each_point_came_from(seeds):
    outs, merged, man = seeds
    assert sorted(p.name for p in (merged / "runs").iterdir()) == ["run000", "run001", "run002"]
    for k, out in enumerate(outs):
        assert json.loads((merged / "runs" / f"run{k:03d}" / "manifest.json").read_text()) == json.loads(
            (out / "manifest.json").read_text()
        )
    assert json.loads((merged / "manifest.json").read_text()) == man
    assert [q["sources"] for q in man["points"]][0] == [{"run": f"run{k:03d}", "point": 0} for k in range(3)]
    ids = {q["config_id"] for q in man["points"]}
    assert len(ids) == 4
    assert (
        man["points"][0]["config_id"]
        == json.loads((outs[0] / "manifest.json").read_text())["points"][0]["config_id"]
    )
    # a merged dataset merges again (with a run of another seed)
    extra = merged.parent / "seed3"
    swarmvec.run([*GRID, *SMALL], trials=T, seed=3, out=extra)
    again = merge.merge([merged, extra], merged.parent / "merged2")
    assert again["master_seeds"] == [0, 1, 2, 3] and again["n_trials"] == 48


def test_plots_of_a_merged_dataset(seeds, tmp_path):
    from swarmvec import plots

    _, merged, _ = seeds
    assert plots.main([str(merged), "--dest", str(tmp_path)]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["paths.png", "snapshot.png", "speed.png"]


# ------------------------------------------------------------------ refusals


def _run(root: Path, name: str, overrides, seed=0, trials=1):
    out = root / name
    swarmvec.run(overrides, trials=trials, seed=seed, out=out)
    return out


def test_points_that_look_alike_but_differ_are_refused_naming_the_key(tmp_path):
    a = _run(tmp_path, "a", ["prey_mass=3", "sim.max_steps=300"])
    b = _run(tmp_path, "b", ["prey_mass=3", "sim.max_steps=400"], seed=1)
    r = merge_cli(a, b, "--into", tmp_path / "m")
    line = one_line(r.stderr)
    assert r.returncode == 2 and not (tmp_path / "m").exists()
    assert (
        "are both prey_mass=3.0, recruit=True, n_robots=5 but their configs differ in "
        "sim.max_steps (400 in the first, 300 in the second)" in line
    )
    assert "--grid sim.max_steps" in line
    r = merge_cli(a, b, "--into", tmp_path / "m", "--grid", "sim.max_steps")
    assert r.returncode == 0, r.stderr
    s = analysis.summary(analysis.load(tmp_path / "m")[0])
    assert s["sim.max_steps"].tolist() == [300, 400]


def test_the_same_point_and_seed_twice_is_refused(tmp_path):
    a = _run(tmp_path, "a", ["sim.max_steps=300"])
    b = _run(tmp_path, "b", ["sim.max_steps=300"])
    with pytest.raises(ResultsError, match="with master seed 0: its trials would count twice"):
        merge.merge([a, b], tmp_path / "m")
    with pytest.raises(ResultsError, match="given twice"):
        merge.merge([a, tmp_path / "." / "a"], tmp_path / "m")
    assert not (tmp_path / "m").exists()


def test_runs_of_other_engine_code_are_refused(tmp_path):
    a = _run(tmp_path, "a", ["sim.max_steps=300"])
    b = _run(tmp_path, "b", ["sim.max_steps=300"], seed=1)
    m = json.loads((b / "manifest.json").read_text())
    m["code"]["engine_source"] = m["engine_source"] = "0" * 20
    (b / "manifest.json").write_text(json.dumps(m))
    with pytest.raises(ResultsError, match="different engine code .*never merged"):
        merge.merge([a, b], tmp_path / "m")


def test_an_incomplete_run_is_refused(tmp_path):
    a = _run(tmp_path, "a", ["sim.max_steps=300"])
    b = tmp_path / "b"
    with pytest.raises(api.Interrupted):
        runs.execute(b, seed=1, on_chunk=runs.interrupt_after(1))
    with pytest.raises(ResultsError, match="an incomplete run"):
        merge.merge([a, b], tmp_path / "m")
    r = merge_cli(tmp_path / "nothing", "--into", tmp_path / "m")
    assert r.returncode == 2 and "no such results directory" in one_line(r.stderr)
    c = tmp_path / "c"
    c.mkdir()
    (c / "x.txt").write_text("mine")
    r = merge_cli(a, "--into", c)
    assert r.returncode == 2 and "holds other files" in one_line(r.stderr)
    assert sorted(p.name for p in c.iterdir()) == ["x.txt"]


def _interrupt_at_fifth_write(monkeypatch) -> list:
    """A Ctrl-C at the merge's fifth file; returns the list of writes seen (clear it to
    interrupt again)."""
    real, calls = io.write_shard, []

    def stop(*args, **kw):
        calls.append(1)
        if len(calls) == 5:
            raise KeyboardInterrupt
        return real(*args, **kw)

    monkeypatch.setattr(io, "write_shard", stop)
    return calls


def test_an_interrupted_merge_is_finished_by_the_same_command(tmp_path, monkeypatch):
    a = _run(tmp_path, "a", [*GRID, "sim.max_steps=300"], trials=2)
    b = _run(tmp_path, "b", [*GRID, "sim.max_steps=300"], seed=1, trials=2)
    want = merge.merge([a, b], tmp_path / "whole")
    calls = _interrupt_at_fifth_write(monkeypatch)
    with pytest.raises(KeyboardInterrupt):  # Ctrl-C: what it wrote is removed
        merge.merge([a, b], tmp_path / "m")
    assert not (tmp_path / "m").exists()
    # killed (no cleanup, as by kill -9): the same command finishes it
    from swarmvec import outdir

    monkeypatch.setattr(outdir.Target, "discard", lambda self: None)
    calls.clear()
    with pytest.raises(KeyboardInterrupt):
        merge.merge([a, b], tmp_path / "m")
    monkeypatch.undo()
    assert (tmp_path / "m" / io.RUN_STATE).exists() and not (tmp_path / "m" / io.MANIFEST).exists()
    got = merge.merge([a, b], tmp_path / "m")
    assert got["n_trials"] == want["n_trials"] == 16
    for x, y in zip(analysis.load(tmp_path / "m"), analysis.load(tmp_path / "whole")):
        pd.testing.assert_frame_equal(x, y, check_exact=True)
    shutil.rmtree(tmp_path / "whole")


@pytest.fixture(scope="module")
def sweep_of_two(tmp_path_factory):
    """A directory of runs as an -m sweep's out=DIR: jobs 0/ and 1/ (another seed)."""
    root = tmp_path_factory.mktemp("sweep") / "m"
    _run(root, "0", [*GRID, "sim.max_steps=300"], trials=1)
    _run(root, "1", [*GRID, "sim.max_steps=300"], seed=1, trials=1)
    return root


def test_a_merge_into_the_directory_of_its_runs_is_refused_with_nothing_written(sweep_of_two):
    """merge DIR --into DIR/merged went through (exit 0), and DIR was broken for a later
    merge: DIR/merged read as a run beside DIR/0, its trials counting twice."""
    before = runs.files(sweep_of_two)
    r = merge_cli(sweep_of_two, "--into", sweep_of_two / "merged")
    assert r.returncode == 2, r.stderr
    assert one_line(r.stderr) == (
        f"swarmvec.merge: error: --into {sweep_of_two / 'merged'}: lies inside {sweep_of_two}, one of "
        f"the runs to merge (a later merge of {sweep_of_two} would count it twice); give a new "
        f"directory outside the runs"
    )
    assert r.stdout == "" and runs.files(sweep_of_two) == before


# inside a run itself: refused as any out inside a run is (outdir), with its words
INSIDE_A_RUN = "which holds a finished run of swarmvec; results never go inside another run's directory"
OUTSIDE = "; give a new directory outside the runs"


@pytest.mark.parametrize(
    "sources, into, words, end",
    [
        (["."], ".", "is {D}, one of the runs to merge", OUTSIDE),
        (["0", "1"], "0", "is {D}/0, one of the runs to merge", OUTSIDE),
        (["0", "1"], "1/sub/merged", "lies inside {D}/1, " + INSIDE_A_RUN, "give a directory outside {D}/1"),
        (["0", "1"], "..", "holds {D}/0, one of the runs to merge", OUTSIDE),
        (["."], "./0/../merged", "lies inside {D}, one of the runs to merge", OUTSIDE),
    ],
    ids=["is-the-dir", "is-a-run", "inside-a-run", "holds-them", "inside-unnormalised"],
)
def test_an_into_that_is_inside_or_holds_a_run_to_merge_is_refused(
    sweep_of_two, sources, into, words, end, capsys
):
    d = sweep_of_two
    before = runs.files(d.parent)
    rc = merge.main([*(str(d / s) for s in sources), "--into", str(d / into)])
    line = one_line(capsys.readouterr().err)
    assert rc == 2
    assert line.startswith(f"swarmvec.merge: error: --into {d / into}: ") and words.format(D=d) in line, line
    assert line.endswith(end.format(D=d)), line
    with pytest.raises(ConfigError, match="--into .*" + words.format(D=d)[:30]):  # from Python too
        merge.merge([d / s for s in sources], d / into)
    assert runs.files(d.parent) == before


def test_a_merge_of_a_directory_of_runs_into_a_sibling_is_taken(sweep_of_two):
    into = sweep_of_two.parent / "m-merged"
    assert merge.merge([sweep_of_two], into)["n_trials"] == 8
    shutil.rmtree(into)


def test_runs_of_different_strategies_merge_with_every_strategys_states(tmp_path):
    """The occ_<state> columns of both strategies, 0 where a point's strategy lacks the
    state, as one batch of both writes them."""
    ov = ["sim.max_steps=300", "prey.x_m=9.0", "prey.y_m=4.0"]
    a = _run(tmp_path, "a", [*ov, "strategy=thesis"], trials=2)
    b = _run(tmp_path, "b", [*ov, "strategy=stagnation"], seed=1, trials=2)
    merge.merge([a, b], tmp_path / "m", grid=["strategy"])
    t, _ = analysis.load(tmp_path / "m")
    assert {"occ_wait", "occ_realign", "occ_reposition"} <= set(t.columns)
    thesis, stag = t[t.strategy == "thesis"], t[t.strategy == "stagnation"]
    assert len(thesis) == len(stag) == 2
    assert (thesis[["occ_realign", "occ_reposition"]] == 0.0).all().all()
    assert t.filter(like="occ_").notna().all().all()
    # each row's occupancy still sums to 1 over the states
    np.testing.assert_allclose(t.filter(like="occ_").sum(axis=1), 1.0, rtol=1e-12)


@pytest.mark.parametrize("cluster", [[], ["cluster=local", "workers=1"]], ids=["one process", "cluster="])
def test_a_sweep_into_an_interrupted_merge_names_the_merge(tmp_path, monkeypatch, capsys, cluster):
    """A merge killed before its manifest, given to a sweep as out=: said to be a merge, to
    be finished by the merge (it was called a one-process run, to resume without cluster=)."""
    from swarmvec import outdir
    from swarmvec import sweep as sweep_cli

    a = _run(tmp_path, "a", [*GRID, "sim.max_steps=300"], trials=2)
    m = tmp_path / "m"
    _interrupt_at_fifth_write(monkeypatch)
    monkeypatch.setattr(outdir.Target, "discard", lambda self: None)  # killed: no cleanup
    with pytest.raises(KeyboardInterrupt):
        merge.merge([a], m)
    monkeypatch.undo()
    before = sorted(str(p.relative_to(m)) for p in m.rglob("*"))
    rc = sweep_cli.main(["prey_mass=3", "trials=2", "sim.max_steps=300", "quiet=true", *cluster, f"out={m}"])
    line = one_line(capsys.readouterr().err)
    assert rc == 2
    assert f"out={m}: holds an interrupted merge" in line
    assert f"python -m swarmvec.merge RUN... --into {m}" in line
    assert "one-process" not in line and "cluster=" not in line
    assert sorted(str(p.relative_to(m)) for p in m.rglob("*")) == before
    assert merge.merge([a], m)["n_trials"] == 8  # and the merge finishes it


def test_a_merge_into_an_interrupted_sweep_speaks_of_into(tmp_path, capsys):
    a = _run(tmp_path, "a", ["sim.max_steps=300"])
    pr = tmp_path / "pr"
    with pytest.raises(api.Interrupted):
        runs.execute(pr, overrides=["sim.max_steps=300,600"], on_chunk=runs.interrupt_after(1))
    before = sorted(str(p.relative_to(pr)) for p in pr.rglob("*"))
    rc = merge.main([str(a), "--into", str(pr)])
    line = one_line(capsys.readouterr().err)
    assert rc == 2
    assert line.startswith(
        f"swarmvec.merge: error: --into {pr}: holds an interrupted one-process run of "
        f"python -m swarmvec.sweep, not a merge"
    )
    assert "out=" not in line and "cluster=" not in line
    assert sorted(str(p.relative_to(pr)) for p in pr.rglob("*")) == before


def test_a_merge_of_one_run_counts_in_the_singular(tmp_path, capsys):
    """merge's last line read "1 runs, 1 grid points, 1 trials"."""
    from swarmvec import merge

    swarmvec.run([*SMALL, "prey_mass=3"], trials=1, seed=0, out=tmp_path / "one")
    assert merge.main([str(tmp_path / "one"), "--into", str(tmp_path / "m")]) == 0
    last = capsys.readouterr().out.strip().splitlines()[-1]
    assert last.startswith("1 run, 1 grid point, 1 trial, master seeds 0;"), last


def test_the_command_stopped_by_ctrl_c_says_so_in_one_line(tmp_path, monkeypatch, capsys):
    """python -m swarmvec.merge stopped by Ctrl-C: one line, exit 130, never a traceback (it
    ended in a KeyboardInterrupt traceback). Its words say what is left: nothing when the
    merge removed what it wrote; when a merge stopped earlier without cleanup is held there,
    that the same command finishes it."""
    a = _run(tmp_path, "a", [*GRID, "sim.max_steps=300"], trials=2)
    b = _run(tmp_path, "b", [*GRID, "sim.max_steps=300"], seed=1, trials=2)
    into = tmp_path / "m"
    calls = _interrupt_at_fifth_write(monkeypatch)
    capsys.readouterr()
    assert merge.main([str(a), str(b), "--into", str(into)]) == 130
    assert capsys.readouterr().err == "swarmvec.merge: interrupted; nothing written\n"
    assert not into.exists()
    from swarmvec import outdir

    monkeypatch.setattr(outdir.Target, "discard", lambda self: None)  # killed: no cleanup
    calls.clear()
    assert merge.main([str(a), str(b), "--into", str(into)]) == 130
    assert capsys.readouterr().err == (
        f"swarmvec.merge: interrupted; the merge is unfinished in {into}: run the same command to finish it\n"
    )
    monkeypatch.undo()
    assert merge.main([str(a), str(b), "--into", str(into)]) == 0


@pytest.mark.parametrize("key", ["seed", "trials", "record"])
def test_a_run_setting_as_grid_is_refused_before_anything_is_written(tmp_path, capsys, key):
    """--grid names a config key that tells points apart; a run setting is not one (the
    config_id leaves them out). --grid seed wrote a dataset with two seed columns, which
    nothing could read, and the command ended in a traceback; now one line, exit 2."""
    a = _run(tmp_path, "a", ["prey_mass=3", "sim.max_steps=300"])
    b = _run(tmp_path, "b", ["prey_mass=3", "sim.max_steps=300"], seed=1)
    into = tmp_path / "m"
    capsys.readouterr()
    assert merge.main([str(a), str(b), "--grid", key, "--into", str(into)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"swarmvec.merge: error: --grid {key}: a run setting"), err
    assert not into.exists()


def test_the_out_of_an_m_sweep_given_to_a_reading_command_names_its_jobs_and_merge(tmp_path, capsys):
    """analysis, plots, replay and view given the out= of a -m sweep (one directory per job
    under it, as the README's -m example writes): one line naming the jobs' directories and
    the merge that makes one dataset of them, exit 2. It said "no trials.parquet here ...;
    not a swarmvec results directory", of a directory swarmvec had just written."""
    from swarmvec import plots, replay, view
    from swarmvec import sweep as sweep_cli

    out = tmp_path / "m"
    assert (
        sweep_cli.main(["-m", "prey_mass=3,4.5", "trials=1", "sim.max_steps=50", "quiet=true", f"out={out}"])
        == 0
    )
    capsys.readouterr()
    line = (
        f"{out}: the directory of a -m sweep, its jobs' results in {out / '0'} .. {out / '1'}; read one "
        f"of them, or merge them into one dataset: python -m swarmvec.merge {out} --into NEW"
    )
    for name, main, extra in (
        ("analysis", analysis.main, []),
        ("plots", plots.main, []),
        ("replay", replay.main, ["--trial", "0"]),
        ("view", view.main, ["--out", str(tmp_path / "v.html")]),
    ):
        assert main([str(out), *extra]) == 2, name
        cap = capsys.readouterr()
        assert cap.err == f"swarmvec.{name}: error: {line}\n" and cap.out == "", (name, cap)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m"]
