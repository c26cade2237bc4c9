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
