"""`--version`: every command prints the same two lines (swarmvec, its git commit and engine
source; Python and the libraries), exit 0, without the engine's libraries (about.py)."""

from __future__ import annotations

import subprocess
import sys
from importlib import metadata

import pytest
import runs

import swarmvec
from swarmvec import about, fingerprint


def _git(root, *args):
    return subprocess.run(["git", "-C", str(root), *args], capture_output=True, text=True, check=True).stdout


def test_the_text_names_this_checkouts_commit_the_engine_source_and_the_libraries():
    first, second = about.text().splitlines()
    head = _git(runs.ROOT, "rev-parse", "HEAD").strip()
    assert first.startswith(f"swarmvec {swarmvec.__version__} (git {head[:10]}")
    assert first.endswith(f"; engine source {fingerprint.engine_source_hash()})")
    import numba
    import numpy
    import pandas
    import pyarrow

    for name, module in (("numpy", numpy), ("numba", numba), ("pandas", pandas), ("pyarrow", pyarrow)):
        assert f"{name} {module.__version__}" in second  # the installed metadata is the module's
    assert f"hydra-core {metadata.version('hydra-core')}" in second
    assert second.startswith(f"python {sys.version.split()[0]}, ")


def test_a_checkout_with_changes_says_so_and_a_tree_without_git_says_that(tmp_path):
    repo = tmp_path / "repo"
    repo.mkdir()
    _git(repo, "init", "-q")
    (repo / "a.py").write_text("x = 1\n")
    _git(repo, "add", "a.py")
    _git(repo, "-c", "user.name=t", "-c", "user.email=t@t", "commit", "-q", "-m", "a")
    sha = _git(repo, "rev-parse", "HEAD").strip()
    assert about.git_commit(repo) == {"commit": sha, "dirty": False}
    (repo / "b.py").write_text("untracked\n")  # not part of the tree
    assert about.git_commit(repo) == {"commit": sha, "dirty": False}
    (repo / "a.py").write_text("x = 2\n")
    assert about.git_commit(repo) == {"commit": sha, "dirty": True}
    assert about.git_commit(tmp_path / "nowhere") is None


# every command, as a user types it; each prints about.text() and nothing else
COMMANDS = {
    "sweep": ["swarmvec.sweep", "--version"],
    "sweep -m": ["swarmvec.sweep", "-m", "--version"],
    "sweep among settings": ["swarmvec.sweep", "trials=3", "--version"],
    "analysis": ["swarmvec.analysis", "--version"],
    "merge": ["swarmvec.merge", "--version"],
    "plots": ["swarmvec.plots", "--version"],
    "replay": ["swarmvec.replay", "--version"],
    "view": ["swarmvec.view", "--version"],
    "bench": ["swarmvec.bench", "--version"],
    "bench job": ["swarmvec.bench", "job", "--version"],
    "optimize": ["swarmvec.optimize", "--version"],
    "warm": ["swarmvec.warm", "--version"],
}


@pytest.mark.parametrize("case", list(COMMANDS))
def test_every_command_prints_the_version_and_exits_0(case, capsys, monkeypatch):
    import importlib

    module, *argv = COMMANDS[case]
    monkeypatch.setattr(sys, "argv", [module])
    main = importlib.import_module(module).main
    try:
        rc = main(argv)
    except SystemExit as e:  # argparse's exit, where a command lets it through
        rc = e.code
    out, err = capsys.readouterr()
    assert (rc, err) == (0, "")
    assert out == about.text() + "\n"


def test_a_scripts_version_is_the_same():
    p = runs.process("experiments/fidelity.py", "--version")
    assert (p.returncode, p.stderr) == (0, "")
    assert p.stdout == about.text() + "\n"


def test_the_sweeps_version_imports_none_of_the_engines_libraries():
    names = ("numba", "pandas", "pyarrow", "hydra", "swarmvec.engine")
    p = runs.python(runs.imported_at_exit("swarmvec.sweep", names), "--version")
    assert p.returncode == 0, p.stderr
    assert p.stdout.startswith(f"swarmvec {swarmvec.__version__} (")
    assert p.stderr.strip() == "imported: []"


def test_python_m_swarmvec_lists_every_command_there_is(capsys):
    """The index names each module that runs as python -m swarmvec.NAME, and no other."""
    from swarmvec import __main__ as index

    runnable = {
        p.stem
        for p in (runs.ROOT / "swarmvec").glob("*.py")
        if p.stem != "__main__" and '\nif __name__ == "__main__":' in p.read_text()
    }
    assert set(index.COMMANDS) == runnable
    for argv in ([], ["-h"], ["--help"]):
        assert index.main(argv) == 0
        out = capsys.readouterr().out
        assert out == index.help_text() + "\n"
        assert all(f"\n  {name} " in out for name in runnable)
    assert index.main(["--version"]) == 0
    assert capsys.readouterr().out == about.text() + "\n"


def test_an_unknown_command_is_one_line_with_the_nearest(capsys):
    from swarmvec import __main__ as index

    assert index.main(["swep", "trials=3"]) == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert err.startswith("swarmvec: error: 'swep': unknown command; did you mean sweep? commands: sweep, ")
    assert err.count("\n") == 1
    # an option before any command is not a command ('--bogus': unknown command)
    assert index.main(["--bogus"]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err == (
        "swarmvec: error: --bogus: unknown option; options are -h/--help, --version; "
        "or a command first: python -m swarmvec COMMAND --bogus\n"
    )


@pytest.mark.parametrize(
    "argv", [["sweep", "trials=0"], ["analysis", "/nonexistent-results"], ["bench", "trials=x"]]
)
def test_python_m_swarmvec_command_is_python_m_swarmvec_dot_command(argv, tmp_path):
    """The same exit code, output and one-line error, and nothing written in the directory."""

    def run(*cmd):
        work = tmp_path / str(len(list(tmp_path.iterdir())))
        work.mkdir()
        p = runs.process("-m", *cmd, cwd=work)
        assert list(work.iterdir()) == []
        return p.returncode, p.stdout, p.stderr

    via_index = run("swarmvec", *argv)
    direct = run(f"swarmvec.{argv[0]}", *argv[1:])
    assert via_index == direct
    assert via_index[0] == 2 and runs.one_line(via_index[2]).startswith(f"swarmvec.{argv[0]}: error: ")


TINY = ["trials=1", "sim.max_steps=10", "quiet=true"]


def test_python_m_swarmvec_sweep_runs_the_sweep(tmp_path):
    out = tmp_path / "run"
    p = runs.process("-m", "swarmvec", "sweep", *TINY, f"out={out}")
    assert p.returncode == 0, p.stderr
    assert (out / "trials.parquet").is_file() and (out / "manifest.json").is_file()
    assert "python -m swarmvec.sweep " in (out / "config.yaml").read_text()  # its re-run line


@pytest.mark.parametrize("command", ["swarmvec", "swarmvec.sweep", "swarmvec.bench", "swarmvec.analysis"])
def test_the_version_into_a_closed_pipe_is_quiet(command, tmp_path):
    """`--version | grep -q swarmvec` (make check-install's): the reader has gone before the
    lines are written. It was a BrokenPipeError traceback on stderr; now nothing, exit 141
    (or 0 when the lines were out before the reader went)."""
    import subprocess
    import sys

    cmd = f"{sys.executable} -m {command} --version 2>{tmp_path}/err | head -c 0; echo ${{PIPESTATUS[0]}}"
    p = subprocess.run(["bash", "-c", cmd], env=runs.env(), cwd=runs.ROOT, capture_output=True, text=True)
    assert (tmp_path / "err").read_text() == ""
    assert p.stdout.strip() in ("0", "141"), p.stdout
