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
