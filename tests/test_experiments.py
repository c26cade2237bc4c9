"""The experiment scripts' command lines (experiments/*.py), read without running them; quick.py,
which has no argument parser, run once, tiny."""

from __future__ import annotations

import ast
import os
import textwrap
from pathlib import Path

import pytest

EXPERIMENTS = Path(__file__).resolve().parents[1] / "experiments"


def _parsers(path: Path) -> list[ast.Call]:
    calls = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Call):
            f = node.func
            if (isinstance(f, ast.Attribute) and f.attr == "ArgumentParser") or (
                isinstance(f, ast.Name) and f.id == "ArgumentParser"
            ):
                calls.append(node)
    return calls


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
    """experiments/quick.py (no argparse: TRIALS SEED [override ...]) runs a tiny grid to its
    end. It named the occupied states from fsm.STATE_NAMES / fsm.N_STATES, which the engine
    lost when strategies became data (an AttributeError after the batch had run); it takes
    them from each point's own strategy now."""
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
