"""A polygon prey in the researcher-facing outputs: trajectories' prey_th_rad is the
engine's angle at each sample (a disc's is 0)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

import swarmvec
from swarmvec import batch, config, tables

# the prey beside the start box on a slippery floor: robots find it and turn it within 30 s
NEAR = ["scenario=polygon", "prey_mass=3", "prey.x_m=8.4", "prey.y_m=3.0", "prey.friction_coeff=0.05"]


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
    tr, tj = swarmvec.run(["prey_mass=3", "sim.max_steps=3000", "prey.x_m=8.4", "prey.y_m=3.0"], trials=2)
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
