"""The reading commands' usage errors (swarmvec.cli.Parser): one line on stderr naming the
argument and where to look, exit 2, as the sweep's bad input."""

from __future__ import annotations

import importlib

import pytest


@pytest.mark.parametrize(
    "module,args,words",
    [
        ("analysis", ["OUT", "--format", "jpg"], "argument --format: invalid choice: 'jpg'"),
        ("plots", ["OUT", "--point", "x"], "argument --point: invalid int value: 'x'"),
        ("merge", ["--into", "D", "OUT", "--bogus"], "unrecognized arguments: --bogus"),
        ("replay", ["OUT"], "the following arguments are required: --trial"),
        ("view", ["OUT", "--point", "many"], "argument --point: invalid int value"),
        ("plots", ["OUT", "--dpi", "30000"], "argument --dpi: 30000: must be in 20..1200"),
        ("analysis", ["OUT", "--dpi", "0"], "argument --dpi: 0: must be in 20..1200"),
    ],
)
def test_a_usage_error_is_one_line_naming_the_argument(module, args, words, capsys, tmp_path):
    mod = importlib.import_module(f"swarmvec.{module}")
    try:  # some mains return argparse's exit code, others let it through
        rc = mod.main([str(tmp_path) if a == "OUT" else a for a in args])
    except SystemExit as e:
        rc = e.code
    assert rc == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1, err
    assert words in err and f"python -m swarmvec.{module}" in err and "--help" in err


@pytest.mark.parametrize(
    "command,args",
    [
        ("sweep", ["--frobnicate"]),
        ("analysis", ["NOPE"]),
        ("analysis", ["OUT", "--format", "jpg"]),
        ("plots", ["NOPE"]),
        ("plots", ["OUT", "--point", "x"]),
        ("merge", ["--into", "D", "NOPE"]),
        ("merge", ["--into", "D", "OUT", "--bogus"]),
        ("replay", ["NOPE", "--trial", "0"]),
        ("replay", ["OUT"]),
        ("view", ["NOPE"]),
        ("view", ["OUT", "--point", "many"]),
        ("optimize", ["bogus"]),
        ("bench", ["bogus"]),
        ("bench sidebyside", ["bogus"]),
        ("bench job", ["bogus"]),
    ],
)
def test_every_commands_errors_start_alike(command, args, capsys, tmp_path):
    """argparse's usage errors and each command's own start the same way: the command's module
    (errors.error_line), not the command that runs it, which the --help hint names."""
    module, *sub = command.split()
    mod = importlib.import_module(f"swarmvec.{module}")
    paths = {"OUT": tmp_path, "NOPE": tmp_path / "NOPE", "D": tmp_path / "D"}  # D: merge's --into
    argv = [*sub, *(str(paths.get(a, a)) for a in args)]
    try:
        rc = mod.main(argv)
    except SystemExit as e:  # argparse's, or bench's SystemExit(message)
        rc = e.code
    err = capsys.readouterr().err or (rc if isinstance(rc, str) else "")
    assert err.startswith(f"swarmvec.{command}: error: "), err
    assert not (tmp_path / "D").exists()


def test_a_commands_note_line_is_said_by_errors_note_line():
    """A command's note begins as its errors do, with its name (errors.command_name): for a
    command, "swarmvec.X: note: ...", for a script, "NAME: note: ..."."""
    from swarmvec import errors

    assert (
        errors.note_line("python -m swarmvec.plots", "no trial shown")
        == "swarmvec.plots: note: no trial shown"
    )
    assert errors.note_line("python experiments/path_shape.py", "x") == "path_shape: note: x"
    assert errors.error_line("python -m swarmvec.view", "x") == "swarmvec.view: error: x"


def test_no_command_spells_its_own_name_by_hand_in_its_lines():
    """A command's lines on stderr begin with errors.command_name(PROG) (error_line,
    note_line), never a hand-written "swarmvec.X:" that a renamed PROG would leave behind
    (merge's "interrupted" line, the notes of plots, view and replay were)."""
    import ast
    import re
    from pathlib import Path

    pkg = Path(importlib.import_module("swarmvec").__file__).parent
    commands = [p.stem for p in pkg.glob("*.py") if re.search(r"^PROG = ", p.read_text(), re.M)]
    assert {"merge", "plots", "view", "replay", "sweep", "analysis"} <= set(commands)
    spelled = re.compile(rf"swarmvec\.({'|'.join(commands)}):")
    found = []
    for p in sorted(pkg.glob("*.py")):
        tree = ast.parse(p.read_text())
        prose = {id(n.value) for n in ast.walk(tree) if isinstance(n, ast.Expr)}  # docstrings
        found += [
            f"{p.name}:{node.lineno}: {node.value!r}"
            for node in ast.walk(tree)
            if isinstance(node, ast.Constant)
            and isinstance(node.value, str)
            and id(node) not in prose
            and spelled.search(node.value)
        ]
    assert not found, found


def test_a_number_in_a_line_is_written_as_typed_whatever_its_float_type():
    import numpy as np

    from swarmvec.errors import number

    cases = [
        (3.0, "3"),
        (4.5, "4.5"),
        (0.1234561, "0.1234561"),
        (np.float64(3.0), "3"),
        (np.float32(3.0), "3"),  # str() of it: "3.0"
        (np.float32(0.1), "0.1"),  # repr(float()) of it: 0.10000000149011612
        (np.float16(4.5), "4.5"),
        (np.int64(7), "7"),
        (7, "7"),
        (True, "True"),
        (float("inf"), "inf"),
    ]
    assert [number(v) for v, _ in cases] == [want for _, want in cases]
