"""A polygon prey in the researcher-facing outputs: trajectories' prey_th_rad is the
engine's angle at each sample (a disc's is 0), and the figures and the replay draw the
prey as its outline at its recorded pose (read back from the matplotlib artists)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from conftest import PREV_FIT_CONSTANTS
from matplotlib.colors import to_rgba
from matplotlib.patches import Circle, Polygon

import swarmvec
from swarmvec import analysis, batch, config, plots, replay, shapes, style, tables

# the prey beside the start box on a slippery floor: robots find it and turn it within 30 s
# (with the constants these runs were chosen with)
NEAR = ["scenario=polygon", "prey_mass=3", "prey.x_m=8.4", "prey.y_m=3.0", "prey.friction_coeff=0.05"]
NEAR += PREV_FIT_CONSTANTS


def _batch(overrides: list[str], trials: int, seed: int, **kw):
    plan = config.expand(overrides)
    return plan, batch.make_batch([p.config for p in plan.points], trials, seed, **kw)


def _traj(b) -> pd.DataFrame:
    return tables.trajectories(b, tables.grid_frame([{}] * len(b.params.point)))


def test_the_recorded_angle_is_the_engines_at_that_step():
    """Stopped at step 1500 and at 3000 (samples 150 and 300): the sample just written is
    State's prey_th then, bit for bit, and the table's column is the records'."""
    _, b = _batch(NEAR + ["sim.max_steps=3000"], 3, 0)
    every = int(b.params.point[0].sim.record_every)
    for limit in (1500, 3000):
        batch.advance(b.params, b.state, b.rec, b.point, b.seeds, limit)
        assert (b.state.step == limit).all()
        k = limit // every
        assert b.rec.prey_th[:, k].tobytes() == b.state.prey_th.tobytes()
        assert b.rec.prey_x[:, k].tobytes() == b.state.prey_x.tobytes()
    assert np.abs(b.state.prey_th).max() > 0.1  # it turned: the comparison is not of zeros
    tj = _traj(b)
    for t, g in tj.groupby("trial"):
        assert g["prey_th_rad"].to_numpy().tobytes() == b.rec.prey_th[t].tobytes()
        assert g["prey_th_rad"].iloc[0] == 0.0 and g["prey_th_rad"].iloc[-1] == b.state.prey_th[t]


def test_a_disc_preys_angle_is_recorded_as_zero():
    """The thesis's disc, pushed about: its angle is not integrated, the column is 0.0."""
    tr, tj = swarmvec.run(
        ["prey_mass=3", "sim.max_steps=3000", "prey.x_m=8.4", "prey.y_m=3.0", *PREV_FIT_CONSTANTS], trials=2
    )
    assert tj["prey_speed"].max() > 0.01  # it moved
    assert str(tj["prey_th_rad"].dtype) == "float64" and (tj["prey_th_rad"] == 0.0).all()


def test_an_off_centre_push_changes_the_recorded_angle():
    """A robot driving up into the rectangle's long side 0.8 m right of its centre (no floor
    friction: one robot moves it): the prey turns counter-clockwise, sample by sample."""
    plan, b = _batch(["scenario=polygon", "prey_mass=3", "prey.friction_coeff=0", "sim.max_steps=100"], 1, 1)
    cfg = plan.points[0].config
    st, rr = b.state, cfg["robot"]["radius_m"]
    x, y = cfg["prey"]["x_m"] + 0.8, cfg["prey"]["y_m"] - 0.7 - rr - 0.01
    for a, v in ((st.x, x), (st.y, y), (st.x_est, x), (st.y_est, y), (st.anchor_x, x), (st.anchor_y, y)):
        a[0, 0] = v
    for a in (st.phi, st.phi_est, st.walk_heading):
        a[0, 0] = math.pi / 2
    st.speed[0, 0] = 0.3
    batch.run(b)
    th = _traj(b)["prey_th_rad"].to_numpy()
    assert len(th) == 11 and th[0] == 0.0
    assert (np.diff(th) > 0).all() and th[-1] > 0.05
    assert th[-1] == b.state.prey_th[0]


# ---------------------------------------------------------------- figures and the replay


@pytest.fixture(scope="module")
def out(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("polyfigs") / "run"
    swarmvec.run(NEAR + ["sim.max_steps=3000"], trials=2, seed=0, out=out, record="robots")
    return out


def _polygons(ax) -> list[np.ndarray]:
    """Every Polygon patch's vertices (without matplotlib's closing repeat)."""
    return [p.get_xy()[:-1] for p in ax.patches if isinstance(p, Polygon)]


def _has(polys: list[np.ndarray], want: np.ndarray) -> bool:
    return any(p.shape == want.shape and np.allclose(p, want, atol=1e-12) for p in polys)


def test_paths_show_the_outline_at_the_start_and_turned_at_the_end(out):
    trials, traj = analysis.load(out)
    manifest = analysis.load_manifest(out)
    cfg = manifest["points"][0]["config"]
    fig = plots.fig_paths(trials, traj, manifest)
    (ax,) = [a for a in fig.axes if a.get_label() != "<colorbar>" and a.patches]
    polys = _polygons(ax)
    assert _has(polys, shapes.outline(cfg, cfg["prey"]["x_m"], cfg["prey"]["y_m"], 0.0))
    ends = traj.sort_values("t_s").groupby("trial").tail(1)
    assert abs(ends["prey_th_rad"]).max() > 0.1
    for e in ends.itertuples():
        assert _has(polys, shapes.outline(cfg, e.prey_x, e.prey_y, e.prey_th_rad))
    # no disc of prey.radius_m (not read for a polygon prey)
    assert not [p for p in ax.patches if isinstance(p, Circle) and p.radius == cfg["prey"]["radius_m"]]
    # none of these trials reached the nest: the outlines are grey, not in a colour of time
    assert not trials["transported"].any()
    assert "prey at the end" in [t.get_text() for leg in fig.legends for t in leg.get_texts()]


def test_the_snapshot_draws_the_outline_at_the_frames_pose_and_rays_stop_at_it(out):
    manifest = analysis.load_manifest(out)
    cfg = manifest["points"][0]["config"]
    frame = plots.snapshot_data(out, manifest, 0, 0)
    _, traj = analysis.load(out)
    row = traj[(traj["trial"] == 0) & (traj["t_s"] == frame.attrs["t_s"])].iloc[0]
    assert frame.attrs["prey_th"] == row["prey_th_rad"]
    fig = plots.fig_snapshot(cfg, frame)
    want = shapes.outline(cfg, frame.attrs["prey_x"], frame.attrs["prey_y"], frame.attrs["prey_th"])
    overview, zoom = fig.axes[:2]
    body = [p for p in overview.patches if isinstance(p, Polygon) and p.get_zorder() == 2]
    assert len(body) == 1 and np.allclose(body[0].get_xy()[:-1], want, atol=1e-12)
    assert _has(_polygons(zoom), want)
    # no IR ray ends inside the outline (the engine's polygon, not a disc, stops them)
    e = np.roll(want, -1, axis=0) - want
    rays = [ln for ln in zoom.get_lines() if ln.get_linewidth() == 0.8]
    assert rays
    for ln in rays:
        x, y = ln.get_xdata()[-1], ln.get_ydata()[-1]
        depth = (e[:, 0] * (y - want[:, 1]) - e[:, 1] * (x - want[:, 0])) / np.hypot(*e.T)
        assert depth.min() <= 1e-9, (x, y)


def test_the_replay_moves_and_turns_the_outline(out):
    manifest, rob, prey, row = replay._trial_data(out, 0, 0)
    cfg = manifest["points"][0]["config"]
    times = np.sort(rob["t_s"].unique())
    scene = replay._Scene(cfg, rob, prey, row, 0, 0, (640, 360), 1.0)
    assert isinstance(scene.prey_body, Polygon)
    p = prey.set_index("t_s")
    for t in (times[0], times[len(times) // 2], times[-1]):
        scene.draw(t)
        want = shapes.outline(cfg, p.at[t, "prey_x"], p.at[t, "prey_y"], p.at[t, "prey_th_rad"])
        assert np.allclose(scene.prey_body.get_xy()[:-1], want, atol=1e-12)
    assert abs(p["prey_th_rad"].iloc[-1]) > 0.1
    assert scene.prey_body.get_facecolor()[:3] == pytest.approx(to_rgba(style.PREY)[:3])
