"""The experiment scripts' command lines (experiments/*.py), read without running them; quick.py
run once, tiny."""

from __future__ import annotations

import ast
import importlib
import os
import textwrap
from pathlib import Path

import pytest
from runs import one_line, process

EXPERIMENTS = Path(__file__).resolve().parents[1] / "experiments"


def _parsers(path: Path) -> list[ast.Call]:
    calls = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Call):
            f = node.func
            if (isinstance(f, ast.Attribute) and f.attr in PARSERS) or (
                isinstance(f, ast.Name) and f.id in PARSERS
            ):
                calls.append(node)
    return calls


PARSERS = ("ArgumentParser", "ScriptParser")


SCRIPTS = sorted(p for p in EXPERIMENTS.glob("*.py") if _parsers(p))


def _descriptions(path: Path) -> list[str]:
    """What --help prints as the description of the script `path`: its ArgumentParser's
    description= evaluated with the module's docstring as __doc__ (studies.py's `doc` is the
    docstring of each study script that hands it over)."""
    out = []
    for call in _parsers(path):
        kw = {k.arg: k.value for k in call.keywords}
        assert "description" in kw, f"{path.name}: ArgumentParser without a description"
        expr = compile(ast.Expression(kw["description"]), str(path), "eval")
        if "doc" in expr.co_names:
            docs = [
                ast.get_docstring(ast.parse(p.read_text(encoding="utf-8")), clean=False) for p in _users(path)
            ]
            assert docs, f"{path.name}: no script hands it a docstring"
        else:
            docs = [ast.get_docstring(ast.parse(path.read_text(encoding="utf-8")), clean=False)]
        out += [" ".join(str(eval(expr, {"__doc__": d, "doc": d})).split()) for d in docs]  # noqa: S307
    return out


def _users(module: Path) -> list[Path]:
    return [p for p in EXPERIMENTS.glob("*.py") if f"import {module.stem}" in p.read_text(encoding="utf-8")]


def test_there_are_scripts_to_check():
    names = {p.stem for p in SCRIPTS}
    assert {"compile_profile", "compare_strategies", "scaling", "compose_time", "studies"} <= names


@pytest.mark.parametrize("path", SCRIPTS, ids=lambda p: p.name)
def test_each_scripts_help_describes_it_in_whole_sentences(path):
    """The description --help prints is the docstring's first paragraph, ending its
    sentence (it used to be the first line, cut mid-sentence)."""
    for text in _descriptions(path):
        assert text[-1] in ".?!", (
            f"{path.name}: --help description stops mid-sentence: {textwrap.shorten(text, 200)}"
        )
        assert len(text) > 20


def _out_defaults(path: Path) -> list[str]:
    """The source text of the default of each `--out` option the script `path` declares,
    with that of the module-level assignments of the names it uses (DEFAULT_OUT = ...),
    theirs in turn."""
    src = path.read_text(encoding="utf-8")
    tree = ast.parse(src)
    assigned = {
        t.id: ast.get_source_segment(src, node.value)
        for node in tree.body
        if isinstance(node, ast.Assign)
        for t in node.targets
        if isinstance(t, ast.Name)
    }

    def resolved(text: str, seen: frozenset = frozenset()) -> str:
        names = {n.id for n in ast.walk(ast.parse(text, mode="eval")) if isinstance(n, ast.Name)}
        more = [resolved(assigned[n], seen | {n}) for n in sorted(names - seen) if n in assigned]
        return " ".join([text, *more])

    found = []
    for node in ast.walk(tree):
        if (
            isinstance(node, ast.Call)
            and isinstance(node.func, ast.Attribute)
            and node.func.attr == "add_argument"
            and any(isinstance(a, ast.Constant) and a.value == "--out" for a in node.args)
        ):
            found += [
                resolved(ast.get_source_segment(src, k.value)) for k in node.keywords if k.arg == "default"
            ]
    return found


def test_no_script_writes_into_a_committed_study_by_default():
    """A committed study (experiments/studies/...) is rewritten only when --out names it:
    a run with the defaults must not overwrite the data the README's tables come from."""
    defaults = {p.name: _out_defaults(p) for p in SCRIPTS}
    assert defaults["straightness.py"] and defaults["compare_strategies.py"]  # the check sees them
    assert "results" in defaults["compare_strategies.py"][0]  # through DEFAULT_OUT
    for name, texts in defaults.items():
        for text in texts:
            assert "studies" not in text, f"{name}: --out defaults to {text}"


def test_quick_runs_and_names_each_points_own_states():
    """experiments/quick.py (TRIALS SEED [KEY=VALUE ...]) runs a tiny grid to its end. It
    named the occupied states from fsm.STATE_NAMES / fsm.N_STATES, which the engine lost when
    strategies became data (an AttributeError after the batch had run); it takes them from
    each point's own strategy now."""
    import subprocess
    import sys

    env = {**os.environ, "NUMBA_NUM_THREADS": "1"}
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(EXPERIMENTS.parent), env.get("PYTHONPATH")]))
    cmd = [sys.executable, str(EXPERIMENTS / "quick.py"), "1", "0", "sim.max_steps=3000"]
    res = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=600)
    assert res.returncode == 0, res.stderr
    lines = res.stdout.splitlines()
    assert sum(line.startswith("m=") for line in lines) == 4 and lines[-1].startswith("wall ")
    assert "walk=" in res.stdout  # 30 s in, every robot has walked


def test_every_scripts_parser_is_the_shared_one():
    """Every script reads its command line with cli.ScriptParser (one-line errors, exit 2),
    not argparse's own, whose errors are a usage block and a line "usage: ... error: ..."."""
    for path in SCRIPTS:
        for call in _parsers(path):
            f = call.func
            assert (f.attr if isinstance(f, ast.Attribute) else f.id) == "ScriptParser", (
                f"{path.name}:{call.lineno}: argparse.ArgumentParser; use swarmvec.cli.ScriptParser"
            )


def test_no_scripts_number_option_is_argparses_own_int_or_float():
    """A whole-number or seed option is typed with the shared checks (cli.whole, cli.SEED, ...),
    whose refusal says what is allowed ("x: must be a whole number >= 1"), not type=int's
    "invalid int value: 'x'" (compare_strategies' --trials and --seed were)."""
    for path in SCRIPTS:
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Call) and getattr(node.func, "attr", None) == "add_argument":
                for k in node.keywords:
                    bare = isinstance(k.value, ast.Name) and k.value.id in ("int", "float")
                    assert not (k.arg == "type" and bare), (
                        f"{path.name}:{node.lineno}: type={k.value.id}; use swarmvec.cli's checks"
                    )


# a script and a bad command line: the words its one stderr line must hold
BAD_COMMANDS = {
    "fidelity.py": (["--trials", "0"], "argument --trials: 0: must be a whole number >= 1"),
    "compare_strategies.py": (["--trials", "x"], "argument --trials: x: must be a whole number >= 1"),
    "compare_strategies.py --seed": (
        ["--seed", "-1"],
        "argument --seed: -1: must be a whole number in [0, 2**63)",
    ),
    "path_shape.py": (["--trials"], "argument --trials: expected one argument"),
    "straightness.py": (["--frob"], "unrecognized arguments: --frob"),
    "calibrate.py": (["--seeds", "-1"], "argument --seeds: -1: must be a whole number in [0, 2**63)"),
    "scaling.py": (["--threads", "999"], "argument --threads: 999: must be a whole number in 1.."),
    "profile_stages.py": (["--rounds", "0"], "argument --rounds: 0: must be a whole number >= 1"),
    "compile_profile.py": (["--top", "x"], "argument --top: x: must be a whole number >= 0"),
    "study_fastest.py": (["--size", "huge"], "argument --size: invalid choice: 'huge'"),
    # these two read sys.argv by hand: --help was a ValueError traceback, or ran the benchmark
    "quick.py": (["x", "0"], "argument trials: x: must be a whole number >= 1"),
    "quick.py --seed": (["1"], "the following arguments are required: seed"),
    "simple_controller_throughput.py": (["--reps", "0"], "argument --reps: 0: must be a whole number >= 1"),
}


@pytest.mark.parametrize("script", list(BAD_COMMANDS))
def test_a_bad_command_line_of_a_script_is_one_line_naming_it_exit_2(script, tmp_path):
    """As the commands' (swarmvec.X: error: ...): "NAME: error: WHAT (see python
    experiments/NAME.py --help)", exit 2, nothing on stdout. It was argparse's usage line
    and "NAME.py: error: ..." below it."""
    args, words = BAD_COMMANDS[script]
    script = script.split()[0]  # "NAME.py --option": another bad command line of NAME.py
    p = process(str(EXPERIMENTS / script), *args, timeout=120)
    line = one_line(p.stderr)
    assert p.returncode == 2 and p.stdout == "", p
    name = script.removesuffix(".py")
    assert line.startswith(f"{name}: error: {words}"), line
    assert line.endswith(f"(see python experiments/{script} --help)"), line


@pytest.fixture
def scripts(monkeypatch):
    """The experiments' modules importable (as their tests import them)."""
    monkeypatch.syspath_prepend(str(EXPERIMENTS))
    return lambda name: importlib.import_module(name)


def _refused(main, argv, capsys) -> str:
    """main(argv)'s one stderr line, once it has exited 2 (returned or raised)."""
    try:
        rc = main(argv)
    except SystemExit as e:
        rc = e.code
    err = capsys.readouterr().err
    assert rc == 2, err
    return one_line(err)


def _never(*a, **k):
    raise AssertionError("ran")


def test_a_scripts_own_refusals_are_one_line_before_it_runs(scripts, tmp_path, monkeypatch, capsys):
    """What a script checks itself is said the same way, before any run: a bad --seeds of
    fidelity, an --out of straightness that is a file (it failed at the end, after every
    run), a --rev of path_shape that is no commit (a traceback), an override calibrate's
    simulator refuses (a traceback), a swarm size scaling's config refuses (after the
    smaller ones were timed)."""
    fidelity, straightness, path_shape = scripts("fidelity"), scripts("straightness"), scripts("path_shape")
    calibrate, scaling = scripts("calibrate"), scripts("scaling")
    line = _refused(fidelity.main, ["--seeds", "9-3"], capsys)
    assert line.startswith("fidelity: error: argument --seeds: 9-3: master seeds >= 0 as LOW-HIGH"), line
    monkeypatch.setattr(straightness, "measure", _never)
    (tmp_path / "afile").write_text("x")
    line = _refused(straightness.main, ["--out", str(tmp_path / "afile")], capsys)
    assert line.startswith(
        f"straightness: error: --out {tmp_path / 'afile'}: exists and is not a directory"
    ), line
    monkeypatch.setattr(path_shape, "sweep", _never)
    line = _refused(path_shape.main, ["--rev", "no-such-commit"], capsys)
    assert line.startswith("path_shape: error: --rev: git rev-parse") and "no-such-commit" in line, line
    line = _refused(path_shape.main, ["--set", "prey_mas=3"], capsys)
    assert line.startswith("path_shape: error: --set prey_mas=3: prey_mas: unknown key"), line
    line = _refused(calibrate.main, ["--trials", "1", "prey_mas=3"], capsys)
    assert line.startswith("calibrate: error: prey_mas: unknown key; did you mean prey_mass?"), line
    monkeypatch.setattr(scaling, "measure", _never)
    line = _refused(scaling.main, ["--robots", "5", "100000"], capsys)
    assert line.startswith("scaling: error: n_robots=100000"), line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]


@pytest.mark.parametrize("study", ["study_fastest", "study_calibrate"])
def test_a_studys_out_that_cannot_be_written_is_one_line_before_it_runs(study, scripts, tmp_path, capsys):
    """study_fastest --out /proc/x was a FileNotFoundError traceback; study_calibrate's said it
    as the optimiser's out=. Both now name --out, exit 74, before anything runs."""
    mod, studies = scripts(study), scripts("studies")
    (tmp_path / "afile").write_text("x")
    cases = (
        ("/proc/swarmvec-x", "cannot write there"),
        (str(tmp_path / "afile"), "exists and is not a directory"),
    )
    for out, why in cases:
        rc = studies.main(study, mod.__doc__, mod.SIZES, _never, ["--out", out])
        assert rc == 74
        line = one_line(capsys.readouterr().err)
        assert line.startswith(f"{study}: error: --out {out}: {why}"), line


def test_an_override_digest_reposition_angles_or_cluster_overhead_refuse_is_one_line(
    scripts, monkeypatch, capsys
):
    """An override the simulator refuses is the script's one line naming it, exit 2, nothing
    on stdout, before any run. digest and reposition_angles printed a traceback of
    ConfigError; cluster_overhead's sweep said it, as swarmvec.sweep's lines, exit 1."""
    import sys

    digest, reposition = scripts("digest"), scripts("reposition_angles")
    overhead = scripts("cluster_overhead")
    line = _refused(digest.main, ["--trials", "1", "prey_mass=abc"], capsys)
    assert line == "digest: error: prey_mass=abc: must be a number", line
    line = _refused(reposition.main, ["--trials", "1", "trails=1"], capsys)
    assert line.startswith("reposition_angles: error: trails: unknown key; did you mean trials?"), line
    monkeypatch.setattr(sys, "path", list(sys.path))  # main puts its ROOT first
    monkeypatch.setattr(overhead, "sweeps", _never)
    argv = ["sweeps", "--trials", "1", "--reps", "1", "--extra", "prey_mas=3"]
    line = _refused(overhead.main, argv, capsys)
    assert line.startswith("cluster_overhead sweeps: error: --extra prey_mas=3: prey_mas: unknown key"), line
    assert capsys.readouterr().out == ""


def test_a_sweep_of_cluster_overhead_that_fails_is_one_line(scripts, tmp_path, monkeypatch):
    """A sweep failing for another reason (a full disk) is one line of cluster_overhead's
    with the sweep's last line; it was the sweep's stderr as it was, and a blank line."""
    import subprocess

    overhead = scripts("cluster_overhead")
    said = "a warning\nswarmvec.sweep: error: out=X: cannot write the results (No space left on device)\n"
    failed = subprocess.CompletedProcess([], 74, "", said)
    monkeypatch.setattr(overhead.subprocess, "run", lambda *a, **k: failed)
    with pytest.raises(SystemExit) as e:
        overhead.command(["trials=1"], tmp_path / "out")
    assert e.value.code == (
        "cluster_overhead: error: the sweep exited 74: "
        "swarmvec.sweep: error: out=X: cannot write the results (No space left on device)"
    )


def _failing_checkout(tmp_path: Path, code: str) -> Path:
    """A tree whose `python -m swarmvec.sweep` is `code` (what path_shape runs as a command)."""
    (tmp_path / "tree" / "swarmvec").mkdir(parents=True)
    (tmp_path / "tree" / "swarmvec" / "__init__.py").write_text("")
    (tmp_path / "tree" / "swarmvec" / "sweep.py").write_text(textwrap.dedent(code))
    return tmp_path / "tree"


@pytest.mark.parametrize(
    "code, rc, words",
    [
        (  # the sweep's own error, on the last of its lines
            """
            import sys
            print("a warning first", file=sys.stderr)
            sys.exit("swarmvec.sweep: error: out=X: cannot write the results (No space left on device)")
            """,
            1,
            "exited 1: swarmvec.sweep: error: out=X: cannot write the results (No space left on device)",
        ),
        ("import os; os._exit(74)", 74, "exited 74 and said nothing"),
        ("import os, signal; os.kill(os.getpid(), signal.SIGKILL)", 137, "was killed by signal 9"),
        ("pass", 1, "FileNotFoundError: /"),  # exits 0 and writes nothing to read
    ],
    ids=["its-error", "silent-74", "killed", "no-results"],
)
def test_a_sweep_of_path_shape_that_fails_is_one_line_naming_it(
    code, rc, words, scripts, tmp_path, monkeypatch, capsys
):
    """A sweep that fails part-way for another reason than the script's arguments (a full
    disk, a kill, results it cannot read) is one line naming the run and what failed, the
    sweep's exit code (128 + N for signal N; 1 when it is no sweep's), nothing on stdout and
    no --out written. It was a traceback of RuntimeError (or FileNotFoundError)."""
    import sys

    path_shape = scripts("path_shape")
    monkeypatch.setattr(sys, "path", list(sys.path))  # main puts its ROOT first
    monkeypatch.setattr(path_shape, "ROOT", _failing_checkout(tmp_path, code))
    try:
        got = path_shape.main(["--trials", "1", "--out", str(tmp_path / "tables.txt")])
    except BaseException as e:  # noqa: BLE001 - what it was: a traceback
        got = e
    out, err = capsys.readouterr()
    assert got == rc, (got, err)
    line = one_line(err)
    assert line.startswith("path_shape: error: ") and "this checkout (" in line and words in line, line
    assert out == "" and not (tmp_path / "tables.txt").exists()


def test_path_shape_interrupted_is_one_line(scripts, tmp_path, monkeypatch, capsys):
    """Ctrl-C during its sweeps: "path_shape: interrupted; nothing written", exit 130 (it was
    a traceback of KeyboardInterrupt)."""
    path_shape = scripts("path_shape")

    def stopped(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(path_shape, "sweep", stopped)
    try:
        got = path_shape.main(["--trials", "1", "--out", str(tmp_path / "tables.txt")])
    except BaseException as e:  # noqa: BLE001
        got = e
    out, err = capsys.readouterr()
    assert got == 130 and one_line(err) == "path_shape: interrupted; nothing written", (got, err)
    assert out == "" and not (tmp_path / "tables.txt").exists()


def test_path_shape_trials_the_sweep_refuses_is_its_line_exit_2():
    """--trials beyond memory, which only the sweep checks: its refusal, as one line of
    path_shape's naming the run, exit 2 (a traceback of RuntimeError, exit 1)."""
    p = process(str(EXPERIMENTS / "path_shape.py"), "--trials", "100000000000", timeout=300)
    line = one_line(p.stderr)
    assert p.returncode == 2 and p.stdout == "", p
    assert line.startswith("path_shape: error: the sweep of this checkout ("), line
    assert "exited 2: swarmvec.sweep: error: trials=100000000000: " in line, line


def test_path_shape_of_a_run_where_no_trial_succeeded_says_so(scripts):
    """A run whose trials all failed (--set sim.max_steps=10) has no successful trial to
    measure: its table says so. It was a KeyError ('prey_mass'), said as "reading the
    results of ... with sim.max_steps=10: KeyError: 'prey_mass'", exit 1."""
    path_shape = scripts("path_shape")
    label = "this checkout with sim.max_steps=10"
    none = [{"prey_mass": m, "recruit": r, "success": False} for m in (3.0, 4.5) for r in (True, False)]
    for df in (path_shape.pd.DataFrame([]), path_shape.pd.DataFrame(none)):
        text = path_shape.table(label, df)
        assert text == f"{label}\n  no trial succeeded at any point: no path to measure"


def test_path_shape_shows_a_point_where_no_trial_succeeded(scripts, tmp_path):
    """A point whose trials all failed has its line, saying so (it was left out of the table,
    which then looked like a grid of fewer points); another point's figures are over its
    successful trials only. shape() has a row for every trial of a real run, failed ones too."""
    from swarmvec import api

    path_shape = scripts("path_shape")
    out = tmp_path / "run"
    api.run(["prey_mass=3,4.5", "sim.max_steps=10"], trials=1, out=out)
    df = path_shape.shape(out)
    assert len(df) == 2 and sorted(df["prey_mass"]) == [3.0, 4.5] and not df["success"].any(), df

    ok = {"success": True, "straight_m": 10.0, "p0.1": 12.0, "p1": 11.5, "p5": 11.0, "dev": 1.0}
    rows = [
        {"prey_mass": 3.0, "recruit": True, **ok, "path": 12.0, "wall": False},
        {"prey_mass": 3.0, "recruit": True, **ok, "path": 14.0, "wall": True},
        {"prey_mass": 3.0, "recruit": True, "success": False},
        {"prey_mass": 4.5, "recruit": True, "success": False},
    ]
    lines = path_shape.table("run", path_shape.pd.DataFrame(rows)).splitlines()
    assert len(lines) == 4 and lines[0] == "run", lines
    assert lines[2].split()[:5] == ["3", "kg", "recruit", "2", "13.00"], lines
    assert lines[2].split()[-2] == "0.50", lines  # the wall share of the two that arrived
    assert lines[3].split() == "4.5 kg recruit 0 no trial succeeded: no path to measure".split(), lines


def test_a_key_quick_does_not_know_is_one_line_exit_2():
    """quick.py's overrides are composed before anything runs: a typo is the config's one
    line (naming the key and the nearest), exit 2, nothing on stdout."""
    p = process(str(EXPERIMENTS / "quick.py"), "1", "0", "prey_mas=3", timeout=120)
    assert p.returncode == 2 and p.stdout == "", p
    assert one_line(p.stderr).startswith("quick: error: prey_mas: unknown key; did you mean prey_mass?"), p


def test_every_script_reads_its_command_line_with_the_shared_parser():
    """Every script under experiments/ has cli.ScriptParser's --help, --version and one-line
    refusals, itself or through studies.main. quick.py read sys.argv by hand (--help was a
    ValueError traceback) and simple_controller_throughput.py read nothing (--help ran it)."""
    for path in sorted(EXPERIMENTS.glob("*.py")):
        text = path.read_text(encoding="utf-8")
        assert _parsers(path) or "studies.main(" in text, f"{path.name}: no cli.ScriptParser"
