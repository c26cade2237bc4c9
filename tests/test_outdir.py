"""What `out` (and a merge's --into) may be: never a directory inside another run's or
merge's directory (refused naming it: exit 2, or 75 while a live run holds it), never a
directory holding other people's files - hidden ones too - and a refused run touches
nothing there, not even a stranger's hidden temporary files. A dataset reads only its own
shard files."""

from __future__ import annotations

import shutil

import optim_synthetic as syn
import pandas as pd
import pytest
from runs import files, one_line

import swarmvec
from swarmvec import analysis, io, merge, outdir
from swarmvec import optimize as opt
from swarmvec import sweep as sweep_cli
from swarmvec.errors import ConfigError, OutInUse

ARGS = ["prey_mass=3", "trials=2", "sim.max_steps=300", "seed=3", "quiet=true"]


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """A finished one-process run, and a merge of it (the dataset layout of a sharded run)."""
    root = tmp_path_factory.mktemp("finished")
    swarmvec.run(["prey_mass=3", "sim.max_steps=300"], trials=2, seed=0, out=root / "base")
    merge.merge([root / "base"], root / "dataset")
    return {"base": root / "base", "dataset": root / "dataset"}


def _sweep(out) -> list[str]:
    return [sweep_cli.main([*ARGS, f"out={out}"])]


def _merge(source, into) -> list[str]:
    return [merge.main([str(source), "--into", str(into)])]


# ------------------------------------------------------------------ nesting


def test_a_run_inside_a_live_runs_directory_is_refused_busy_touching_nothing(tmp_path, capsys):
    """While a (sharded) run holds cc2, out=cc2/trials/x is refused with exit 75 naming cc2,
    before anything is made there (it used to be accepted, and cc2 could never finish)."""
    outer = tmp_path / "cc2"
    live = outdir.claim(outer)  # the live run: its lock held
    try:
        (outer / "trials").mkdir()
        before = files(outer)
        rc = sweep_cli.main([*ARGS, f"out={outer / 'trials' / 'x'}"])
        line = one_line(capsys.readouterr().err)
        assert rc == sweep_cli.EXIT_BUSY == 75
        assert line.startswith(f"swarmvec.sweep: error: out={outer / 'trials' / 'x'}: lies inside {outer}, ")
        assert "another swarmvec run (pid" in line and f"give a directory outside {outer}" in line
        assert files(outer) == before
    finally:
        live.release()


def test_a_merge_inside_a_live_runs_directory_is_refused_busy(finished, tmp_path, capsys):
    outer = tmp_path / "live"
    live = outdir.claim(outer)
    try:
        rc = merge.main([str(finished["base"]), "--into", str(outer / "merged")])
        line = one_line(capsys.readouterr().err)
        assert rc == merge.EXIT_BUSY == 75
        assert f"--into {outer / 'merged'}: lies inside {outer}, " in line
        assert "out=" not in line
        assert files(outer) == [".swarmvec.lock"]
    finally:
        live.release()


def test_a_run_that_locks_the_enclosing_directory_meanwhile_is_seen(tmp_path, monkeypatch):
    """The check is made again once out is made and locked: a run that claimed the
    enclosing directory after the first look (and so found it empty) is seen by its lock,
    and what this claim made is removed."""
    outer = tmp_path / "outer"
    outer.mkdir()
    real, seen = outdir._make_parents, {}

    def meanwhile(d, created):
        if not seen:
            seen["outer"] = None
            seen["outer"] = outdir.claim(outer)  # after this claim's first look
        return real(d, created)

    monkeypatch.setattr(outdir, "_make_parents", meanwhile)
    try:
        with pytest.raises(OutInUse, match=f"lies inside {outer}, which another swarmvec run"):
            outdir.claim(outer / "trials" / "x")
        assert files(outer) == [".swarmvec.lock"]
    finally:
        seen["outer"].release()


@pytest.mark.parametrize("command", [_sweep, _merge], ids=["sweep out=", "merge --into"])
@pytest.mark.parametrize(
    "container,sub",
    [("base", "sub"), ("dataset", "trials/extra"), ("dataset", "merged")],
    ids=["inside a one-process run", "inside a dataset's table", "inside a merge"],
)
def test_out_inside_a_finished_run_is_refused_naming_it_and_the_run_still_reads(
    finished, capsys, command, container, sub
):
    d = finished[container]
    before, tables = files(d), analysis.load(d)
    out = d / sub
    rc = command(finished["base"], out)[0] if command is _merge else command(out)[0]
    line = one_line(capsys.readouterr().err)
    assert rc == 2
    who = f"--into {out}" if command is _merge else f"out={out}"
    kind = "a finished merge" if container == "dataset" else "a finished run"
    assert f"{who}: lies inside {d}, which holds {kind} of swarmvec" in line
    assert files(d) == before
    for x, y in zip(analysis.load(d), tables):
        pd.testing.assert_frame_equal(x, y, check_exact=True)


def test_out_inside_an_interrupted_run_is_refused(tmp_path, capsys):
    d = tmp_path / "pr"
    (d / "deep").mkdir(parents=True)
    io.write_json({"format": io.FORMAT, "run_id": "x", "layout": "parts"}, d / io.RUN_STATE)
    before = files(d)
    assert sweep_cli.main([*ARGS, f"out={d / 'deep' / 'er'}"]) == 2
    line = one_line(capsys.readouterr().err)
    assert f"lies inside {d}, which holds an interrupted run of swarmvec" in line
    assert files(d) == before


def test_another_tools_manifest_above_out_is_no_run(tmp_path):
    """A manifest.json of something else (a web extension's) above out does not count."""
    (tmp_path / "manifest.json").write_text('{"manifest_version": 3}')
    (tmp_path / "trials").mkdir()
    t = outdir.claim(tmp_path / "results" / "a")
    t.discard()
    assert files(tmp_path) == ["manifest.json", "trials"]


def test_a_dataset_reads_only_its_shard_files(finished, tmp_path):
    """A run written inside a dataset's table directory (as one could be, before it was
    refused) is no part of the dataset: the dataset reads as before."""
    d = tmp_path / "dataset"
    shutil.copytree(finished["dataset"], d)
    want = analysis.load(d)
    shutil.copytree(finished["base"], d / "trials" / "x")
    for x, y in zip(analysis.load(d), want):
        pd.testing.assert_frame_equal(x, y, check_exact=True)


# ------------------------------------------------------------------ other people's files


def test_a_refused_out_keeps_a_strangers_hidden_temp_file(tmp_path, capsys):
    d = tmp_path / "foreign"
    d.mkdir()
    (d / "notes.txt").write_text("keep")
    (d / ".draft.tmp-1").write_text("precious")
    assert sweep_cli.main([*ARGS, f"out={d}"]) == 2
    assert "holds other files" in one_line(capsys.readouterr().err)
    assert files(d) == [".draft.tmp-1", "notes.txt"]
    assert (d / ".draft.tmp-1").read_text() == "precious"


def test_only_swarmvecs_own_temp_files_are_ignored_and_removed(tmp_path, capsys):
    """A directory holding nothing but a temp file a killed run of ours left is ours: the
    run goes in and removes it. A stranger's file of a like name makes it not ours."""
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / ".run.json.tmp-4242").write_text("half")
    assert sweep_cli.main([*ARGS, f"out={mine}"]) == 0
    assert not [n for n in files(mine) if ".tmp-" in n]
    theirs = tmp_path / "theirs"
    theirs.mkdir()
    (theirs / ".run.json.tmp-4242").write_text("half")
    (theirs / ".notes.tmp-1").write_text("theirs")
    assert sweep_cli.main([*ARGS, f"out={theirs}"]) == 2
    assert "holds other files" in one_line(capsys.readouterr().err)
    assert files(theirs) == [".notes.tmp-1", ".run.json.tmp-4242"]


@pytest.mark.parametrize("hidden", [".env", ".git"])
def test_hidden_files_are_other_files(tmp_path, capsys, hidden):
    d = tmp_path / "hid"
    d.mkdir()
    if hidden == ".git":
        (d / ".git").mkdir()
    else:
        (d / ".env").write_text("secret")
    before = files(d)
    assert sweep_cli.main([*ARGS, f"out={d}"]) == 2
    assert f"out={d}: exists and holds other files" in one_line(capsys.readouterr().err)
    assert files(d) == before


@pytest.mark.parametrize("placeholder", [".gitkeep", ".keep"])
def test_a_directory_kept_in_git_by_a_placeholder_is_empty(tmp_path, placeholder):
    d = tmp_path / "results"
    d.mkdir()
    (d / placeholder).write_text("")
    t = outdir.claim(d)
    try:
        assert t.state == "new"
    finally:
        t.release()
    assert (d / placeholder).exists()


def test_a_hydra_job_directory_with_its_records_is_accepted(tmp_path):
    """What a Hydra job finds in the directory Hydra made for it: its records and log,
    which the job allows by name."""
    d = tmp_path / "0"
    (d / ".hydra").mkdir(parents=True)
    (d / "sweep.log").write_text("")
    t = outdir.claim(d, allow=("sweep.log", ".hydra"))
    t.discard()
    assert files(d) == [".hydra", "sweep.log"]
    with pytest.raises(ConfigError, match="holds other files"):
        outdir.claim(d, allow=("sweep.log",))


def test_the_optimisers_files_are_among_swarmvecs_own():
    from swarmvec import optimize as opt

    names = (opt.STATE, opt.GENERATIONS, opt.BEST, opt.FIGURE, opt.VALIDATION, opt.VALIDATION_TEXT)
    assert set(names + (opt.VALIDATION_TRIALS,)) <= set(outdir._OWN_FILES)


# ------------------------------------------------------------------ optimisations


@pytest.fixture
def synthetic(monkeypatch):
    """The optimiser's engine replaced by the synthetic objective (tests/optim_synthetic.py)."""
    monkeypatch.setattr(opt, "engine_runner", syn.runner)


def _optimisation(out, generations=2, **kw):
    """A small optimisation of the synthetic objective into out."""
    settings = dict(search=syn.SEARCH, popsize=4, trials=2, seed=3, validation_trials=2, quiet=True)
    return opt.optimize(
        ["prey_mass=3"], out=out, generations=generations, runner=syn.runner, **settings, **kw
    )


def _optimize(out) -> list[str]:
    """python -m swarmvec.optimize ... out=OUT (with the fixture `synthetic`)."""
    given = ["prey_mass=3", f"search={syn.SEARCH}", "popsize=4", "trials=2", "generations=1"]
    return [opt.main([*given, "validation_trials=2", "quiet=true", f"out={out}"])]


@pytest.mark.parametrize(
    "command", [_optimize, _sweep, _merge], ids=["optimize out=", "sweep out=", "merge --into"]
)
@pytest.mark.parametrize("container", ["optimisation", "run"])
def test_out_inside_an_optimisation_or_a_run_is_refused_naming_it(
    finished, synthetic, tmp_path, capsys, command, container
):
    """No optimisation, run or merge goes inside an optimisation's directory, nor an
    optimisation inside a run's: one line naming the directory it lies inside, exit 2, the
    directory as it was. An optimisation's directory (optimize.json) did not count: an
    optimisation, a sweep or a merge was written inside it and mixed with its results."""
    if container == "optimisation":
        d = tmp_path / "opt"
        _optimisation(d)
        kind = "a finished optimisation"
    else:
        d, kind = finished["base"], "a finished run"
    before = {p: p.read_bytes() for p in d.rglob("*") if p.is_file()}
    out = d / "sub"
    capsys.readouterr()
    rc = command(finished["base"], out)[0] if command is _merge else command(out)[0]
    line = one_line(capsys.readouterr().err)
    assert rc == 2, line
    who = f"--into {out}" if command is _merge else f"out={out}"
    assert f"{who}: lies inside {d}, which holds {kind} of swarmvec" in line, line
    assert {p: p.read_bytes() for p in d.rglob("*") if p.is_file()} == before


def test_an_optimisation_left_inside_another_is_not_resumed_there(tmp_path):
    """An unfinished optimisation that lies inside another's directory (made there before
    this was refused, or moved there) is not resumed in it: refused as a new one would be."""
    inner, outer = tmp_path / "inner", tmp_path / "outer"

    def stop(g):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        _optimisation(inner, generations=3, on_generation=stop)
    _optimisation(outer)
    shutil.move(inner, outer / "inner")
    before = files(outer / "inner")
    with pytest.raises(ConfigError, match=f"lies inside {outer}, which holds a finished optimisation"):
        _optimisation(outer / "inner", generations=3)
    assert files(outer / "inner") == before


def test_an_optimisation_inside_a_live_runs_directory_is_one_line_exit_75(synthetic, tmp_path, capsys):
    """As the sweep's: busy, exit 75, one line naming the holder (it was a traceback)."""
    live = outdir.claim(tmp_path / "live")
    try:
        assert _optimize(tmp_path / "live" / "sub") == [75]
        line = one_line(capsys.readouterr().err)
        assert line.startswith(f"swarmvec.optimize: error: out={tmp_path / 'live' / 'sub'}: lies inside ")
        assert "another swarmvec run (pid" in line
        assert files(tmp_path / "live") == [".swarmvec.lock"]
    finally:
        live.release()


@pytest.mark.parametrize("command", [_optimize, _sweep], ids=["optimize out=", "sweep out="])
def test_an_out_that_holds_a_runs_directory_is_refused_naming_it(
    finished, synthetic, tmp_path, capsys, command
):
    """The reverse: out=DIR where DIR/x is a run's directory is refused as a directory that
    holds other files (a run takes only a new or empty directory, or its own to resume),
    and the line names the run it holds."""
    d = tmp_path / "around"
    shutil.copytree(finished["base"], d / "x")
    before = files(d)
    assert command(d) == [2]
    line = one_line(capsys.readouterr().err)
    assert f"out={d}: exists and holds other files (x/ holds a finished run of swarmvec)" in line, line
    assert files(d) == before
