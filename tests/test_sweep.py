"""The sweep end to end: grid -> one batch -> trials/trajectories/manifest/config in out/,
through the Python API and the command; bad input is one stderr line and exit code 2."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import runs
import thesis_states as TS
from omegaconf import OmegaConf

import swarmvec
from swarmvec import analysis
from swarmvec import sweep as sweep_cli
from swarmvec.config import ConfigError
from swarmvec.rng import derive_trial_seed

ROOT = Path(__file__).resolve().parent.parent
FAST = ["sim.max_steps=3000"]  # 30 s of simulated time: seconds of wall time
OVERRIDES = ["prey_mass=3,4.5", "recruit=on,off", *FAST]
TRIALS, SEED = 3, 5
GRID = [(3.0, True), (3.0, False), (4.5, True), (4.5, False)]


def command(*args, cwd=None, timeout=300):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.Popen(
        [sys.executable, "-m", "swarmvec.sweep", *args],
        cwd=cwd or ROOT,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def finish(p, timeout=300):
    out, err = p.communicate(timeout=timeout)
    return p.returncode, out, err


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep") / "run"
    trials, traj = swarmvec.run(OVERRIDES, trials=TRIALS, seed=SEED, out=out)
    return out, trials, traj


# ------------------------------------------------------------------ the grid and the tables


def test_the_grid_has_four_points_of_n_trials_each(sweep):
    _, trials, _ = sweep
    assert len(trials) == 4 * TRIALS
    per = trials.groupby("point").agg(n=("trial", "size"), m=("prey_mass", "first"), r=("recruit", "first"))
    assert per["n"].tolist() == [TRIALS] * 4
    assert list(zip(per["m"], per["r"])) == GRID
    assert trials.groupby("point")["trial"].apply(list).tolist() == [list(range(TRIALS))] * 4


def test_trials_parquet_schema_and_dtypes(sweep):
    out, _, _ = sweep
    t = pd.read_parquet(out / "trials.parquet")
    expect = {
        "point": "int64",
        "trial": "int64",
        "seed": "int64",
        "prey_mass": "float64",
        "recruit": "bool",
        "n_robots": "int64",
        "success": "bool",
        "transported": "bool",
        "transport_time_s": "float64",
        "time_limit_s": "float64",
        "path_length_m": "float64",
        "path_efficiency": "float64",
        "steps": "int64",
        "sim_time_s": "float64",
        "first_discovery_s": "float64",
        "recruitments": "int64",
        "mean_pushers": "float64",
        "final_nest_dist_m": "float64",
    }
    expect.update({f"occ_{s}": "float64" for s in TS.STATE_NAMES})
    assert {c: str(t[c].dtype) for c in expect} == expect
    assert pd.api.types.is_string_dtype(t["status"]) and set(t["status"]) <= {"ok", "nonfinite"}


def test_trial_metrics_agree_with_their_definitions(sweep):
    _, t, _ = sweep
    straight = math.hypot(11.5 - 1.2, 7.5 - 1.2) - 0.8  # 11.27 m
    assert np.allclose(t["path_efficiency"], t["path_length_m"] / straight)
    assert t["time_limit_s"].tolist() == [100.0 * m for m in t["prey_mass"]]
    assert (t["transport_time_s"].isna() == ~t["transported"]).all()
    assert (t["success"] <= t["transported"]).all()
    assert (t["steps"] <= 3000).all() and np.allclose(t["sim_time_s"], t["steps"] * 0.01)
    occ = t[[f"occ_{s}" for s in TS.STATE_NAMES]].sum(axis=1)
    assert np.allclose(occ, 1.0)
    assert ((t["mean_pushers"] >= 0) & (t["mean_pushers"] <= t["n_robots"])).all()
    assert t["seed"].tolist() == [derive_trial_seed(SEED, k) for k in t["trial"]]
    assert (t[t["recruit"] == False]["recruitments"] == 0).all()  # noqa: E712


def test_trajectories_are_long_format_without_rows_past_the_end(sweep):
    out, trials, _ = sweep
    tj = pd.read_parquet(out / "trajectories.parquet")
    assert list(tj.columns) == [
        "point",
        "trial",
        "prey_mass",
        "recruit",
        "n_robots",
        "t_s",
        "prey_x",
        "prey_y",
        "prey_th_rad",
        "prey_speed",
        "pushers",
    ]
    assert str(tj["pushers"].dtype) == "int64" and str(tj["recruit"].dtype) == "bool"
    assert not tj[["prey_x", "prey_y", "prey_speed"]].isna().any().any()
    assert (tj["prey_th_rad"] == 0.0).all()  # a disc's angle is not integrated
    for (g, k), p in tj.groupby(["point", "trial"]):
        steps = int(trials[(trials["point"] == g) & (trials["trial"] == k)]["steps"].iloc[0])
        assert np.allclose(p["t_s"], np.arange(len(p)) * 0.1)  # sample k at k * 0.1 s
        assert len(p) == steps // 10 + 1
    first = tj[tj["t_s"] == 0]
    assert np.allclose(first["prey_x"], 11.5) and np.allclose(first["prey_y"], 7.5)


def test_returned_frames_are_the_written_tables(sweep):
    out, trials, traj = sweep
    t, tj = analysis.load(out)
    pd.testing.assert_frame_equal(t, trials, check_dtype=False)
    pd.testing.assert_frame_equal(tj, traj, check_dtype=False)


def test_manifest_lists_every_grid_point_its_seeds_and_versions(sweep):
    out, _, _ = sweep
    m = json.loads((out / "manifest.json").read_text())
    assert m["n_points"] == 4 and m["trials_per_point"] == TRIALS and m["master_seed"] == SEED
    assert m["overrides"] == OVERRIDES and m["grid_keys"] == ["prey_mass", "recruit"]
    seeds = [derive_trial_seed(SEED, k) for k in range(TRIALS)]
    for p, (mass, rec) in zip(m["points"], GRID):
        assert p["grid"] == {"prey_mass": mass, "recruit": rec}
        assert p["overrides"][:2] == [f"prey_mass={mass:g}", f"recruit={'on' if rec else 'off'}"]
        assert p["config"]["prey_mass"] == mass and p["config"]["recruit"] is rec
        assert p["config"]["sim"]["max_steps"] == 3000 and p["seeds"] == seeds
    assert {"swarmvec", "numba", "numpy"} <= set(m["versions"])
    assert m["versions"]["swarmvec"] == swarmvec.__version__
    assert "git" in m and m["wall_time_s"] > 0
    assert (m["git"] is None) or len(m["git"]["commit"]) == 40


def test_config_yaml_is_the_resolved_config(sweep):
    out, _, _ = sweep
    cfg = OmegaConf.to_container(OmegaConf.load(out / "config.yaml"))
    assert cfg["trials"] == TRIALS and cfg["seed"] == SEED and cfg["sim"]["max_steps"] == 3000
    assert cfg["arena"]["nest_x_m"] == 1.2 and "recruit" in cfg
    assert "prey_mass=3,4.5 recruit=on,off" in (out / "config.yaml").read_text()


def test_same_seed_gives_identical_tables_and_another_seed_does_not(sweep, tmp_path):
    _, trials, traj = sweep
    t2, tj2 = swarmvec.run(OVERRIDES, trials=TRIALS, seed=SEED, out=tmp_path / "again")
    pd.testing.assert_frame_equal(t2, trials)
    pd.testing.assert_frame_equal(tj2, traj)
    t3, _ = swarmvec.run(OVERRIDES, trials=TRIALS, seed=SEED + 1)
    assert not t3["seed"].equals(trials["seed"])


def test_a_trial_is_the_same_alone_as_in_the_grid(sweep):
    _, trials, traj = sweep
    t1, tj1 = swarmvec.run(["prey_mass=4.5", "recruit=off", *FAST], trials=TRIALS, seed=SEED)
    mine = trials[trials["point"] == 3].drop(columns="point").reset_index(drop=True)
    pd.testing.assert_frame_equal(t1.drop(columns="point"), mine)


def test_record_robots_adds_robot_poses_and_states(tmp_path):
    out = tmp_path / "rob"
    trials, _ = swarmvec.run(
        ["n_robots=3,5", "sim.max_steps=500"], trials=2, seed=1, out=out, record="robots"
    )
    rob = analysis.load_robots(out)
    assert list(rob.columns) == ["point", "trial", "t_s", "robot", "x_m", "y_m", "phi_rad", "state", "led"]
    assert set(rob["state"]) <= set(TS.STATE_NAMES)
    per = rob.groupby(["point", "trial"])["robot"].nunique()
    assert per.tolist() == [3, 3, 5, 5]
    assert len(rob) == (3 * 2 + 5 * 2) * 51
    assert ((rob["x_m"] > 0) & (rob["x_m"] < 14)).all()
    assert "robots" in json.loads((out / "manifest.json").read_text())["files"]


def test_without_out_nothing_is_written(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    trials, _ = swarmvec.run(["sim.max_steps=200"], trials=2)
    assert len(trials) == 2 and os.listdir(tmp_path) == []


def test_a_setting_given_twice_is_an_error():
    with pytest.raises(ConfigError, match="trials: given twice"):
        swarmvec.run(["trials=3"], trials=4)


def test_too_many_robots_for_the_start_box_is_a_config_error(tmp_path):
    with pytest.raises(ConfigError, match="n_robots=500"):
        swarmvec.run(["n_robots=500", *FAST], trials=1, out=tmp_path / "x")
    assert not (tmp_path / "x").exists()


# ------------------------------------------------------------------ the command


@pytest.mark.slow
def test_the_command_runs_the_grid_and_prints_the_thesis_table(tmp_path):
    out = tmp_path / "cli"
    rc, stdout, stderr = finish(command(*OVERRIDES, "trials=2", "seed=3", f"out={out}", "quiet=true"))
    assert rc == 0, stderr
    assert stderr == ""  # quiet: no progress bar
    assert "with recruitment" in stdout and "without recruitment" in stdout
    assert "48/50" in stdout and "186.7 ± 25.6" in stdout and str(out) in stdout
    assert {"trials.parquet", "trajectories.parquet", "manifest.json", "config.yaml"} <= set(os.listdir(out))
    t, _ = analysis.load(out)
    assert len(t) == 8 and t["seed"].tolist() == [derive_trial_seed(3, k % 2) for k in range(8)]


def test_a_strategy_without_recruitment_is_not_labelled_with_recruitment(tmp_path, capsys):
    """random_walk ignores recruit: the printed summary, analysis's and the figures' labels
    say so, and no 'recruitment effect' is reported between its identical rows."""
    from swarmvec import plots

    out = tmp_path / "rw"
    args = ["strategy=random_walk", "recruit=on,off", "trials=2", "sim.max_steps=300", "quiet=true"]
    assert sweep_cli.main([*args, f"out={out}"]) == 0
    printed = capsys.readouterr().out
    assert analysis.main([str(out)]) == 0
    for text in (printed, capsys.readouterr().out):
        assert "with recruitment" not in text and "without recruitment" not in text
        assert "Recruitment effect" not in text
        assert "recruit=on (no effect: random_walk has no recruitment)" in text
        assert "recruit=off (no effect: random_walk has no recruitment)" in text
    trials, traj = analysis.load(out)
    fig = plots.fig_paths(trials, traj, analysis.load_manifest(out))
    titles = [ax.get_title() for ax in fig.axes if ax.get_title()]
    assert titles[0].startswith("(a) 3 kg, recruit=on (no effect)")


def test_the_thesis_numbers_stand_beside_the_thesis_set_up_alone(tmp_path, capsys):
    """A strategy or a robot given one value (no grid column) is not the thesis set-up: the
    sweep's and analysis's summaries put no thesis line beside its points; the step cap and
    run settings leave it the thesis set-up. A manifest older than differs_from_default
    keeps the grid-column rule."""
    base = ["prey_mass=3,4.5", "trials=1", "sim.max_steps=300", "quiet=true"]
    for name, extra, shown in (
        ("rw", ["strategy=random_walk"], False),
        ("gear", ["robot.motor.gear_ratio=40"], False),
        ("thesis", ["record=robots"], True),
    ):
        out = tmp_path / name
        assert sweep_cli.main([*base, *extra, f"out={out}"]) == 0
        printed = capsys.readouterr().out
        assert analysis.main([str(out)]) == 0
        for text in (printed, capsys.readouterr().out):
            assert ("48/50" in text and "44/50" in text) is shown, (name, text)
    man = json.loads((tmp_path / "rw" / "manifest.json").read_text())
    for q in man["points"]:
        del q["differs_from_default"]
    (tmp_path / "rw" / "manifest.json").write_text(json.dumps(man))
    assert analysis.main([str(tmp_path / "rw")]) == 0
    assert "48/50" in capsys.readouterr().out


# the end of a probe script: the command, as `python -m swarmvec.sweep` runs it
AS_COMMAND = """
import runpy, sys
sys.argv = ["swarmvec.sweep", *sys.argv[1:]]
runpy.run_module("swarmvec.sweep", run_name="__main__", alter_sys=True)
"""

# the command with api.execute reporting the collector
GC_PROBE = (
    """
import gc, sys
from swarmvec import api
execute = api.execute
def probe(*a, **k):
    print("collector in the run:", gc.isenabled(), gc.get_freeze_count() > 0, file=sys.stderr)
    return execute(*a, **k)
api.execute = probe
"""
    + AS_COMMAND
)


def test_the_command_collects_garbage_in_the_run_with_its_imports_frozen(tmp_path):
    # the collector is off only while the command imports; the run collects as any program
    p = runs.python(GC_PROBE, *FAST, "trials=1", f"out={tmp_path / 'run'}", "quiet=true")
    assert p.returncode == 0, p.stderr
    assert "collector in the run: True True" in p.stderr


# what the command imported, read at its exit: the probe imports nothing of swarmvec itself
BLAS_PROBE = (
    """
import atexit, sys
def report():
    import numba.np.arraymath as am
    had = "scipy.linalg" in sys.modules
    import scipy.linalg  # importable again after the run's imports
    print("blas probe:", am._HAVE_BLAS, had, scipy.linalg.__name__, file=sys.stderr)
atexit.register(report)
"""
    + AS_COMMAND
)


def test_the_command_imports_without_numbas_blas_probe(tmp_path):
    # Numba's probe imports scipy.linalg (0.12-0.15 s); the command turns it away while it
    # imports, and scipy.linalg imports as usual afterwards
    p = runs.python(BLAS_PROBE, *FAST, "trials=1", f"out={tmp_path / 'run'}", "quiet=true")
    assert p.returncode == 0, p.stderr
    assert "blas probe: False False scipy.linalg" in p.stderr


# the command with plans.plan_of reporting the collector while the grid is composed
COMPOSE_GC_PROBE = (
    """
import gc, sys
from swarmvec import plans
plan_of = plans.plan_of
def probe(*a, **k):
    print("collector composing:", gc.isenabled(), "numba" in sys.modules, file=sys.stderr)
    return plan_of(*a, **k)
plans.plan_of = probe
"""
    + AS_COMMAND
)


@pytest.mark.parametrize("multirun", [[], ["-m"]])
def test_the_command_composes_its_grid_with_the_collector_on(multirun):
    """The collector is off while the command imports; the grid is composed after Hydra's
    imports and before the engine's, with it on: composing makes cyclic garbage (about
    0.2 MB a point, 1 GB for a grid of 5,000 with it off)."""
    p = runs.python(COMPOSE_GC_PROBE, *multirun, "n_robots=3,4", "trials=0")
    assert p.returncode == 2, p.stderr
    assert "collector composing: True False" in p.stderr, p.stderr


# what a command had imported when it exited
IMPORTED_PROBE = runs.imported_at_exit(
    "swarmvec.sweep", ("numba", "pandas", "pyarrow", "swarmvec.engine", "swarmvec.api")
)


@pytest.mark.parametrize(
    "args, line",
    [
        (["trials=0"], "trials=0: must be a whole number >= 1"),
        (["prey_mas=3"], "prey_mas"),
        (["-m", "trials=0"], "trials=0: must be a whole number >= 1"),
    ],
)
def test_a_refused_command_never_imports_numba_pandas_or_the_engine(args, line):
    """The command is checked (composed, its settings settled) before the engine's
    libraries are imported: a refusal takes about 2 s, not 4 (2026-12-17). A run imports them."""
    p = runs.python(IMPORTED_PROBE, *args)
    assert p.returncode == 2, p.stderr
    err, probe = p.stderr.strip().splitlines()
    assert err.startswith("swarmvec.sweep: error: ") and line in err, err
    assert probe == "imported: []", probe


def test_a_run_imports_the_engine_after_its_checks(tmp_path):
    p = runs.python(IMPORTED_PROBE, *FAST, "trials=1", f"out={tmp_path / 'run'}", "quiet=true")
    assert p.returncode == 0, p.stderr
    assert "imported: ['numba', 'pandas', 'pyarrow', 'swarmvec.api', 'swarmvec.engine']" in p.stderr


# the command, sent SIGTERM by itself the nth time OmegaConf's flag_override starts (Hydra
# builds its configs with it while it is imported): a SIGTERM landing inside that library
SIGTERM_INSIDE_OMEGACONF = (
    """
import atexit, os, signal, sys
nth, seen = int(sys.argv.pop(1)), [0]
def tracer(frame, event, arg):
    code = frame.f_code
    if event == "call" and code.co_name == "flag_override" and code.co_filename.endswith("omegaconf.py"):
        seen[0] += 1
        if seen[0] == nth:
            os.kill(os.getpid(), signal.SIGTERM)
atexit.register(lambda: print("signalled:", seen[0] >= nth))
sys.settrace(tracer)
"""
    + AS_COMMAND
)


@pytest.mark.parametrize("nth", [5, 10, 20])
def test_sigterm_while_the_command_imports_is_one_line_and_exit_143(tmp_path, nth):
    """It used to be a ~98-line traceback and exit 1: the handler's exception raised inside
    OmegaConf's flag_override, whose cleanup turned it into an AttributeError, outside the
    command's handling. The imports now run with the signal held off, delivered once they
    are in."""
    out = tmp_path / "si"
    p = runs.python(SIGTERM_INSIDE_OMEGACONF, str(nth), *FAST, "trials=1", f"out={out}", "quiet=true")
    assert "signalled: True" in p.stdout  # the signal was sent, inside OmegaConf
    assert runs.one_line(p.stderr) == "swarmvec.sweep: SIGTERM; nothing written"
    assert p.returncode == 143 and not out.exists()


def test_no_kernel_calls_blas():
    # why turning the probe away is safe: nothing in the package calls BLAS from jitted code
    pkg = Path(sweep_cli.__file__).parent
    for f in sorted(pkg.glob("*.py")):
        text = f.read_text(encoding="utf-8")
        for call in ("np.dot(", "np.vdot(", "np.linalg.", "np.matmul(", "np.outer("):
            assert call not in text, f"{f.name} calls {call}: BLAS in a kernel needs Numba's probe"


@pytest.mark.slow
def test_the_command_defaults_out_to_a_new_directory_under_results(tmp_path):
    runs = [command("sim.max_steps=100", "trials=1", cwd=tmp_path) for _ in range(2)]
    for p in runs:
        rc, _, err = finish(p)
        assert rc == 0, err
    made = sorted(os.listdir(tmp_path / "results"))
    assert len(made) == 2 and all(d.startswith("sweep-") for d in made)


def test_help_lists_the_main_keys(capsys):
    assert sweep_cli.main(["--help"]) == 0
    out = capsys.readouterr().out
    for key in (
        "prey_mass=3.0",
        "recruit=true",
        "trials=50",
        "seed=0",
        "out=null",
        "n_robots=5",
        "quiet=false",
        "record=prey",
        "-m, --multirun",
    ):
        assert key in out


def bad_cases(root: Path) -> dict:
    """case -> (arguments, out dir, what the one stderr line must name)."""
    (root / "afile").write_text("x")
    (root / "used").mkdir()
    (root / "used" / "manifest.json").write_text("{}")
    return {
        "unknown key": (["prey_mas=3"], root / "o1", "prey_mas: unknown key; did you mean prey_mass?"),
        "wrong type": (["prey_mass=heavy"], root / "o2", "prey_mass=heavy: must be a number"),
        "wrong bool": (["recruit=maybe"], root / "o3", "recruit=maybe: must be true/false"),
        "out of range": (["prey_mass=3,-4.5"], root / "o4", "prey_mass=-4.5: must be > 0"),
        "empty grid": (
            ["prey_mass=range(1,1)"],
            root / "o5",
            "prey_mass=range(1,1): the sweep of prey_mass is empty",
        ),
        "unwritable out": ([], root / "afile" / "sub", "cannot write there"),
        "out holds results": ([], root / "used", "already holds results"),
        "too many robots": (["n_robots=500"], root / "o6", "n_robots=500"),
        "swept seed": (["seed=1,2"], root / "o7", "seed=1,2"),
        "unknown option": (["--frobnicate"], root / "o8", "--frobnicate: unknown option"),
        "a value twice": (["prey_mass=3,4.5,3"], root / "o9", "prey_mass lists 3 twice"),
        "prey starts arrived": (["sim.success_dist_m=20"], root / "o10", "sim.success_dist_m=20"),
        "float of 400 digits": (["prey_mass=" + "9" * 400], root / "o11", "too large for a float"),
        "int of 400 digits": (["n_robots=" + "9" * 400], root / "o12", "n_robots=9999"),
        # the whole command line and Hydra's words (Config group override must be a string)
        "group given a number": (["strategy=5"], root / "o13", f"error: strategy=5: {STRATEGIES}"),
        "group swept over numbers": (["scenario=1,2"], root / "o14", "error: scenario=1: no such option"),
        "range step 0": (["n_robots=range(3,8,0)"], root / "o15", f"error: {STEP_0}"),
    }


STRATEGIES = "no such option; available: decide_recruit, occlusion, random_walk, stagnation, thesis"
STEP_0 = "n_robots=range(3,8,0): the step of range() must not be 0"


CASES = [
    "unknown key",
    "wrong type",
    "wrong bool",
    "out of range",
    "empty grid",
    "unwritable out",
    "out holds results",
    "too many robots",
    "swept seed",
    "unknown option",
    "a value twice",
    "prey starts arrived",
    "float of 400 digits",
    "int of 400 digits",
    "group given a number",
    "group swept over numbers",
    "range step 0",
]


@pytest.mark.parametrize(
    "bad, words",
    [("strategy=5", f"strategy=5: {STRATEGIES}"), ("robot=5", "robot=5: no such option; available: thesis")]
    + [("scenario=1,2", "scenario=1: no such option; available: large, obstacles, polygon, thesis")]
    + [("n_robots=range(3,8,0)", f"{STEP_0}; the form is range(START,STOP,STEP)")],
)
def test_the_api_refuses_a_bad_group_value_or_range_step_with_the_commands_line(bad, words, tmp_path, capsys):
    """swarmvec.run raises ConfigError with the text the command prints after its
    "swarmvec.sweep: error: ": the one override and what it may be, nothing written."""
    with pytest.raises(ConfigError) as e:
        swarmvec.run([bad, *FAST], trials=1, out=tmp_path / "api")
    assert str(e.value) == words
    assert sweep_cli.main([bad, *FAST, "trials=1", f"out={tmp_path / 'cli'}"]) == 2
    assert capsys.readouterr().err == f"swarmvec.sweep: error: {words}\n"
    assert os.listdir(tmp_path) == []


def test_an_out_with_non_ascii_characters_is_told_how_to_quote_it_and_then_runs(tmp_path, capsys):
    """Hydra's lexer takes non-ASCII characters only quoted: out=DIR/ünï was "cannot parse
    this override (LexerNoViableAltException ...)", as if a syntax error. Now one line
    saying to quote it, with the form to type, exit 2, nothing written; that form runs. A
    key with them is an unknown key (with the nearest), not a lexer error."""
    import shlex

    out = tmp_path / "ünï"
    assert sweep_cli.main(["sim.max_steps=10", "trials=1", "quiet=true", f"out={out}"]) == 2
    err = capsys.readouterr().err
    said = f"out={out}: a value with non-ASCII characters (ü) must be quoted: \"out='{out}'\""
    assert err == f"swarmvec.sweep: error: {said}\n"
    assert os.listdir(tmp_path) == []
    [quoted] = shlex.split(err.rpartition(" must be quoted: ")[2])
    assert sweep_cli.main(["sim.max_steps=10", "trials=1", "quiet=true", quoted]) == 0
    assert (out / "trials.parquet").is_file()
    capsys.readouterr()
    assert sweep_cli.main(["prëy_mass=3", "trials=1", f"out={tmp_path / 'o'}"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith(
        "swarmvec.sweep: error: prëy_mass: unknown key; did you mean prey_mass?"
    )


def test_an_empty_out_and_an_m_sweep_into_a_run_are_refused_writing_nothing(tmp_path, capsys, monkeypatch):
    """out= (empty) would write the run into the working directory; -m out=RUN would write
    its jobs' directories into another run's own."""
    monkeypatch.chdir(tmp_path)
    assert sweep_cli.main([*FAST, "trials=1", "out="]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "out=: empty" in err[0] and os.listdir(tmp_path) == []
    run = tmp_path / "run"
    assert sweep_cli.main(["sim.max_steps=10", "trials=1", "quiet=true", f"out={run}"]) == 0
    capsys.readouterr()
    before = sorted(os.listdir(run))
    for target, words in (
        (run, "holds a run of its own"),
        (run / "trials.parquet", "is not a directory"),
        (run / "jobs", f"lies inside {run}, which holds a finished run"),
    ):
        assert sweep_cli.main(["-m", "sim.max_steps=10", "trials=1", f"out={target}"]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and words in err[0], err
    assert sorted(os.listdir(run)) == before


@pytest.mark.parametrize(
    "args, words",
    [
        (["n_robots=3000"], "n_robots=3000: that many robots of radius 0.2 m do not fit"),
        (["n_robots=5,3000"], "n_robots=3000: that many robots"),  # job 0 ran and was written first
        (["prey_mass=3,4.5", "trials=99999999999"], "trials=99999999999: 99999999999 trials need"),
    ],
    ids=["start-box", "second-job", "memory"],
)
def test_an_m_sweep_a_job_would_refuse_is_refused_before_any_job_runs(args, words, tmp_path, capsys):
    """-m: what a job refuses before it writes (a swarm that does not fit in its start box, a
    batch too big for the memory) is refused for every job before Hydra starts any: one
    line, exit 2, nothing written. Hydra wrote out/.hydra and ran the jobs before it, so a
    grid whose second point was refused left the first one's results behind."""
    out = tmp_path / "m"
    rc = sweep_cli.main(["-m", *args, "sim.max_steps=50", "quiet=true", f"out={out}"])
    cap = capsys.readouterr()
    err = cap.err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and words in err[0], cap
    assert "Launching" not in cap.out + cap.err and not out.exists(), cap


@pytest.mark.parametrize("launcher", [[], ["hydra/launcher=joblib"]], ids=["basic", "joblib"])
def test_another_m_sweep_on_an_m_sweeps_out_is_refused_keeping_its_records(launcher, tmp_path, capsys):
    """-m into the out of another -m sweep: refused in one line before Hydra starts, its
    records (out/.hydra) and results untouched; the same command resumes it (Hydra's own
    overrides, such as the launcher, are recorded apart from the sweep's). Hydra wrote the
    new sweep's records over the old one's, and its first job then refused the old job's
    directory: the results of prey_mass=3,4.5 were left described as prey_mass=5,6."""
    out = tmp_path / "m"
    first = ["-m", *launcher, "prey_mass=3,4.5", "trials=1", "sim.max_steps=50", "quiet=true", f"out={out}"]
    assert sweep_cli.main(first) == 0
    capsys.readouterr()
    files = {p: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    assert (out / ".hydra" / "multirun.yaml") in files
    rc = sweep_cli.main(["-m", *launcher, "prey_mass=5,6", *first[2 + len(launcher) :]])
    cap = capsys.readouterr()
    err = cap.err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "Launching" not in cap.out + cap.err, cap
    assert err[0] == (
        f"swarmvec.sweep: error: out={out}: holds the -m sweep 'prey_mass=3,4.5 trials=1 "
        f"sim.max_steps=50 quiet=true out={out}'; the same command resumes it, another would "
        f"replace its records ({out / '.hydra'}): give a new directory"
    )
    assert {p: p.read_bytes() for p in out.rglob("*") if p.is_file()} == files
    assert sweep_cli.main(first) == 0  # the same command: both jobs found finished, untouched
    if not launcher:  # the basic launcher's jobs print here; joblib's in their own processes
        assert capsys.readouterr().out.count("(finished before)") == 2
    results = {p: b for p, b in files.items() if ".hydra" not in p.parts and not p.name.endswith(".log")}
    assert {p: p.read_bytes() for p in results} == results


# a sweeper config of the user's own, with params (Hydra's basic sweeper has none: null)
MINE_SWEEPER = """_target_: hydra._internal.core_plugins.basic_sweeper.BasicSweeper
max_batch_size: null
params:
  recruit: on,off
"""
NO_PARAMS = "the basic sweeper has no params to set (hydra.sweeper.params is null"
P = "hydra.sweeper.params"


@pytest.fixture()
def sweeper_dir(tmp_path):
    d = tmp_path / "conf"
    (d / "hydra" / "sweeper").mkdir(parents=True)
    (d / "hydra" / "sweeper" / "mine.yaml").write_text(MINE_SWEEPER)
    return d


@pytest.mark.parametrize(
    "mine, arg, words",
    [
        # Hydra's basic sweeper: a traceback (OmegaConf cannot set a key in null params)
        (False, f"{P}.prey_mass=", NO_PARAMS),
        (
            False,
            f"{P}.prey_mass='3,4.5'",
            f"{NO_PARAMS}; a sweeper config of its own has them: hydra/sweeper=NAME)",
        ),
        (False, f"{P}.prey_mass=3", "sweep the key itself: prey_mass=A,B"),
        (False, f"{P}.prey_mass=3,4.5", NO_PARAMS),  # Hydra: "Sweeping over Hydra's configuration"
        (False, f"~{P}.prey_mass", NO_PARAMS),
        (False, f"{P}=", "sweep the key itself: KEY=A,B"),
        (False, f"{P}.prey_mass=3,,4", "cannot parse this override"),
        (False, f"{P}.=3", "cannot parse this override"),
        # a sweeper config with params: Hydra's multi-line errors, or a bad value found after
        # Hydra wrote its records into out
        (True, f"+{P}.prey_mass=", f"no values; give them quoted: +{P}.prey_mass='A,B'"),
        (True, f"+{P}.prey_mass=''", "no values"),
        (True, f"+{P}.prey_mass=null", "no values"),
        (
            True,
            f"+{P}.prey_mass=3,4.5",
            f"a param's values are one string: quote them, +{P}.prey_mass='3,4.5'",
        ),
        (True, f"+{P}.prey_mass=range(1,3)", f"quote them, +{P}.prey_mass='range(1,3)'"),
        (True, f"+{P}.prey_mass='3,,4'", "prey_mass=3,,4: cannot parse this override"),
        (True, f"+{P}.prey_mass='abc,4'", "prey_mass=abc: must be a number"),
        (True, f"+{P}.prey_mass=[3,4]", "prey_mass=[3,4]: must be a number"),
        (True, f"+{P}.prey_mass='3,3'", "prey_mass lists 3 twice"),
        (True, f"+{P}.prey_mas='3,4.5'", "prey_mas: unknown key; did you mean prey_mass?"),
        (True, f"+{P}.strategy='thesis,nosuch'", "strategy=nosuch: no such option"),
        (True, f"+{P}.sim.max_steps='50,60'", "sim.max_steps is a nested key"),
        (
            True,
            f"{P}.prey_mass='3,4.5'",
            f"not a param of the mine sweeper (its params: recruit); add it: +{P}",
        ),
        (True, f"+{P}.recruit=on", "recruit is a param of the mine sweeper already: set it without +"),
        (True, f"{P}.recruit='maybe,on'", "recruit=maybe: must be true/false"),
        (True, f"~{P}.prey_mass", "the mine sweeper has no param prey_mass (its params: recruit)"),
        (True, f"{P}={{prey_mass:'3,4.5'}}", f"name the param: {P}.KEY='A,B'"),
    ],
)
def test_a_malformed_sweeper_param_is_one_line_exit_2_nothing_written(
    tmp_path, sweeper_dir, capsys, monkeypatch, mine, arg, words
):
    """-m's hydra.sweeper.params.KEY=VALUES is checked before Hydra starts: one line naming
    the override and what it takes, exit 2, no out and nothing in the working directory."""
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    out = tmp_path / "out"
    sweeper = ["--config-dir", str(sweeper_dir), "hydra/sweeper=mine"] if mine else []
    rc = sweep_cli.main(["-m", *sweeper, arg, *FAST, "trials=1", "quiet=true", f"out={out}"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1, err
    assert err[0].startswith(f"swarmvec.sweep: error: {arg}: ") and words in err[0], err[0]
    assert not out.exists() and os.listdir(work) == []


@pytest.mark.parametrize(
    "param, words",
    [
        ("prey_mas: 3,4.5", "prey_mas: unknown key; did you mean prey_mass?"),
        ("prey_mass: 3,,4", "prey_mass=3,,4: cannot parse this override"),
        ("prey_mass: ''", "no values; give them quoted, e.g. prey_mass: 'A,B'"),
        ("prey_mass:", "no values; give them quoted"),
        ("prey_mass: abc,4", "prey_mass=abc: must be a number"),
        ("prey_mass: [3, 4.5]", "prey_mass=[3,4.5]: must be a number"),
        ("prey_mass: 3,3", "prey_mass lists 3 twice"),
        ("prey_mass: -1", "prey_mass=-1.0: must be > 0"),
        ("recruit: maybe", "recruit=maybe: must be true/false"),
        ("strategy: thesis,nosuch", "strategy=nosuch: no such option; available: "),
        ("sim: {max_steps: 50}", "a group of keys; give each its own param by its path, e.g. sim.max_steps"),
    ],
)
def test_a_bad_param_in_a_sweeper_config_file_is_one_line_exit_2_nothing_written(
    tmp_path, capsys, monkeypatch, param, words
):
    """The params of a user's sweeper config file (--config-dir DIR with DIR/hydra/sweeper/
    bad.yaml), with the command line's hydra.sweeper.params applied, are checked before Hydra
    starts as the command line's are: one line naming the param, its file and what it takes,
    exit 2, no out and nothing in the working directory (Hydra wrote out/.hydra, then failed
    in several lines with exit 1)."""
    path = tmp_path / "conf" / "hydra" / "sweeper" / "bad.yaml"
    path.parent.mkdir(parents=True)
    path.write_text(MINE_SWEEPER.replace("recruit: on,off", f"n_robots: 4,5\n  {param}"))
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    out = tmp_path / "out"
    args = ["--config-dir", str(tmp_path / "conf"), "hydra/sweeper=bad", f"{P}.n_robots='5'"]
    rc = sweep_cli.main(["-m", *args, *FAST, "trials=1", "quiet=true", f"out={out}"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1, err
    key = param.partition(":")[0]
    head = f"swarmvec.sweep: error: {P}.{key}: "
    assert err[0].startswith(head) and f" (in {path}, the bad sweeper's config): " in err[0], err[0]
    assert words in err[0], err[0]
    assert not out.exists() and os.listdir(work) == []


def test_a_sweeper_param_is_given_to_the_jobs_as_the_sweeper_writes_it(sweeper_dir):
    """The forms Hydra takes pass, each as the sweep its jobs get (a deleted one: none)."""
    from swarmvec.config import config_dirs, sweeper_params

    with config_dirs([sweeper_dir]):
        got = sweeper_params(
            ["hydra/sweeper=mine", f"+{P}.prey_mass='3,4.5'", f"{P}.recruit=on", "trials=1", f"~{P}.recruit"]
        )
        assert got == [(f"+{P}.prey_mass='3,4.5'", "prey_mass=3,4.5")]
        assert sweeper_params(["hydra/sweeper=mine", f"++{P}.recruit='on'"]) == [
            (f"++{P}.recruit='on'", "recruit=on")
        ]
        # the file's params too, named by their file (the caller checks each)
        here = f"(in {sweeper_dir / 'hydra' / 'sweeper' / 'mine.yaml'}, the mine sweeper's config)"
        assert sweeper_params(["hydra/sweeper=mine", "trials=1"]) == [
            (f"{P}.recruit: on,off {here}", "recruit=on,off")
        ]
        assert sweeper_params(["hydra/sweeper=mine", f"+{P}.prey_mass='3'"]) == [
            (f"{P}.recruit: on,off {here}", "recruit=on,off"),
            (f"+{P}.prey_mass='3'", "prey_mass=3"),
        ]
    assert sweeper_params(["prey_mass=3,4.5", "hydra/launcher=basic"]) == []


def test_a_bad_param_of_a_sweeper_file_that_the_command_line_replaces_is_not_checked(tmp_path):
    """The jobs get the file's params with the command line's applied: a bad value the
    command line replaces or deletes never reaches them."""
    from swarmvec.config import config_dirs, sweeper_params

    path = tmp_path / "hydra" / "sweeper" / "bad.yaml"
    path.parent.mkdir(parents=True)
    path.write_text(MINE_SWEEPER.replace("recruit: on,off", "recruit: maybe"))
    with config_dirs([tmp_path]):
        assert sweeper_params(["hydra/sweeper=bad", f"{P}.recruit='on,off'"]) == [
            (f"{P}.recruit='on,off'", "recruit=on,off")
        ]
        assert sweeper_params(["hydra/sweeper=bad", f"~{P}.recruit"]) == []


def check_rejected(rc, stdout, stderr, out, fragment):
    assert rc == 2, stderr
    lines = stderr.strip().splitlines()
    assert len(lines) == 1, stderr
    assert "Traceback" not in stderr and lines[0].startswith("swarmvec.sweep: error: ")
    assert fragment in lines[0]
    assert stdout == ""
    if out.name == "used":
        assert os.listdir(out) == ["manifest.json"]
    else:
        assert not out.exists()


@pytest.mark.parametrize("case", CASES)
def test_bad_input_is_one_stderr_line_exit_2_and_no_output(case, tmp_path, capsys):
    args, out, fragment = bad_cases(tmp_path)[case]
    rc = sweep_cli.main([*args, *FAST, "trials=1", f"out={out}"])
    cap = capsys.readouterr()
    check_rejected(rc, cap.out, cap.err, out, fragment)


@pytest.mark.slow
@pytest.mark.parametrize("case", CASES)
def test_bad_command_exits_2_with_one_stderr_line_and_no_output(case, tmp_path):
    """Each bad command as its own process (each case its own: a module fixture running
    them all was built again by every pytest-xdist worker that drew one of the cases)."""
    args, out, fragment = bad_cases(tmp_path)[case]
    check_rejected(*finish(command(*args, *FAST, "trials=1", f"out={out}")), out, fragment)


# Hydra's command-line flags with and without -m: (arguments, exit code, words in the one
# stderr line for 2, or at the start of stdout for 0). "before" notes the forms that ended
# otherwise before the fix: a Hydra traceback (tb), Hydra's multi-line argparse or other
# error (hydra), a sweep that ran, ignoring the flag (ran), or a misleading line (line).
CFG_DROP = "drop -m: python -m swarmvec.sweep --cfg KEY=V"
ONE = "Hydra takes one of -m, --cfg, --info, --run, --shell-completion"
HYDRA_FLAG_CASES = {
    "-m --cfg job": (["-m", "--cfg", "job"], 2, f"--cfg job and -m: {ONE}; to print"),  # tb
    "-m --cfg hydra": (["-m", "--cfg", "hydra"], 2, "--cfg hydra and -m"),  # tb
    "-m --cfg all": (["-m", "--cfg", "all"], 2, "--cfg all and -m"),  # tb
    "-m -c job": (["-m", "-c", "job"], 2, "-c job and -m"),  # tb
    "--multirun --cfg=job": (["--multirun", "--cfg=job"], 2, "--cfg=job and --multirun"),  # tb
    "-m --cfg": (["-m", "--cfg"], 2, CFG_DROP),  # hydra
    "-m --cfg job --resolve": (["-m", "--cfg", "job", "--resolve"], 2, "--cfg job and -m"),  # tb
    "-m --resolve": (["-m", "--resolve"], 2, "--resolve: only with Hydra's --cfg"),  # tb
    "-m --package sim": (["-m", "--package", "sim"], 2, "--package sim: only with Hydra's --cfg"),  # ran
    "-m -p sim": (["-m", "-p", "sim"], 2, "-p sim: only with Hydra's --cfg"),  # ran
    "-m --info": (["-m", "--info"], 2, "--info and -m: " + ONE),  # hydra
    "-m -i config": (["-m", "-i", "config"], 2, "-i config and -m"),  # tb
    "-m --run": (["-m", "--run"], 2, "without it the grid runs in one batch"),  # tb
    "-m -r": (["-m", "-r"], 2, "-r and -m"),  # tb
    "-m --shell-completion": (["-m", "--shell-completion"], 2, "--shell-completion and -m"),  # tb
    "-m -sc": (["-m", "-sc"], 2, "-sc and -m"),  # tb
    "-m --mul --cfg job": (["-m", "--mul", "--cfg", "job"], 2, "--cfg job and -m"),  # tb
    "-m -cn other": (["-m", "-cn", "other"], 2, "-cn other: swarmvec.sweep's config is config"),  # hydra
    "-m --config-path /tmp": (["-m", "--config-path", "/tmp"], 2, "--config-path /tmp: swarmvec"),  # hydra
    "-m --experimental-rerun": (["-m", "--experimental-rerun", "x.pickle"], 2, "records the command"),  # tb
    "-m --frobnicate": (["-m", "--frobnicate"], 2, "--frobnicate: unknown option; with -m"),  # hydra
    "-m --run=x": (["-m", "--run=x"], 2, "--run=x: --run takes no value"),  # hydra
    "-m two --config-dir": (["-m", "-cd", "CD", "-cd", "CD"], 2, "--config-dir given 2 times"),  # hydra
    # a directory flag with no directory, or an empty one (Hydra's abspath("") is the working
    # directory) or another flag for one: ran with the working directory (cwd), took the flag or
    # the word after a --cfg as its directory (took), or said the flag is unknown (line)
    "-m -cd=": (["-m", "-cd="], 2, "-cd=: needs a directory"),  # cwd
    "-m --config-dir ''": (["-m", "--config-dir", ""], 2, "--config-dir '': needs a directory"),  # cwd
    "--config-dir=": (["--config-dir="], 2, "--config-dir=: needs a directory"),  # cwd
    "-cd ''": (["-cd", ""], 2, "-cd '': needs a directory"),  # cwd
    "-cd=": (["-cd="], 2, "-cd=: needs a directory"),  # line
    "-cd --cfg": (["-cd", "--cfg"], 2, "-cd: needs a directory"),  # took
    "--config-dir --hydra-help": (["--config-dir", "--hydra-help"], 2, "--config-dir: needs a"),  # took
    "-cd --frobnicate": (["-cd", "--frobnicate"], 2, "-cd: needs a directory"),  # took
    "-cd=CD --cfg": (["-cd=CD", "--cfg"], 0, "# point 0: prey_mass=3"),  # line: unknown option
    "-m --hydra-help": (["-m", "--hydra-help"], 0, "Hydra ("),  # tb
    "-m --hydra-help -cd": (["-m", "--hydra-help", "-cd", "CD"], 0, "Hydra ("),  # tb
    # swarmvec's version, with and without -m (-m printed Hydra's alone; without it, refused)
    "-m --version": (["-m", "--version"], 0, f"swarmvec {swarmvec.__version__} ("),
    "-m --help": (["-m", "--help"], 0, "usage: python -m swarmvec.sweep"),
    "-m -h": (["-m", "-h"], 0, "usage: python -m swarmvec.sweep"),
    "--hydra-help": (["--hydra-help"], 0, "Hydra ("),  # line: unknown option
    "--cfg": (["--cfg"], 0, "# point 0: prey_mass=3"),
    "--cfg job": (["--cfg", "job"], 0, "# point 0: prey_mass=3"),  # line: cannot parse 'job'
    "-c job": (["-c", "job"], 0, "# point 0: prey_mass=3"),  # line: -c unknown option
    "--cfg=job": (["--cfg=job"], 0, "# point 0: prey_mass=3"),  # line: unknown option
    "--cfg hydra": (["--cfg", "hydra"], 2, "--cfg hydra: a run without -m has no Hydra config"),  # line
    "--cfg all": (["--cfg", "all"], 2, "--cfg all: a run without -m has no Hydra config"),  # line
    "--cfg=x": (["--cfg=x"], 2, "--cfg=x: --cfg takes job or no value"),
    "--info": (["--info"], 2, "--info: unknown option"),
    "--run": (["--run"], 2, "--run: unknown option"),
    "--resolve": (["--cfg", "--resolve"], 2, "--resolve: unknown option"),
    "--version": (["--version"], 0, f"swarmvec {swarmvec.__version__} ("),
    # a long option shortened where no other begins the same is that option, with and without
    # -m alike (Hydra's argparse took them with -m; without it they were "unknown option": line),
    # an ambiguous one is refused naming what it could be (line; with -m: "unknown option")
    "--config-d CD --cfg": (["--config-d", "CD", "--cfg"], 0, "# point 0: prey_mass=3"),  # line
    "--config-d=CD --cf job": (["--config-d=CD", "--cf", "job"], 0, "# point 0: prey_mass=3"),  # line
    "-m --config-d CD --hel": (["-m", "--config-d", "CD", "--hel"], 0, "usage: python -m swarmvec.sweep"),
    "--hel": (["--hel"], 0, "usage: python -m swarmvec.sweep"),  # line
    "--hydra-h": (["--hydra-h"], 0, "Hydra ("),  # line
    "--mul --cfg job": (["--mul", "--cfg", "job"], 2, "--cfg job and --mul (--multirun): " + ONE),  # line
    "--multirun=x": (["--multirun=x"], 2, "--multirun=x: --multirun takes no value"),  # line
    # a line about a shortened one says what was typed and what it stands for (it said the
    # whole name alone: "--version: unknown option" of --ver)
    "--ver": (["--ver"], 0, f"swarmvec {swarmvec.__version__} ("),
    "--ver=3": (["--ver=3"], 2, "error: --ver=3 (--version): unknown option"),
    "--cf hydra": (["--cf", "hydra"], 2, "error: --cf (--cfg) hydra: a run without -m has no Hydra"),
    "--cf=x": (["--cf=x"], 2, "error: --cf=x (--cfg): --cfg takes job or no value"),
    "--mul=x": (["--mul=x"], 2, "error: --mul=x (--multirun): --multirun takes no value"),
    "--config-d --cfg": (["--config-d", "--cfg"], 2, "error: --config-d (--config-dir): needs a directory"),
    "-m --config-d=": (["-m", "--config-d="], 2, "error: --config-d= (--config-dir): needs a directory"),
    "-m --res": (["-m", "--res"], 2, "error: --res (--resolve): only with Hydra's --cfg"),
    "-m --inf": (["-m", "--inf"], 2, "error: --inf (--info) and -m: " + ONE),
    "-m --config-n other": (["-m", "--config-n", "other"], 2, "error: --config-n (--config-name) other: "),
    # Hydra's --config-name/-cn and --config-path/-cp, the same with and without -m (without it
    # "unknown option", and -cn config, which -m takes, too)
    "-cn other": (["-cn", "other"], 2, "error: -cn other: swarmvec.sweep's config is config"),
    "--config-name=other": (["--config-name=other"], 2, "error: --config-name=other: swarmvec.sweep's"),
    "--config-n other": (["--config-n", "other"], 2, "error: --config-n (--config-name) other: "),
    "-cp /tmp": (["-cp", "/tmp"], 2, "error: -cp /tmp: swarmvec.sweep composes its own conf/"),
    "--config-path /tmp": (["--config-path", "/tmp"], 2, "error: --config-path /tmp: swarmvec.sweep"),
    "-m -cp /tmp": (["-m", "-cp", "/tmp"], 2, "error: -cp /tmp: swarmvec.sweep composes its own conf/"),
    "-cn config --cfg": (["-cn", "config", "--cfg"], 0, "# point 0: prey_mass=3"),
    "-cn=config -cd CD --cfg": (["-cn=config", "-cd", "CD", "--cfg"], 0, "# point 0: prey_mass=3"),
    "--config-name config --cfg": (["--config-name", "config", "--cfg"], 0, "# point 0: prey_mass=3"),
    "--c": (
        ["--c"],
        2,
        "--c: ambiguous option; it could be --cfg, --config-path, --config-name, --config-dir",
    ),
    "-m --config CD": (["-m", "--config", "CD"], 2, "--config: ambiguous option; it could be --config-path"),
    "--config CD": (["--config", "CD"], 2, "--config: ambiguous option; it could be --config-path"),
}


@pytest.mark.parametrize("case", list(HYDRA_FLAG_CASES))
def test_hydra_flags_with_and_without_m_work_or_are_one_line(case, tmp_path, capsys, monkeypatch):
    """Hydra takes one of -m, --cfg, --info, --run, --shell-completion: with -m the others are
    one line naming the flag and -m and saying what works, exit 2, nothing written (not a
    Hydra traceback); --hydra-help is Hydra's help; --cfg job (-c job) without -m is --cfg."""
    flags, code, words = HYDRA_FLAG_CASES[case]
    (tmp_path / "cd").mkdir()
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    monkeypatch.setattr(sys, "argv", ["swarmvec.sweep"])  # -m hands Hydra its argv
    argv = [str(tmp_path / "cd") if a == "CD" else a.replace("=CD", f"={tmp_path / 'cd'}") for a in flags]
    rc = sweep_cli.main([*argv, "prey_mass=3,4.5", "sim.max_steps=10", "trials=1", "quiet=true", "out=o"])
    out, err = capsys.readouterr()
    assert rc == code, (rc, err)
    if code == 2:
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("swarmvec.sweep: error: "), err
        assert words in lines[0], lines[0]
        assert out == ""
    else:
        assert out.lstrip().startswith(words) or words in out.splitlines()[0], out[:300]
    assert os.listdir(work) == [] and os.listdir(tmp_path / "cd") == []


def test_the_flag_table_is_hydras():
    """-m reads its command line as Hydra's argparse does: the same options and spellings."""
    from hydra._internal.utils import get_args_parser

    theirs = {
        tuple(sorted(a.option_strings)): a.choices for a in get_args_parser()._actions if a.option_strings
    }
    ours = {tuple(sorted(o for o in (n, s) if o)): k for n, (s, k) in sweep_cli._HYDRA_OPTIONS.items()}
    assert set(ours) == set(theirs)
    for opts, choices in theirs.items():
        if choices is not None:
            assert tuple(choices) == ours[opts], opts
