"""Figures (thesis Figs. 4.1, 4.2, 2.4), the animated replay and the analysis notebook,
from a small sweep recorded with record=robots."""
from __future__ import annotations

import os
import shutil
from pathlib import Path

import pandas as pd
import pytest
from PIL import Image

import swarmvec
from swarmvec import analysis, plots, replay

ROOT = Path(__file__).resolve().parent.parent
OVERRIDES = ["prey_mass=3,4.5", "recruit=on,off", "sim.max_steps=3000"]


@pytest.fixture(scope="module")
def out(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("figs") / "run"
    swarmvec.run(OVERRIDES, trials=2, seed=2, out=out, record="robots")
    return out


def test_plots_writes_the_three_figures(out, capsys):
    assert plots.main([str(out)]) == 0
    written = capsys.readouterr().out.split()
    assert [Path(p).name for p in written] == ["paths.png", "speed.png", "snapshot.png"]
    for p in written:
        with Image.open(p) as im:
            assert im.format == "PNG" and im.size[0] > 500 and im.size[1] > 300


def test_paths_figure_has_a_panel_per_grid_point(out):
    trials, traj = analysis.load(out)
    fig = plots.fig_paths(trials, traj, analysis.load_manifest(out))
    titles = [ax.get_title() for ax in fig.axes if ax.get_visible()]
    assert len(titles) == 4
    assert titles[0].startswith("(a) 3 kg, with recruitment")
    assert titles[3].startswith("(d) 4.5 kg, without recruitment")


def test_snapshot_resimulated_without_robot_records_is_the_recorded_frame(out, tmp_path):
    """A trial is determined by (config, seed): re-running it alone gives the sweep's frame."""
    manifest = analysis.load_manifest(out)
    recorded = plots.snapshot_data(out, manifest)
    bare = tmp_path / "bare"
    shutil.copytree(out, bare)
    (bare / "robots.parquet").unlink()
    again = plots.snapshot_data(bare, manifest)
    assert len(recorded) == 5 and recorded.attrs == again.attrs
    pd.testing.assert_frame_equal(recorded.drop(columns="point"), again.drop(columns="point"))


def test_replay_writes_an_animated_gif(out, capsys):
    assert replay.main([str(out), "--trial", "1", "--point", "2", "--max-frames", "20"]) == 0
    gif = Path(capsys.readouterr().out.strip())
    assert gif == out / "replay-point2-trial1.gif"
    with Image.open(gif) as im:
        assert im.format == "GIF" and 20 <= im.n_frames <= 21


def test_replay_without_robot_records_says_to_record_them(tmp_path, capsys):
    bare = tmp_path / "bare"
    swarmvec.run(["sim.max_steps=300"], trials=1, out=bare)
    assert replay.main([str(bare), "--trial", "0"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "record=robots" in err and "no robots.parquet" in err


def test_replay_of_a_trial_that_is_not_there(out, capsys):
    assert replay.main([str(out), "--trial", "7"]) == 2
    assert "--trial 7: no such trial" in capsys.readouterr().err


def test_the_notebook_runs_on_a_sweep(out, monkeypatch):
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    monkeypatch.setenv("SWARMVEC_OUT", str(out))
    monkeypatch.setenv("PYTHONPATH", str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    nb = nbformat.read(ROOT / "notebooks" / "analysis.ipynb", as_version=4)
    nbclient.NotebookClient(nb, timeout=300, kernel_name="python3",
                            resources={"metadata": {"path": str(ROOT / "notebooks")}}).execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    text = "".join(o.get("text", "") for o in outputs)
    assert str(out) in text and "with recruitment" in text
    assert sum("image/png" in o.get("data", {}) for o in outputs) >= 2
