"""Figures (thesis Figs. 4.1, 4.2, 2.4), the video replay and the analysis notebook, from a
small sweep recorded with record=robots: what each draws (read back from the matplotlib
artists or from the pixels), formats and resolutions, legends, and errors."""

from __future__ import annotations

import json
import math
import os
import re
import shutil
from pathlib import Path

import matplotlib
import numpy as np
import pandas as pd
import pytest
import runs
from matplotlib.colors import to_rgba
from matplotlib.patches import Circle
from PIL import Image

import swarmvec
from swarmvec import analysis, plots, replay, style

ROOT = Path(__file__).resolve().parent.parent
OVERRIDES = ["prey_mass=3,4.5", "recruit=on,off", "sim.max_steps=3000"]
REACHED = [*OVERRIDES[:2], "sim.max_steps=6000", "prey.x_m=3.0", "prey.y_m=2.5", "sim.time_limit_s_per_kg=15"]


@pytest.fixture(scope="module")
def out(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("figs") / "run"
    swarmvec.run(OVERRIDES, trials=2, seed=2, out=out, record="robots")
    return out


@pytest.fixture(scope="module")
def loaded(out):
    trials, traj = analysis.load(out)
    return trials, traj, analysis.load_manifest(out)


def legend_texts(fig) -> list[str]:
    return [t.get_text() for leg in fig.legends for t in leg.get_texts()]


def test_plots_writes_the_three_figures_in_each_format_and_resolution(out, tmp_path, capsys):
    assert plots.main([str(out)]) == 0
    written = capsys.readouterr().out.split()
    assert [Path(p).name for p in written] == ["paths.png", "speed.png", "snapshot.png"]
    sizes = {}
    for p in written:
        with Image.open(p) as im:
            assert im.format == "PNG"
            sizes[Path(p).stem] = im.size
    assert plots.main([str(out), "--dpi", "100", "--dest", str(tmp_path / "lo")]) == 0
    for name, (w, h) in sizes.items():  # default 200 dpi: twice the pixels of 100
        with Image.open(tmp_path / "lo" / f"{name}.png") as im:
            assert abs(w - 2 * im.size[0]) <= 2 and abs(h - 2 * im.size[1]) <= 2
    assert plots.main([str(out), "--format", "pdf", "--dest", str(tmp_path / "pdf")]) == 0
    assert plots.main([str(out), "--format", "svg", "--dest", str(tmp_path / "svg")]) == 0
    for name in sizes:
        assert (tmp_path / "pdf" / f"{name}.pdf").read_bytes()[:5] == b"%PDF-"
        assert b"<svg" in (tmp_path / "svg" / f"{name}.svg").read_bytes()[:1000]
    capsys.readouterr()
    assert plots.main([str(out), "--dpi", "0"]) == 2


def _panels(fig):
    return [ax for ax in fig.axes if ax.get_visible() and ax.get_title()]


@pytest.fixture(scope="module")
def reached(tmp_path_factory) -> tuple:
    """The prey 2.1 m from the nest for 60 s: at 3 kg trial 0 is transported, without
    recruitment within the 45 s limit and with it later (the sweep of `out` transports none)."""
    out = tmp_path_factory.mktemp("reached") / "run"
    swarmvec.run(REACHED, trials=2, seed=2, out=out)
    trials, traj = analysis.load(out)
    return trials, traj, analysis.load_manifest(out)


def test_paths_panels_share_axes_and_colour_means_transport_time(reached):
    trials, traj, manifest = reached
    assert trials["transported"].any() and not trials["transported"].all()
    fig = plots.fig_paths(trials, traj, manifest)
    axes = _panels(fig)
    assert [ax.get_title().split("\n")[0] for ax in axes] == [
        "(a) 3 kg, with recruitment",
        "(b) 3 kg, without recruitment",
        "(c) 4.5 kg, with recruitment",
        "(d) 4.5 kg, without recruitment",
    ]
    assert all(axes[0].get_shared_x_axes().joined(axes[0], ax) for ax in axes)
    assert all(axes[0].get_shared_y_axes().joined(axes[0], ax) for ax in axes)
    cbar = [ax for ax in fig.axes if ax.get_ylabel() == "transport time (s)"]
    assert len(cbar) == 1
    texts = legend_texts(fig)
    assert any(t.startswith("transported within the time limit") for t in texts)
    assert "not transported" in texts and "nest" in texts and "prey start" in texts
    assert "success ring (prey centre within 0.8 m)" in texts
    # every drawn path is a trial's, in the colour of its transport time (grey dotted: never)
    times = trials.loc[trials["transported"], "transport_time_s"]
    norm = plots.Normalize(times.min(), times.max()) if len(times) else None
    for k, ax in enumerate(axes):
        tr = trials[trials["point"] == k]
        paths = [ln for ln in ax.get_lines()]
        assert len(paths) == len(tr)
        for ln, t in zip(paths, tr.itertuples()):
            p = traj[(traj["point"] == k) & (traj["trial"] == t.trial)]
            np.testing.assert_array_equal(ln.get_xdata(), p["prey_x"])
            if t.transported:
                want = plots.ScalarMappable(norm=norm, cmap=plots.TIME_CMAP).to_rgba(t.transport_time_s)
                assert ln.get_color() == pytest.approx(want)
                assert ln.get_linestyle() == ("-" if t.success else "--")
            else:
                assert ln.get_linestyle() == ":"


def test_every_arena_draws_the_nest_and_its_success_ring(loaded):
    trials, traj, manifest = loaded
    cfg = manifest["points"][0]["config"]
    for fig in (
        plots.fig_paths(trials, traj, manifest),
        plots.fig_snapshot(cfg, plots.snapshot_data(Path(manifest["out"]), manifest)),
    ):
        for ax in _panels(fig):
            rings = [
                p
                for p in ax.patches
                if isinstance(p, Circle) and p.get_linestyle() == "--" and p.center == (1.2, 1.2)
            ]
            assert [r.radius for r in rings] == [cfg["sim"]["success_dist_m"]]
            assert any(
                isinstance(p, Circle) and p.center == (1.2, 1.2) and p.radius == 0.2 and p.get_fill()
                for p in ax.patches
            )


def test_speed_panels_share_axes_and_mark_the_arrival(loaded):
    trials, traj, _ = loaded
    fig = plots.fig_speed(trials, traj)
    axes = [ax for ax in _panels(fig) if ax.get_ylabel() == "prey speed (m/s)" or ax.get_lines()]
    axes = [ax for ax in axes if ax.get_title()]
    assert len(axes) == 4
    assert all(axes[0].get_shared_x_axes().joined(axes[0], ax) for ax in axes)
    assert all(axes[0].get_shared_y_axes().joined(axes[0], ax) for ax in axes)
    assert not trials["transported"].any()  # no arrival drawn: none in the legend (it listed one)
    assert legend_texts(fig) == ["prey speed (left axis)", "robots pushing (right axis)"]
    for g, ax in enumerate(axes):
        k = plots.sample_trial(trials, g)
        row = trials[(trials["point"] == g) & (trials["trial"] == k)].iloc[0]
        arrivals = [ln for ln in ax.get_lines() if ln.get_linestyle() == "--"]
        if row["transported"]:
            assert arrivals[0].get_xdata()[0] == pytest.approx(row["transport_time_s"])
        else:
            assert not arrivals


REACHES = "prey reaches the nest"
REACHES_LATE = "prey reaches the nest after the time limit"
TIME_LIMIT = "time limit (sim.time_limit_s_per_kg x prey mass)"


def test_speed_marks_a_transport_in_time_and_one_after_the_time_limit_apart(reached, tmp_path):
    """The speed figure drew a trial transported after its time limit (no success) with the
    same dashed "prey reaches the nest" line as one in time; it is dotted, with the time limit
    drawn and both in the legend. The marks stand at the trial's transport time and limit."""
    trials, traj, _ = reached
    fig = plots.fig_speed(trials, traj)
    axes = [ax for ax in _panels(fig) if ax.get_ylabel() == "prey speed (m/s)" or ax.get_lines()]
    assert len(axes) == 4
    kinds = []
    for g, ax in enumerate(axes):
        k = plots.sample_trial(trials, g)
        row = trials[(trials["point"] == g) & (trials["trial"] == k)].iloc[0]
        assert ax.get_title().endswith(f"trial {k}")
        marks = {ln.get_label(): ln for ln in ax.get_lines() if ln.get_linestyle() in ("--", ":", "-.")}
        p = traj[(traj["point"] == g) & (traj["trial"] == k)]
        if row["success"]:
            kinds.append("in time")
            assert list(marks) == [REACHES] and marks[REACHES].get_linestyle() == "--"
        elif row["transported"]:
            kinds.append("late")
            late = marks[REACHES_LATE]
            assert late.get_linestyle() == ":" and REACHES not in marks
            assert late.get_xdata()[0] == pytest.approx(row["transport_time_s"])
            assert row["time_limit_s"] < row["transport_time_s"] <= p["t_s"].max() + 0.1
        else:
            kinds.append("never")
            assert REACHES not in marks and REACHES_LATE not in marks
        reach = marks.get(REACHES) or marks.get(REACHES_LATE)
        if reach is not None:  # at the trial's transport time, the end of its samples
            assert reach.get_xdata()[0] == pytest.approx(row["transport_time_s"])
            assert row["transport_time_s"] - p["t_s"].max() < 0.1
        if row["time_limit_s"] <= p["t_s"].max():
            assert marks[TIME_LIMIT].get_xdata()[0] == pytest.approx(row["time_limit_s"])
        else:
            assert TIME_LIMIT not in marks
    assert set(kinds) == {"in time", "late", "never"}  # the fixture shows each kind
    assert legend_texts(fig) == [
        "prey speed (left axis)",
        "robots pushing (right axis)",
        REACHES,
        REACHES_LATE,
        TIME_LIMIT,
    ]
    fig.savefig(tmp_path / "speed.png")
    assert_legends_inside(fig)


def test_the_speed_legend_lists_an_arrival_only_where_a_panel_draws_one(reached):
    """The legend listed "prey reaches the nest" whatever the panels drew: also where no sample
    trial reached the nest in time (only after the time limit, or never). It lists only the
    marks drawn: point 0's trial 0 arrives late (50.8 s of a 45 s limit), points 2 and 3 never."""
    trials, traj, _ = reached
    for points, want in (
        ([0], [REACHES_LATE, TIME_LIMIT]),
        ([2, 3], []),
        ([0, 1], [REACHES, REACHES_LATE, TIME_LIMIT]),
    ):
        t, p = trials[trials["point"].isin(points)], traj[traj["point"].isin(points)]
        fig = plots.fig_speed(t, p)
        drawn = {ln.get_label() for ax in _panels(fig) for ln in ax.get_lines()}
        assert drawn & {REACHES, REACHES_LATE, TIME_LIMIT} == set(want)
        assert legend_texts(fig) == ["prey speed (left axis)", "robots pushing (right axis)", *want]


def test_a_trial_with_no_trajectory_sample_is_said_in_its_paths_panel(reached, tmp_path):
    """fig_paths passed over a trial with no trajectory sample without a word: its panel read
    as one trial fewer. The panel's title now counts it as not drawn; other panels say nothing.
    Its "k/n shown transported in time" counted the trials not drawn too ("1/2" over one path):
    it is of the paths drawn, and where none is, the title says only what is not drawn."""
    trials, traj, manifest = reached
    assert trials.loc[(trials["point"] == 1), "success"].tolist() == [True, False]  # REACHED's
    gone = (traj["point"] == 1) & (traj["trial"] == 0)
    fig = plots.fig_paths(trials, traj[~gone], manifest)
    heads = [ax.get_title() for ax in _panels(fig)]
    note = "1 trial with no trajectory samples not drawn"
    assert [t.endswith("\n" + note) for t in heads] == [False, True, False, False], heads
    assert len(_panels(fig)[1].get_lines()) == (trials["point"] == 1).sum() - 1
    # the one path drawn is trial 1's, not transported in time (trial 0's, not drawn, was)
    assert heads[1] == f"(b) 3 kg, without recruitment\n0/1 shown transported in time\n{note}"
    gone |= (traj["point"] == 1) & (traj["trial"] == 1)
    both = _panels(plots.fig_paths(trials, traj[~gone], manifest))[1]
    assert both.get_title() == "(b) 3 kg, without recruitment\n2 trials with no trajectory samples not drawn"
    assert not both.get_lines()
    fig.savefig(tmp_path / "paths.png")
    assert_legends_inside(fig)


@pytest.fixture(scope="module")
def one_sample(tmp_path_factory) -> Path:
    """A run of one step, one grid point and one trial: one trajectory sample."""
    out = tmp_path_factory.mktemp("one") / "run"
    swarmvec.run(["sim.max_steps=1"], trials=1, seed=0, out=out)
    return out


def test_a_speed_panel_of_a_trial_with_one_sample_says_so(one_sample, loaded, tmp_path, capsys):
    """A run of one step records one sample a trial: its speed panel had no line and no
    pushers, blank axes with nothing said; it now says so, with the sample as a dot."""
    out = one_sample
    trials, traj = analysis.load(out)
    assert len(traj) == 1
    (ax,) = _panels(plots.fig_speed(trials, traj))
    assert [t.get_text() for t in ax.texts] == [
        "one sample (t = 0 s; the trial ran 1 step):\nno speed over time to draw"
    ]
    (dot,) = [ln for ln in ax.get_lines() if ln.get_marker() == "o"]
    assert list(dot.get_xdata()) == [0.0]
    (ax,) = _panels(plots.fig_speed(trials, traj.iloc[:0]))
    assert [t.get_text() for t in ax.texts] == [
        "no sample recorded (the trial ran 1 step):\nno speed over time to draw"
    ]
    assert plots.main([str(out), "--dest", str(tmp_path / "figs")]) == 0  # the three figures still
    written = [Path(p).name for p in capsys.readouterr().out.split()]
    assert written == ["paths.png", "speed.png", "snapshot.png"]
    many, many_traj, _ = loaded  # trials of many samples: no note
    assert not [t for ax in _panels(plots.fig_speed(many, many_traj)) for t in ax.texts]


def test_a_path_of_one_sample_is_drawn_as_a_dot(one_sample, loaded):
    """A trial of one trajectory sample (a run of one step) was a one-point line, which draws
    nothing: its panel showed no trial at all. Its sample is now a dot, named in the legend."""
    trials, traj = analysis.load(one_sample)
    fig = plots.fig_paths(trials, traj, analysis.load_manifest(one_sample))
    (ax,) = _panels(fig)
    (dot,) = ax.get_lines()
    assert dot.get_marker() == "o" and dot.get_markersize() >= 3 and dot.get_linestyle() == "None"
    assert (list(dot.get_xdata()), list(dot.get_ydata())) == (list(traj["prey_x"]), list(traj["prey_y"]))
    assert "a trial of one sample: its position" in legend_texts(fig)
    fig.canvas.draw()  # the pixel there is the dot's grey, not the floor's
    x, y = ax.transData.transform((traj["prey_x"].iloc[0], traj["prey_y"].iloc[0]))
    rgba = np.asarray(fig.canvas.buffer_rgba())
    pixel = rgba[round(rgba.shape[0] - y), round(x), :3] / 255
    assert pixel == pytest.approx(to_rgba("0.45")[:3], abs=0.05), pixel
    many, many_traj, manifest = loaded  # paths of many samples: lines, no dot
    fig = plots.fig_paths(many, many_traj, manifest)
    assert not [ln for ax in _panels(fig) for ln in ax.get_lines() if ln.get_marker() == "o"]
    assert "a trial of one sample: its position" not in legend_texts(fig)


NO_TIME = "no trial shown reached the nest:\nno transport time to colour a path by"


def test_paths_where_no_trial_reached_the_nest_have_no_time_scale_and_say_why(one_sample, reached):
    """No trial of the one-step run was transported: the figure still drew a colour bar of
    "transport time (s)" from 0 to 1 s, and legend entries of transported paths it never drew.
    The bar's place now says no trial reached the nest, with no scale, and those entries are gone."""
    trials, traj = analysis.load(one_sample)
    assert not trials["transported"].any()
    fig = plots.fig_paths(trials, traj, analysis.load_manifest(one_sample))
    assert not [ax for ax in fig.axes if ax.get_ylabel() == "transport time (s)"]
    (bar,) = [ax for ax in fig.axes if ax.get_ylabel() == NO_TIME]
    assert not bar.get_yticks().size
    assert legend_texts(fig) == [
        "not transported",
        "a trial of one sample: its position",
        "nest",
        "success ring (prey centre within 0.8 m)",
        "prey start",
    ]
    fig.canvas.draw()  # nothing but the figure's white where the bar was, its label inside the figure
    box = bar.get_window_extent()
    rgba = np.asarray(fig.canvas.buffer_rgba())
    h = rgba.shape[0]
    cells = rgba[round(h - box.y1) + 1 : round(h - box.y0) - 1, round(box.x0) + 1 : round(box.x1) - 1, :3]
    assert cells.size and (cells == 255).all()
    label = bar.yaxis.label.get_window_extent()
    assert fig.bbox.x0 <= label.x0 and label.x1 <= fig.bbox.x1 and label.y0 >= fig.bbox.y0
    # trials that were (points 0 and 1; 2 and 3 none): the scale, as before
    many, many_traj, manifest = reached
    fig = plots.fig_paths(many, many_traj, manifest)
    assert [ax.get_ylabel() for ax in fig.axes if ax.get_ylabel() in ("transport time (s)", NO_TIME)] == [
        "transport time (s)"
    ]


def _time_bar(fig):
    """The paths figure's colour bar of transport time (its axes), or None."""
    bars = [ax for ax in fig.axes if ax.get_ylabel() == "transport time (s)"]
    assert len(bars) <= 1
    return bars[0] if bars else None


def test_a_single_transport_time_is_coloured_where_the_bar_puts_it(reached):
    """One transported trial: its scale was vmin = vmax, where Normalize gives every time
    vmin's colour (the darkest) while the colour bar, widened around the time, puts it at
    its middle: a 50.8 s path in the bar's 46 s colour. The scale is now around the one time,
    which is its middle, and the path is in the bar's colour there."""
    trials, traj, manifest = reached
    one = trials["point"] == 0
    assert trials.loc[one, "transported"].sum() == 1  # REACHED's: 50.8 s, after the limit
    t = float(trials.loc[one & trials["transported"], "transport_time_s"].iloc[0])
    fig = plots.fig_paths(trials[one], traj[traj["point"] == 0], manifest)
    lo, hi = _time_bar(fig).get_ylim()
    assert lo < t < hi and (lo + hi) / 2 == pytest.approx(t)
    (ax,) = _panels(fig)
    (path,) = [ln for ln in ax.get_lines() if ln.get_linestyle() == "--"]
    assert path.get_color() == pytest.approx(matplotlib.colormaps[plots.TIME_CMAP](0.5))


def test_the_time_scale_of_the_paths_is_of_the_trials_drawn(reached, tmp_path):
    """A trial with no trajectory sample is not drawn (its panel's title counts it apart),
    but its transport time still set the colour bar's range (35-51 s over one path of
    50.8 s), and where it was the only one transported, the figure showed a scale and the
    legend's transported lines for no path coloured by time instead of saying that no trial
    shown reached the nest. Both are now of the paths drawn."""
    trials, traj, manifest = reached
    times = trials.set_index(["point", "trial"])["transport_time_s"]
    assert times.notna().sum() == 2 and times[(1, 0)] < times[(0, 0)]  # REACHED's: 35.3 s, 50.8 s
    gone = (traj["point"] == 1) & (traj["trial"] == 0)  # the quicker one not drawn
    fig = plots.fig_paths(trials, traj[~gone], manifest)
    lo, hi = _time_bar(fig).get_ylim()
    assert times[(1, 0)] < lo < times[(0, 0)] < hi
    fig.savefig(tmp_path / "one.png")
    gone |= (traj["point"] == 0) & (traj["trial"] == 0)  # neither drawn: no time to colour by
    fig = plots.fig_paths(trials, traj[~gone], manifest)
    assert _time_bar(fig) is None
    assert [ax for ax in fig.axes if ax.get_ylabel() == NO_TIME]
    assert not [t for t in legend_texts(fig) if t.startswith("transported")]
    fig.savefig(tmp_path / "none.png")


def assert_legends_inside(fig) -> None:
    fig.canvas.draw()
    box = fig.bbox
    for leg in fig.legends:
        e = leg.get_window_extent()
        assert box.x0 <= e.x0 and e.x1 <= box.x1 and box.y0 <= e.y0 and e.y1 <= box.y1, (e, box)


def test_the_legends_of_a_one_panel_figure_lie_inside_it(one_sample, loaded):
    """The paths figure of one grid point (one panel, 5.2 in wide) set its legend's six
    entries in three columns, wider than the figure: clipped at both edges of the PNG. Its
    columns are now as many as fit; every entry is still there."""
    trials, traj = analysis.load(one_sample)
    manifest = analysis.load_manifest(one_sample)
    paths = plots.fig_paths(trials, traj, manifest)
    assert_legends_inside(paths)
    assert len(legend_texts(paths)) == 5  # none transported: no such entries; the one-sample dot's
    # the rows it takes more are the figure's: nothing squeezed onto anything else
    (ax,) = _panels(paths)
    (sup,) = [t for t in paths.texts if t.get_text().startswith("Prey paths")]
    panel = ax.get_tightbbox()
    assert sup.get_window_extent().y0 >= panel.y1 and panel.y0 >= paths.legends[0].get_window_extent().y1
    assert_legends_inside(plots.fig_speed(trials, traj))
    many, many_traj, many_manifest = loaded  # four panels: three columns, as before
    paths = plots.fig_paths(many, many_traj, many_manifest)
    assert_legends_inside(paths)
    (leg,) = paths.legends
    assert len({round(t.get_window_extent().x0) for t in leg.get_texts()}) == 3  # columns


def _shown(labels) -> list[str]:
    return [t.get_text() for t in labels if t.get_visible() and t.get_text()]


def test_an_odd_number_of_panels_keeps_the_axis_labels_above_the_empty_cell(loaded):
    """Three points: the top-right panel has no panel below it, so it keeps its x axis's
    labels; the bottom-left has none to its right, so its right axis keeps its labels."""
    trials, traj, manifest = loaded
    trials, traj = trials[trials["point"] < 3], traj[traj["point"] < 3]
    paths = plots.fig_paths(trials, traj, manifest)
    speed = plots.fig_speed(trials, traj)
    for fig in (paths, speed):
        fig.canvas.draw()
    for fig, xlabel in ((paths, "x (m)"), (speed, "t (s)")):
        axes = _panels(fig)
        assert len(axes) == 3 and not [ax for ax in fig.axes if not ax.get_visible()]
        for i, ax in enumerate(axes):
            outer = i != 0  # only the top-left has a panel below it
            assert bool(_shown(ax.get_xticklabels())) == outer, (xlabel, i)
            assert (ax.xaxis.label.get_visible() and ax.get_xlabel() == xlabel) == outer, (xlabel, i)
            assert bool(_shown(ax.get_yticklabels())) == (i != 1)
    twins = [ax for ax in speed.axes if ax.yaxis.get_label_position() == "right"]
    assert len(twins) == 3
    for i, ax in enumerate(twins):  # right axis labelled on the right column and on the last panel
        assert bool(_shown(ax.get_yticklabels())) == (i != 0), i
        assert (ax.get_ylabel() == "robots pushing") == (i != 0), i


def test_snapshot_legend_gives_every_colour_a_meaning_and_sensors_are_drawn(out, loaded):
    _, _, manifest = loaded
    frame = plots.snapshot_data(out, manifest)
    fig = plots.fig_snapshot(manifest["points"][0]["config"], frame)
    texts = legend_texts(fig)
    for led in style.LED_COLOURS:
        assert style.LED_MEANINGS[led] in texts
    assert {"nest", "prey", "IR sensor", "bumper"} <= set(texts)
    overview, zoom = _panels(fig)
    n = len(frame)
    # the close up: 2 sensors x 3 rays per robot, 5 bumpers, a camera ring and a state label
    rays = [ln for ln in zoom.get_lines() if ln.get_linewidth() == 0.8]
    assert len(rays) == 6 * n
    assert len(zoom.texts) == n and sorted(t.get_text() for t in zoom.texts) == sorted(frame["state"])
    assert not overview.texts
    # robots: LED fill with a black rim on a floor that is not white
    discs = [p for p in overview.patches if isinstance(p, Circle) and p.radius == 0.2 and p.zorder == 4]
    assert len(discs) == n
    for d, led in zip(discs, frame["led"]):
        assert d.get_facecolor() == pytest.approx(to_rgba(style.LED_COLOURS[led]))
        assert d.get_edgecolor() == pytest.approx(to_rgba("black"))
    assert to_rgba(style.FLOOR) != to_rgba("white")


def test_snapshot_resimulated_without_robot_records_is_the_recorded_frame(out, tmp_path):
    """A trial is determined by (config, seed): re-running it alone gives the sweep's frame."""
    manifest = analysis.load_manifest(out)
    recorded = plots.snapshot_data(out, manifest, point=1, trial=1)
    bare = tmp_path / "bare"
    shutil.copytree(out, bare)
    (bare / "robots.parquet").unlink()
    again = plots.snapshot_data(bare, manifest, point=1, trial=1)
    assert len(recorded) == 5 and recorded.attrs == again.attrs
    pd.testing.assert_frame_equal(recorded.drop(columns="point"), again.drop(columns="point"))


def test_snapshot_of_a_trial_that_is_not_there(out, tmp_path, capsys):
    assert plots.main([str(out), "--point", "9", "--dest", str(tmp_path / "f")]) == 2
    assert "--point 9: the run has grid points 0..3" in capsys.readouterr().err
    assert not (tmp_path / "f").exists()


def test_a_dest_that_cannot_be_written_is_named_in_one_line(out, tmp_path, capsys):
    (tmp_path / "afile").write_text("")
    dest = tmp_path / "afile" / "figs"  # under a file: Not a directory
    assert plots.main([str(out), "--dest", str(dest)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and f"--dest {dest}: cannot write the figures" in err, err


def test_a_dest_that_is_a_file_is_said_as_analysis_says_it_before_any_figure(
    out, tmp_path, capsys, monkeypatch
):
    """--dest FILE said "(File exists)", mkdir's words, after the paths figure was drawn; it is
    now cli.check_dest's line (as analysis's), before anything is drawn, the file untouched."""
    drawn = []
    monkeypatch.setattr(plots, "fig_paths", lambda *a, **kw: drawn.append(a))
    dest = tmp_path / "afile"
    dest.write_text("mine")
    assert plots.main([str(out), "--dest", str(dest)]) == 2
    assert runs.one_line(capsys.readouterr().err) == (
        f"swarmvec.plots: error: --dest {dest}: exists and is not a directory; "
        "give a directory for the figures"
    )
    assert drawn == [] and dest.read_text() == "mine" and list(tmp_path.iterdir()) == [dest]


# ------------------------------------------------------------------ the video


def test_replay_writes_a_slide_sized_mp4(out, capsys):
    import imageio_ffmpeg

    assert replay.main([str(out), "--trial", "1", "--point", "2", "--max-frames", "24"]) == 0
    cap = capsys.readouterr()
    mp4 = Path(cap.out.strip())
    assert mp4 == out / "replay-point2-trial1.mp4"
    # progress on stderr (not a terminal here: plain lines), the last at 100 %
    assert (
        cap.err.strip().splitlines()[-1].startswith("swarmvec: rendering replay-point2-trial1.mp4: ")
        and "(100%)" in cap.err
    )
    reader = imageio_ffmpeg.read_frames(str(mp4))
    meta = next(reader)
    frames = list(reader)
    assert meta["size"] == (1280, 720) and meta["fps"] == 30 and meta["codec"].startswith("h264")
    rob = analysis.load_robots(out)
    times = np.sort(rob[(rob["point"] == 2) & (rob["trial"] == 1)]["t_s"].unique())
    assert len(frames) == len(replay.frame_times(times, 30, 24, None)[0]) <= 24


def test_replay_gif_and_the_frame_shows_robots_clock_and_speedup(out, loaded, capsys):
    assert (
        replay.main(
            [str(out), "--trial", "0", "--point", "1", "--format", "gif", "--max-frames", "12", "--quiet"]
        )
        == 0
    )
    gif = Path(capsys.readouterr().out.strip())
    with Image.open(gif) as im:
        assert gif.suffix == ".gif" and im.size == (800, 450) and im.n_frames <= 12
        n_frames = im.n_frames
        assert im.info["duration"] == 50  # 20 fps: 5 cs exactly
    # one frame rendered directly: the robots are where robots.parquet has them, in their LED
    # colours; the clock and the speed-up are written on it
    manifest, rob, prey, row = replay._trial_data(out, 1, 0)
    times, speedup = replay.frame_times(np.sort(rob["t_s"].unique()), 20, 12, None)
    assert n_frames == len(times)
    assert speedup == pytest.approx(20 * 0.1 * math.ceil((len(rob["t_s"].unique()) - 1) / 11))
    scene = replay._Scene(manifest["points"][1]["config"], rob, prey, row, 1, 0, (1280, 720), speedup)
    t = times[len(times) // 2]
    rgb = scene.draw(t)
    assert rgb.shape == (720, 1280, 3)
    assert scene.clock.get_text() == f"t = {t:6.1f} s"
    assert scene.info.get_text().startswith(f"speed-up x{speedup:.0f}: 1 s of video = {speedup:.0f} s")
    fr = rob[rob["t_s"] == t]
    for x, y, phi, led in zip(fr["x_m"], fr["y_m"], fr["phi_rad"], fr["led"]):
        # half a radius behind the centre (clear of the heading tick)
        bx, by = scene.ax.transData.transform((x - 0.1 * math.cos(phi), y - 0.1 * math.sin(phi)))
        pix = rgb[int(round(720 - by)), int(round(bx))]
        want = np.array(to_rgba(style.LED_COLOURS[led])[:3]) * 255
        assert np.abs(pix - want).max() <= 12, (led, pix)


def test_the_arena_legend_names_the_obstacles_only_where_there_are_some():
    """Obstacles are drawn in the walls' black; the figures' and the video's legend (arena_handles)
    says what they are where the scenario has some."""
    from swarmvec.config import compose_one

    def labels(cfg):
        return [h.get_label() for h in plots.arena_handles(cfg, prey=True)]

    assert not any("obstacle" in s for s in labels(compose_one([])))
    assert any("obstacle" in s for s in labels(compose_one(["scenario=obstacles"])))
    assert any("obstacle" in s for s in labels(compose_one(["scenario.discs=[[4.0,3.0,0.3]]"])))


def test_the_replays_title_names_the_points_other_swept_keys(tmp_path):
    """strategy=thesis,random_walk: the two points' videos had the same title but for the
    point's number (mass, recruitment, robots); the title now names the strategy too."""
    out = tmp_path / "run"
    swarmvec.run(
        ["strategy=thesis,random_walk", "sim.max_steps=50"], trials=1, seed=0, out=out, record="robots"
    )
    manifest, rob, prey, row = replay._trial_data(out, 1, 0)
    assert manifest["grid_keys"] == ["strategy"]
    cfg = manifest["points"][1]["config"]
    scene = replay._Scene(cfg, rob, prey, row, 1, 0, (800, 450), 10.0, swept=tuple(manifest["grid_keys"]))
    title = scene.ax.get_title()
    assert title.startswith("point 1, trial 0: 3 kg prey, ") and "strategy=random_walk" in title, title


def test_the_status_lines_fit_in_the_frame_however_many_states(out):
    """Five robots in five states with long names: the FSM line wraps under itself instead
    of running off the frame's right edge, at the GIF's default size."""
    manifest, rob, prey, row = replay._trial_data(out, 0, 0)
    t = float(rob["t_s"].iloc[len(rob) // 2])
    names = ["walk", "recruit_back", "push_flagged", "approach_prey", "recruit_out"]
    at = rob.index[rob["t_s"] == t]
    rob = rob.copy()
    rob.loc[at, "state"] = names[: len(at)]
    scene = replay._Scene(manifest["points"][0]["config"], rob, prey, row, 0, 0, (800, 450), 1000.0)
    scene.draw(t)
    box = scene.info.get_window_extent(scene.fig.canvas.get_renderer())
    assert box.x1 <= scene.fig.bbox.width and box.y0 >= 0
    text = scene.info.get_text()
    for name in names[: len(at)]:  # every state still said, once
        assert text.count(f"1 {name}") == 1
    assert text.splitlines()[2].startswith("FSM states: ") and len(text.splitlines()) > 3


def test_max_frames_is_at_most_and_keeps_the_last_sample():
    for n in (1, 2, 7, 100, 101, 1999):
        times = np.arange(n) * 0.1
        for m in (1, 2, 3, 10, 24, 300):
            shown, _ = replay.frame_times(times, 20, m, None)
            assert 1 <= len(shown) <= m and shown[-1] == times[-1], (n, m)
            assert len(shown) == min(n, m) or m > 2 and len(shown) > m // 2, (n, m)


def test_gif_frame_rates_are_whole_centiseconds():
    assert [replay.gif_fps(f) for f in (20, 25, 30, 50, 60, 100)] == [20, 25, 100 / 3, 50, 50, 50]


def test_replay_speedup_sets_the_stride():
    times = np.arange(0, 100.0, 0.1)
    shown, speed = replay.frame_times(times, 20, 10_000, speedup=10.0)
    assert speed == pytest.approx(10.0) and shown[1] - shown[0] == pytest.approx(0.5)
    assert shown[-1] == times[-1]


def test_replay_speedup_is_the_speedup_asked_for_between_whole_strides():
    # 10x at 30 fps of 0.1 s samples is 3.33 samples a frame: the nearest stride, 3, gave x9
    times = np.round(np.arange(0, 30.0, 0.1), 10)
    shown, speed = replay.frame_times(times, 30, 10_000, speedup=10.0)
    assert speed == 10.0 and shown[-1] == times[-1]
    per_frame = (shown[-2] - shown[0]) / (len(shown) - 2)  # simulated s a frame, the last aside
    assert per_frame == pytest.approx(10.0 / 30, abs=0.005)
    assert set(np.round(np.diff(shown[:-1]), 6)) <= {0.3, 0.4}


def test_replay_without_robot_records_says_to_record_them(tmp_path, capsys):
    bare = tmp_path / "bare"
    swarmvec.run(["sim.max_steps=300"], trials=1, out=bare)
    assert replay.main([str(bare), "--trial", "0"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "record=robots" in err and "no robots.parquet" in err


def test_replay_of_a_directory_that_is_not_a_run_is_said_as_analysis_says_it(out, tmp_path, capsys):
    for where, fragment in runs.not_runs(out, tmp_path):
        dest = tmp_path / "x.gif"
        assert replay.main([str(where), "--trial", "0", "--format", "gif", "--out", str(dest)]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and fragment in err and "robots.parquet" not in err, err
        assert not dest.exists()


# ------------------------------------------------------------------ a merged dataset


@pytest.fixture
def titles(monkeypatch) -> dict:
    """The title of each figure plots.save writes during the test, by its name."""
    got = {}
    save = plots.save

    def saving(fig, dest, name, *args):
        got[name] = fig.get_suptitle()
        return save(fig, dest, name, *args)

    monkeypatch.setattr(plots, "save", saving)
    return got


@pytest.fixture(scope="module")
def merged(tmp_path_factory) -> Path:
    """Master seed 0 ran recruit=on,off with 1 trial, seed 1 recruit=on with 2 (record=robots),
    merged: point 0 (recruit on) has both seeds, point 1 (recruit off) seed 0 only."""
    from swarmvec import merge

    root = tmp_path_factory.mktemp("merged")
    swarmvec.run(["sim.max_steps=300", "recruit=on,off"], trials=1, seed=0, out=root / "s0", record="robots")
    swarmvec.run(["sim.max_steps=300"], trials=2, seed=1, out=root / "s1", record="robots")
    merge.merge([root / "s0", root / "s1"], root / "m")
    return root / "m"


def test_a_trial_the_shown_seed_of_a_merged_dataset_lacks_is_one_line_and_nothing_written(
    merged, tmp_path, capsys
):
    """A merged dataset's figures and replay show its first master seed; a trial that seed
    lacks (it ran fewer trials than another) is refused in one line naming the trials it has,
    before any figure is written: plots had written paths and speed, then an IndexError."""
    fragment = "--trial 1: no such trial at point 0; the run has trials 0..0 under master seed 0 (the one"
    assert plots.main([str(merged), "--trial", "1", "--dest", str(tmp_path / "figs")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and fragment in err, err
    assert not (tmp_path / "figs").exists()
    dest = tmp_path / "x.gif"
    assert replay.main([str(merged), "--trial", "1", "--format", "gif", "--out", str(dest)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--trial 1: no such trial at point 0" in err, err
    assert "trials 0..0 under master seed 0" in err and not dest.exists()
    assert plots.main([str(merged), "--trial", "0", "--dest", str(tmp_path / "figs")]) == 0


def test_master_seed_picks_the_seed_plots_replay_and_view_show(merged, capsys):
    """--master-seed S shows S's trials (trial 1 is seed 1's: seed 0 has none), in files of
    their own beside the first seed's; a point S never ran is named on stderr, not dropped
    from paths and speed without a word."""
    from swarmvec import view

    assert plots.main([str(merged), "--master-seed", "1", "--trial", "1"]) == 0
    got = capsys.readouterr()
    assert [Path(p).parent.name for p in got.out.split()] == ["figures-seed1"] * 3
    note = runs.one_line(got.err)
    assert note.startswith("swarmvec.plots: note: grid point 1: no trials under master seed 1, so the paths")
    assert "run under master seed 0: see --master-seed" in note
    assert replay.main([str(merged), "--master-seed", "1", "--trial", "1", "--format", "gif"]) == 0
    assert Path(capsys.readouterr().out.strip()) == merged / "replay-point0-trial1-seed1.gif"
    assert view.main([str(merged), "--master-seed", "1", "--trial", "1"]) == 0
    assert Path(capsys.readouterr().out.strip()) == merged / "view-point0-seed1.html"
    data = view.page_data(merged, 0, master_seed=1)
    assert data["master_seed"] == 1 and [t["trial"] for t in data["trials"]] == [0, 1]
    trials, traj = analysis.load(merged)
    mine = traj[(traj["master_seed"] == 1) & (traj["point"] == 0) & (traj["trial"] == 1)]
    _, _, prey, _ = replay._trial_data(merged, 0, 1, master_seed=1)
    np.testing.assert_array_equal(prey["prey_x"].to_numpy(), mine.sort_values("t_s")["prey_x"].to_numpy())
    # the default stays the first seed, in the names it had
    assert view.page_data(merged, 0)["master_seed"] == 0
    assert [t["trial"] for t in view.page_data(merged, 0)["trials"]] == [0]


@pytest.mark.parametrize("command", ["plots", "replay", "view", "analysis"])
def test_a_master_seed_the_run_has_not_is_one_line_naming_the_seeds_and_nothing_written(
    merged, out, tmp_path, capsys, command
):
    from swarmvec import view

    main = {"plots": plots.main, "replay": replay.main, "view": view.main, "analysis": analysis.main}[command]
    extra = {
        "plots": ["--trial", "0", "--dest", str(tmp_path / "f")],
        "replay": ["--trial", "0", "--format", "gif", "--out", str(tmp_path / "r.gif")],
        "view": ["--trial", "0", "--out", str(tmp_path / "v.html")],
        "analysis": ["--by", "recruit", "--adequacy", "--dest", str(tmp_path / "f")],
    }[command]
    assert main([str(merged), "--master-seed", "7", *extra]) == 2
    got = capsys.readouterr()
    line = runs.one_line(got.err)
    assert f"swarmvec.{command}: error: --master-seed 7: not a master seed of this merged dataset; " in line
    assert line.endswith("its master seeds are 0, 1") and got.out == ""
    # a run that is not merged has one seed (`out` ran under 2): another is refused, its own shown
    assert main([str(out), "--master-seed", "0", *extra]) == 2
    got = capsys.readouterr()
    line = runs.one_line(got.err)
    assert line.endswith("--master-seed 0: this run is not a merged dataset; its one master seed is 2")
    assert got.out == "" and list(tmp_path.iterdir()) == []
    if command == "view":
        assert main([str(out), "--master-seed", "2", *extra]) == 0


@pytest.fixture(scope="module")
def merged_late(merged) -> Path:
    """merged's seed-0 run (recruit=on,off) with a run of recruit=off alone under master seed 2:
    seed 2 ran grid point 1 only, not point 0 (the --point all three commands default to)."""
    from swarmvec import merge

    root = merged.parent
    swarmvec.run(["sim.max_steps=300", "recruit=off"], trials=1, seed=2, out=root / "s2", record="robots")
    merge.merge([root / "s0", root / "s2"], root / "late")
    return root / "late"


@pytest.mark.parametrize("command", ["plots", "replay", "view"])
def test_a_master_seed_that_never_ran_point_0_shows_its_first_point_unless_point_0_is_asked_for(
    merged_late, tmp_path, capsys, titles, command
):
    """--master-seed 2, which never ran grid point 0: --point 0 given is one line naming the
    points it ran, nothing written (plots and replay had said "no such trial at point 0 ... no
    trials there", view "no recorded trials at point 0"). Without --point, which meant 0, all three
    failed the same way, view --all-points too, where the point is only where the page opens;
    they now take seed 2's first grid point, 1, and say so in one line on stderr. plots said it
    in two, the second that the paths and speed figures leave out point 0, which seed 2 never ran
    either: one line now says both."""
    from swarmvec import view

    main = {"plots": plots.main, "replay": replay.main, "view": view.main}[command]
    dest = {
        "plots": ["--dest", str(tmp_path / "f")],
        "replay": ["--out", str(tmp_path / "r.gif")],
        "view": ["--out", str(tmp_path / "v.html")],
    }[command]
    gif = ["--format", "gif", "--quiet"] if command == "replay" else []
    base = ["--master-seed", "2", "--trial", "0", *gif]
    extra = [*base, *dest]
    want = (
        f"swarmvec.{command}: error: --point 0: master seed 2 ran no trials at grid point 0 (master "
        "seed 0 did); it ran grid point 1: choose one with --point"
    )
    assert main([str(merged_late), "--point", "0", *extra]) == 2
    assert runs.one_line(capsys.readouterr().err) == want
    if command == "view":  # the point it opens on, of every point's page
        assert main([str(merged_late), "--all-points", "--point", "0", *extra]) == 2
        assert runs.one_line(capsys.readouterr().err) == want
    assert list(tmp_path.iterdir()) == []
    what = {"plots": ["the snapshot is of"], "replay": ["the replay is of"], "view": ["the page is of"]}
    pages = {"plots": [[]], "replay": [[]], "view": [[], ["--all-points"]]}[command]
    for more, of in zip(pages, what[command] + ["the page opens on"]):
        # no --point, and the default names of what is written: they say the point
        assert main([str(merged_late), *more, *base]) == 0
        got = capsys.readouterr()
        note = (
            f"swarmvec.{command}: note: no --point given: master seed 2 ran no trials at grid point 0, "
            f"so {of} grid point 1, the first it ran (choose another with --point)"
        )
        if command == "plots":  # with the point the paths and speed figures leave out: point 0
            note = (
                "swarmvec.plots: note: master seed 2 ran no trials at grid point 0 (master seed 0 did: "
                "see --master-seed), so the paths and speed figures leave it out and, no --point given, "
                "the snapshot is of grid point 1, the first it ran (choose another with --point)"
            )
        assert got.err.splitlines() == [note], got.err
        if command == "plots":
            assert [Path(p).name for p in got.out.split()] == ["paths.png", "speed.png", "snapshot.png"]
            assert ", point 1, trial 0 (" in titles["snapshot"]
        else:
            name = {"replay": "replay-point1-trial0-seed2.gif", "view": "view-point1-seed2.html"}[command]
            assert Path(got.out.strip()) == merged_late / (name if not more else "view-seed2.html")
        if more:  # every point's page, open on seed 2's trial 0 of point 1
            data = json.loads(
                re.search(
                    r'id="swarmvec-data">(.*?)</script>', Path(got.out.strip()).read_text(), re.S
                ).group(1)
            )
            assert data["trials"][data["initial"]]["point"] == 1 and data["opens_on"] == 1
    assert main([str(merged_late), "--point", "1", *extra]) == 0
    err = capsys.readouterr().err
    assert "--point" not in err  # a point given: nothing to say of it; plots: of the point left out
    assert err == (
        "swarmvec.plots: note: grid point 0: no trials under master seed 2, so the paths and speed "
        "figures leave it out (run under master seed 0: see --master-seed)\n"
        if command == "plots"
        else ""
    )


def test_analysis_master_seed_reads_one_seed_as_that_seeds_own_run(merged, tmp_path, capsys):
    """analysis --master-seed 1 --by --adequacy of the merge prints what the same command on
    seed 1's own run prints (but for the line naming the seed, and the figures' paths), its
    figures by default in OUT/figures-seed1; it pooled both seeds without a word."""
    args = ["--by", "recruit", "--adequacy", "--dest"]
    assert analysis.main([str(merged), "--master-seed", "1", *args, str(tmp_path / "m")]) == 0
    mine = capsys.readouterr().out.replace(str(tmp_path / "m"), "DEST").splitlines()
    assert analysis.main([str(merged.parent / "s1"), *args, str(tmp_path / "s1")]) == 0
    own = capsys.readouterr().out.replace(str(tmp_path / "s1"), "DEST").splitlines()
    assert mine[0] == (
        "Master seed 1 only (--master-seed), of this merged dataset's master seeds 0, 1; "
        "grid point 1: no trials under it, so no row"
    )
    assert mine[1] == "" and mine[2:] == own
    assert analysis.main([str(merged), "--master-seed", "1", "--adequacy"]) == 0
    assert Path(capsys.readouterr().out.splitlines()[-1]) == merged / "figures-seed1" / "adequacy.png"


def test_analysis_figures_of_one_master_seed_name_it_in_their_titles(merged, tmp_path, capsys, titles):
    """analysis --master-seed S of a merged dataset drew by-KEY and adequacy under titles that
    did not say which seed: only the directory figures-seedS did. The titles now end with
    ", master seed S", as plots' do; without --master-seed, where they pool the seeds' trials,
    they said nothing of it and now end with ", 2 master seeds pooled (0, 1)"; a run not merged
    names none."""
    args = ["--by", "recruit", "--adequacy", "--dest", str(tmp_path)]
    for seed, end in ((["--master-seed", "1"], ", master seed 1"), ([], ", 2 master seeds pooled (0, 1)")):
        titles.clear()
        assert analysis.main([str(merged), *seed, *args]) == 0
        assert sorted(titles) == ["adequacy", "by-recruit"]
        for title in titles.values():
            assert title.endswith(end) and title.count("master seed") == 1, title
    titles.clear()  # seed 1's own run: one seed, nothing to tell apart
    assert analysis.main([str(merged.parent / "s1"), "--master-seed", "1", *args]) == 0
    assert len(titles) == 2 and not [t for t in titles.values() if "master seed" in t]
    capsys.readouterr()


def test_figures_drawn_from_python_of_pooled_seeds_say_so_in_their_titles(merged):
    """plots.fig_by_key and fig_adequacy of a merged dataset's trials (the notebook's calls, no
    seed given) pool every seed, and their titles said nothing of it; they say how many seeds
    they pool, naming them where that is short, as analysis's figures do. One seed's trials (the
    master_seed column kept) name that seed; paths and speed show one seed and name it."""
    trials, traj = analysis.load(merged)
    manifest = analysis.load_manifest(merged)
    pooled = ", 2 master seeds pooled (0, 1)"
    assert plots.fig_by_key(analysis.by_key(trials, "recruit"), "recruit").get_suptitle().endswith(pooled)
    assert plots.fig_adequacy(analysis.adequacy(trials)).get_suptitle().endswith(pooled)
    one = analysis.at_seed(trials, 1)
    assert (
        plots.fig_by_key(analysis.by_key(one, "recruit"), "recruit")
        .get_suptitle()
        .endswith(", master seed 1")
    )
    assert plots.fig_paths(trials, traj, manifest).get_suptitle().endswith(", master seed 0")
    assert plots.fig_speed(trials, traj).get_suptitle().endswith(", master seed 0")
    assert plots._of_seed(list(range(12))) == ", 12 master seeds pooled (0..11)"
    assert plots._of_seed(list(range(0, 40, 2))) == ", 20 master seeds pooled"  # too many to name
    assert plots._of_seed(None) == plots._of_seed([]) == ""
    rep = {**analysis.adequacy(trials), "master_seeds": list(range(10, 16))}  # the longest named
    fig = plots.fig_adequacy(rep)
    assert fig.get_suptitle().endswith(", 6 master seeds pooled")
    rep["master_seeds"] = [0, 1, 2, 3, 4, 5]
    fig = plots.fig_adequacy(rep)
    assert fig.get_suptitle().endswith(", 6 master seeds pooled (0, 1, 2, 3, 4, 5)")
    fig.canvas.draw()  # within the figure, the narrower of the two
    title = fig._suptitle.get_window_extent()
    assert fig.bbox.x0 <= title.x0 and title.x1 <= fig.bbox.x1


def test_analysis_by_and_adequacy_name_the_master_seeds_they_pool(merged, tmp_path, capsys):
    """Without --master-seed, the table along a key and the trial-count report of a merged
    dataset each start with a line naming the seeds pooled (point 1 ran under seed 0 alone)."""
    assert analysis.main([str(merged), "--by", "recruit", "--adequacy", "--dest", str(tmp_path)]) == 0
    lines = capsys.readouterr().out.splitlines()
    pooled = (
        "Merged runs: each row pools its point's master seeds (0, 1; point 1: 0 only); "
        "--master-seed S reads one seed's trials"
    )
    heads = [lines[i + 1].split(" (")[0].split("?")[0] for i, ln in enumerate(lines) if ln == pooled]
    assert heads == ["Along recruit", "Have I run enough trials"]


@pytest.fixture(scope="module")
def one_trial_each(tmp_path_factory) -> Path:
    """recruit=on,off for one step, one trial a point: the first half of the trials is none."""
    out = tmp_path_factory.mktemp("one_each") / "run"
    swarmvec.run(["sim.max_steps=1", "recruit=on,off"], trials=1, seed=0, out=out)
    return out


def test_an_a_with_no_pairs_to_compare_is_said_in_words(one_trial_each, tmp_path, capsys):
    """The half of one trial a point has no pairs: --adequacy printed its A as "A = - (nan)";
    it now says there are no pairs to compare, as the recruitment effect would of a NaN A."""
    assert analysis.main([str(one_trial_each), "--adequacy", "--dest", str(tmp_path)]) == 0
    text = capsys.readouterr().out
    (line,) = [ln for ln in text.splitlines() if ln.startswith("  recruit off -> on: ")]
    assert "no transported pairs, A = 0.50 (negligible); half: no pairs to compare -> not resolved" in line
    assert "nan" not in text and "A = -" not in text
    trials, _ = analysis.load(one_trial_each)
    e = analysis.recruit_effect(trials).assign(a_slower=math.nan, a_magnitude="-")
    text = analysis.format_recruit_effect(e)
    assert "no transported pairs; A: no pairs to compare; success 0/1 with" in text


def _sentences(text: str) -> list[str]:
    """The lines of a report that are sentences, not cells of its tables."""
    return [ln for ln in text.splitlines() if ln.startswith("  ") and ln[2] != " "]


def test_what_adequacy_cannot_estimate_is_said_in_words(one_trial_each, tmp_path, capsys):
    """No trial transported: --adequacy printed "±- s", "~- for ±5 %", "- s - over 0 pairs" and
    "~- pairs would resolve"; each now says what is missing."""
    assert analysis.main([str(one_trial_each), "--adequacy", "--dest", str(tmp_path)]) == 0
    text = capsys.readouterr().out
    lines = _sentences(text)
    assert lines
    for ln in lines:
        assert not any(bit in ln for bit in (" - ", "~-", "±-", "nan")), ln
    point = [ln for ln in lines if ln.startswith("  point 0 ")]
    assert point == [
        "  point 0 (recruit=on): now ±40 pp and no mean-time interval (no transported trials) with 1; "
        "~35 for ±5 pp, too few transported trials to estimate how many for ±5 %"
    ]
    (effect,) = [ln for ln in lines if ln.startswith("  prey_mass=3, n_robots=5: ")]
    assert effect.startswith("  prey_mass=3, n_robots=5: no transported pairs; A = 0.50")
    (comp,) = [ln for ln in lines if ln.startswith("  recruit off -> on: ")]
    assert comp.endswith("-> not resolved: too few pairs to estimate how many would resolve it")


def test_a_snapshot_of_a_merged_dataset_from_its_own_manifest_is_one_seeds(merged):
    """snapshot_data with the merged manifest (master_seed None) mixed the seeds' robots:
    10 robots of a 5-robot swarm; it takes the first seed's trial, as plots does."""
    manifest = analysis.load_manifest(merged)
    assert manifest["master_seed"] is None
    frame = plots.snapshot_data(merged, manifest, 0, 0)
    assert len(frame) == 5
    first = plots.snapshot_data(merged, {**manifest, "master_seed": 0}, 0, 0)
    pd.testing.assert_frame_equal(frame, first)
    other = plots.snapshot_data(merged, {**manifest, "master_seed": 1}, 0, 0)
    assert len(other) == 5 and not frame[["x_m", "y_m"]].equals(other[["x_m", "y_m"]])
    with pytest.raises(analysis.ResultsError, match="--trial 1: no such trial at point 0"):
        plots.snapshot_data(merged, manifest, 0, 1)  # seed 0 ran one trial


def test_the_between_seed_lines_of_a_point_of_one_seed_say_so(merged):
    s = analysis.summary(analysis.load(merged)[0])
    text = analysis.format_summary(s)
    assert "with recruitment: 2 seeds; success" in text
    assert "without recruitment: one seed, so no spread; success 0%" in text
    assert "nan" not in text


@pytest.mark.parametrize(
    "args,fragment",
    [
        (["--trial", "7"], "--trial 7: no such trial"),
        (["--trial", "0", "--size", "1281x720"], "must be even"),
        (["--trial", "0", "--size", "big"], "give WIDTHxHEIGHT"),
        (["--trial", "0", "--fps", "0"], "--fps 0: must be at least 1"),
        (["--trial", "0", "--max-frames", "0"], "--max-frames 0: must be at least 1"),
        (["--trial", "0", "--speedup", "-2"], "--speedup -2: must be a positive number"),
        (["--trial", "0", "--speedup", "inf"], "--speedup inf: must be a positive number"),
        (["--trial", "0", "--speedup", "5", "--max-frames", "5"], "--speedup 5 and --max-frames 5: give one"),
        (["--trial", "0", "--format", "gif", "--out", "/proc/x.gif"], "cannot write in /proc"),
        (["--trial", "0", "--format", "gif", "--out", "clip.mp4"], "--out clip.mp4: must end in .gif"),
    ],
)
def test_replay_rejects_bad_arguments_in_one_line(out, capsys, args, fragment):
    assert replay.main([str(out), *args]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and fragment in err


def test_replay_never_writes_over_a_runs_own_files(out, capsys):
    """--out names a video: a typo naming the run's tables or manifest is refused before
    anything is rendered, and the file is left as it was."""
    for name in ("trials.parquet", "manifest.json"):
        before = (out / name).read_bytes()
        assert replay.main([str(out), "--trial", "0", "--format", "gif", "--out", str(out / name)]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and "must end in .gif" in err
        assert (out / name).read_bytes() == before


def test_mp4_without_the_video_extra_says_how_to_get_it(out, capsys, monkeypatch):
    import builtins

    real = builtins.__import__

    def no_ffmpeg(name, *a, **kw):
        if name == "imageio_ffmpeg":
            raise ImportError(name)
        return real(name, *a, **kw)

    monkeypatch.setattr(builtins, "__import__", no_ffmpeg)
    assert replay.main([str(out), "--trial", "0", "--max-frames", "2"]) == 2
    err = capsys.readouterr().err
    assert "pip install 'swarmvec[video]'" in err and "--format gif" in err
    assert not list(out.glob(".replay*"))  # nothing half-written


# ------------------------------------------------------------------ the notebook


def _executed_notebook(out: Path, monkeypatch) -> str:
    """The text the notebook prints and shows on run `out` (asserting no cell failed and at
    least four figures)."""
    import nbclient
    import nbformat

    monkeypatch.setenv("SWARMVEC_OUT", str(out))
    monkeypatch.setenv("PYTHONPATH", str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    nb = nbformat.read(ROOT / "notebooks" / "analysis.ipynb", as_version=4)
    nbclient.NotebookClient(
        nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(ROOT / "notebooks")}}
    ).execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    assert sum("image/png" in o.get("data", {}) for o in outputs) >= 4  # incl. metric vs key
    return "".join(o.get("text", "") for o in outputs) + "".join(
        o.get("data", {}).get("text/plain", "") for o in outputs
    )


def test_the_notebooks_first_cell_takes_the_time_it_says(out, monkeypatch):
    """The notebook said it "starts in about a second"; its first cell (pandas, matplotlib and
    the run's tables) takes 3-4 s of CPU (4-7 s of wall time on a busy 2-core machine). It
    says so now, and is held to it: the first cell's CPU time in a fresh kernel within twice
    the upper end it states (a slower machine), with neither Numba nor Hydra imported."""
    import nbclient
    import nbformat

    nb = nbformat.read(ROOT / "notebooks" / "analysis.ipynb", as_version=4)
    said = re.search(r"(\d+)-(\d+) s of CPU", " ".join(nb.cells[0].source.split()))
    assert said, "the notebook does not say how long its first cell takes"
    monkeypatch.setenv("SWARMVEC_OUT", str(out))
    monkeypatch.setenv("PYTHONPATH", str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    cell = nbformat.v4.new_code_cell
    nb.cells = [
        cell("import time as _t\n_c0 = _t.process_time()"),
        nb.cells[1],
        cell("import sys\nprint(_t.process_time() - _c0, 'numba' in sys.modules, 'hydra' in sys.modules)"),
    ]
    nbclient.NotebookClient(
        nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(ROOT / "notebooks")}}
    ).execute()
    cpu, numba, hydra = "".join(o.get("text", "") for o in nb.cells[2].outputs).split()
    assert (numba, hydra) == ("False", "False")
    assert float(cpu) <= 2 * float(said[2]), (cpu, said[0])


def test_the_notebook_runs_on_a_sweep(out, monkeypatch):
    text = _executed_notebook(out, monkeypatch)
    assert str(out) in text and "with recruitment" in text
    assert "95 % CI" in text and "Wilson" in text  # the intervals
    assert "Along prey_mass" in text  # the table along a swept key
    assert "Have I run enough trials?" in text
    # the per-point table's transport metrics are over the successful trials, as the tables'
    assert "path_efficiency (successful)" in text and "transport_time_s (successful)" in text


def test_the_notebook_plots_against_the_first_key_swept_as_typed(tmp_path, monkeypatch):
    """n_robots=3,5,8 recruit=on,off (the notebook's own example) was plotted against recruit,
    the first swept key in the tables' column order; it is plotted against n_robots now."""
    out = tmp_path / "run"
    swarmvec.run(["recruit=on,off", "n_robots=3,5", "sim.max_steps=200"], trials=1, seed=0, out=out)
    assert analysis.varying_columns(analysis.load(out)[0])[0] == "recruit"  # the column order
    monkeypatch.delenv("SWARMVEC_BY", raising=False)
    assert "plotted against: n_robots" not in _executed_notebook(out, monkeypatch)
    out2 = tmp_path / "run2"
    swarmvec.run(["n_robots=3,5", "recruit=on,off", "sim.max_steps=200"], trials=1, seed=0, out=out2)
    assert "plotted against: n_robots" in _executed_notebook(out2, monkeypatch)


def test_the_notebook_says_what_recruit_did_as_the_command_does(out, tmp_path, monkeypatch):
    """The notebook passed no recruitment notes (analysis.no_recruitment) to its tables, so
    each of its points read "with recruitment" / "without recruitment" whatever its strategy
    did, and so did the command where the manifest records no strategy. A copy of the sweep
    whose manifest has its points' configs without their strategy: its summary and its table
    along recruit say recruit=on/off and that recruitment is unknown, as the command does."""
    import json

    copy = tmp_path / "run"
    shutil.copytree(out, copy)
    man = json.loads((copy / "manifest.json").read_text())
    for q in man["points"]:
        del q["config"]["strategy"]
    (copy / "manifest.json").write_text(json.dumps(man))
    monkeypatch.setenv("SWARMVEC_BY", "recruit")
    text = _executed_notebook(copy, monkeypatch)
    unknown = "recruitment unknown: its manifest records no strategy of this point"
    rows = [ln for ln in text.splitlines() if ln.startswith("m = ")]
    assert len(rows) == 4 and all(f"recruit={v} ({unknown})" in r for r, v in zip(rows, ["on", "off"] * 2))
    along = text.split("Along recruit")[1].splitlines()[4:8]
    assert all(f"recruit={v} ({unknown})" in r for r, v in zip(along, ["off", "on"] * 2)), along


def test_the_notebook_runs_on_a_merged_dataset(merged, monkeypatch):
    """Its header printed "master seed None" and "re-run with: None"; it names the seeds,
    the merge and each seed's own command. The paired effects keep recruit's values (a
    concat with prey_mass's turned them into 0.0/1.0). Its by-key and adequacy tables named no
    pooled seeds, where the command's do; they now start with the same line."""
    text = _executed_notebook(merged, monkeypatch)
    assert "None" not in text.split("swept keys:")[0]
    # the paths and speed figures show one seed; the tables, by-key and adequacy figures pool them
    assert (
        "master seeds 0, 1 (the paths and speed figures show master seed 0; the tables and the other "
        "figures pool the seeds)" in text
    )
    assert (
        f"merged with: python -m swarmvec.merge {merged.parent / 's0'} {merged.parent / 's1'} --into {merged}"
        in text
    )
    assert (
        "run000 (master seed 0): python -m swarmvec.sweep sim.max_steps=300 recruit=on,off trials=1 seed=0"
        in text
    )
    assert "run001 (master seed 1): python -m swarmvec.sweep sim.max_steps=300 trials=2 seed=1" in text
    assert "trials per point: point 0: 3 = 1 + 2 under master seeds 0, 1; point 1: 1 under" in text
    assert "one seed, so no spread" in text
    # the table along a key and the trial-count report say the seeds they pool, as the command's
    # do (analysis.pooled_seeds), naming the notebook's way to one seed's trials
    pooled = (
        "Merged runs: each row pools its point's master seeds (0, 1; point 1: 0 only); "
        "analysis.at_seed(trials, S) reads one seed's trials\n"
    )
    assert f"{pooled}Along recruit (" in text and f"{pooled}Have I run enough trials?" in text


def test_a_merged_datasets_header_gives_its_trials_per_point_under_each_seed(merged, tmp_path):
    """The manifest's trials_per_point of a merge is the most any run ran (2: seed 1's); the
    header says each point's trials in all and under each seed, as the trials table holds them,
    also for a merged dataset merged again (whose seeds each took that most, 2, before)."""
    from swarmvec import merge

    assert analysis.load_manifest(merged)["trials_per_point"] == 2
    header = analysis.describe_run(merged, analysis.load_manifest(merged)).splitlines()
    assert (
        header[1]
        == "trials per point: point 0: 3 = 1 + 2 under master seeds 0, 1; point 1: 1 under master seed 0"
    )
    swarmvec.run(
        ["sim.max_steps=300", "recruit=on,off"], trials=1, seed=2, out=tmp_path / "s2", record="robots"
    )
    again = merge.merge([merged, tmp_path / "s2"], tmp_path / "m2")
    held = analysis.load(tmp_path / "m2")[0].groupby(["point", "master_seed"]).size()
    assert [q["trials_per_seed"] for q in again["points"]] == [
        {str(s): int(n) for s, n in held[p].items()} for p in (0, 1)
    ]
    assert analysis.describe_run(tmp_path / "m2", again).splitlines()[1] == (
        "trials per point: point 0: 4 = 1 + 2 + 1 under master seeds 0, 1, 2; "
        "point 1: 2 = 1 under each of master seeds 0, 2"
    )
    alike = {**again, "points": [{**q, "trials_per_seed": {"0": 3, "2": 3}} for q in again["points"]]}
    assert analysis.describe_run(tmp_path / "m2", alike).splitlines()[1] == (
        "trials per point: 6 = 3 under each of master seeds 0, 2 (every grid point)"
    )


def test_paired_effects_keep_each_keys_values(loaded):
    trials = loaded[0]
    e = analysis.paired_effects(trials)
    assert e["key"].tolist() == ["prey_mass", "prey_mass", "recruit", "recruit"]
    flags = e[e["key"] == "recruit"]
    assert [type(v) for v in flags["from"]] == [bool, bool] and flags["to"].tolist() == [True, True]
    assert e.loc[e["key"] == "prey_mass", "to"].tolist() == [4.5, 4.5]
    assert analysis.paired_effects(trials, ["n_robots"]).empty


@pytest.mark.parametrize(
    "command,args,option",
    [
        ("analysis", ["--by", "n_robots", "--dest", ""], "--dest"),
        ("plots", ["--dest", ""], "--dest"),
        ("view", ["--out", ""], "--out"),
        ("replay", ["--trial", "0", "--format", "gif", "--out", ""], "--out"),
        ("merge", ["--into", ""], "--into"),
    ],
)
def test_an_empty_path_option_is_refused_in_one_line(
    out, tmp_path, monkeypatch, capsys, command, args, option
):
    """An empty --dest, --out or --into is Path("") - the working directory - or read as not
    given (analysis's default OUT/figures): refused, naming it, with nothing written anywhere."""
    import importlib

    monkeypatch.chdir(tmp_path)
    before = sorted(p.name for p in out.iterdir())
    try:  # argparse's exit, or the command's own return code
        rc = importlib.import_module(f"swarmvec.{command}").main([str(out), *args])
    except SystemExit as e:
        rc = e.code
    assert rc == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and f"argument {option}: '': empty; give a path" in err, err
    assert list(tmp_path.iterdir()) == [] and sorted(p.name for p in out.iterdir()) == before


def test_a_merged_datasets_header_gives_the_merge_command_as_a_shell_line(merged):
    """A merge made by the command records its argv with the program first, as typed
    ("python -m swarmvec.merge"); the notebook's header prints it as a line the shell runs,
    the program not quoted as one word (which the shell would take for a file's name)."""
    man = analysis.load_manifest(merged)
    runs = merged.parent
    argv = ["python -m swarmvec.merge", str(runs / "s0"), str(runs / "s1"), "--into", str(merged)]
    man = {**man, "command": argv}
    header = analysis.describe_run(merged, man).splitlines()
    assert f"merged with: python -m swarmvec.merge {runs / 's0'} {runs / 's1'} --into {merged}" in header
