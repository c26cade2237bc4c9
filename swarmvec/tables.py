"""A finished Batch as DataFrames: one row per trial, one per recorded sample, and (with
record=robots) one per robot per sample. Arrow-friendly dtypes throughout: bool,
float64, int64 and strings; units in the names of the columns this module chooses.

Per-trial metrics come from the engine's per-step counters (State), not from the
decimated samples.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from . import camera
from .batch import Batch
from .columns import OCC_PREFIX, WALL_TOUCH_M
from .metrics import STATUS_NONFINITE, STATUS_OK

STATUS_NAMES = {STATUS_OK: "ok", STATUS_NONFINITE: "nonfinite"}
LED_NAMES = {
    camera.LED_OFF: "off",
    camera.LED_WHITE: "white",
    camera.LED_PURPLE: "purple",
    camera.LED_RECRUITER: "recruiter",
    camera.LED_FLAGGED: "flagged",
}


def occ_columns(b: Batch) -> list[str]:
    """trials.parquet's last columns: the fraction of robot-steps in each state of the
    batch's strategies (occ_<state>), states in the order of the strategy files, those of
    later points' strategies after (a state a trial's strategy lacks reads 0)."""
    names = []
    for st in b.strategies:
        names += [n for n in st.names if n not in names]
    return [f"{OCC_PREFIX}{n}" for n in names]


def error_text(status: int, steps: int, dt: float) -> str:
    """Why a trial stopped early, for a human reading trials.parquet ("" when it did not)."""
    at = f"at step {steps} (t = {steps * dt:.2f} s)"
    if status == STATUS_OK:
        return ""
    if status == STATUS_NONFINITE:
        return (
            f"non-finite state: a robot's or the prey's position or heading became NaN or "
            f"infinite {at}; the trial was stopped there, the other trials ran on"
        )
    return f"stopped with engine status {status} {at}"


_LATE_ERROR = (
    "non-finite velocity or path length at the end of the trial (an infinite speed is "
    "not caught by the engine's position check, which the arena clamp keeps finite); "
    "the trial ran to its end and its metrics are not to be trusted"
)


def _nonfinite_left(st) -> np.ndarray:
    """Trials the engine let finish with a non-finite velocity or metric (its own check
    covers positions and headings)."""
    active = np.arange(st.x.shape[1])[None, :] < st.n_active[:, None]
    robots = ~(np.isfinite(st.speed) & np.isfinite(st.lat_speed) & np.isfinite(st.yaw_rate)) & active
    return robots.any(axis=1) | ~(np.isfinite(st.prey_vx) & np.isfinite(st.prey_vy) & np.isfinite(st.path_m))


def grid_frame(grids: list[dict]) -> pd.DataFrame:
    """One row per grid point (index = point id), one column per grid column, with the
    dtypes pandas infers from the values (bool, float64, int64, str)."""
    g = pd.DataFrame(grids)
    g.index.name = "point"
    return g


def _per_trial(grid: pd.DataFrame, point: np.ndarray) -> dict:
    """The grid columns of the rows `point` (indices into `grid`), each with its dtype."""
    return {c: grid[c].array.take(point) for c in grid.columns}


def _points(b: Batch, idx: np.ndarray) -> np.ndarray:
    """The POINT records of the rows `idx` (a plain structured array: a recarray's field
    access is slow)."""
    return np.asarray(b.params.point)[idx]


def _sample_clock(b: Batch, point: np.ndarray):
    """(record_every, dt_s) of each of the grid points `point`: the fields first, then the
    rows (a record is ~0.7 kB; a sample table has a row per 0.1 s of every trial)."""
    sim = np.asarray(b.params.point)["sim"]
    return sim["record_every"][point], sim["dt_s"][point]


def trials(b: Batch, grid: pd.DataFrame) -> pd.DataFrame:
    """One row per trial of the finished batch `b`."""
    st, pt = b.state, _points(b, b.point)
    sim, arena = pt["sim"], pt["arena"]
    dt = sim["dt_s"]
    steps = st.step.astype(np.int64)
    reached = st.transport_step >= 0
    t_transport = np.where(reached, st.transport_step * dt, np.nan)
    limit = sim["time_limit_s"]
    straight = (
        np.hypot(pt["prey"]["x_m"] - arena["nest_x_m"], pt["prey"]["y_m"] - arena["nest_y_m"])
        - sim["success_dist_m"]
    )
    steps_f = np.maximum(steps, 1).astype(np.float64)  # a trial has >= 1 step when done
    robot_steps = steps_f * st.n_active
    pusher = b.params.tables.pusher[b.point]  # (n_trials, n_states)
    n_states = st.occupancy.shape[1]
    recruiting = (
        np.stack([np.pad(s.recruiting, (0, n_states - s.n_states)) for s in b.strategies])[b.point]
        if len(b.strategies)
        else np.zeros((0, n_states), bool)
    )
    late = (st.status == STATUS_OK) & _nonfinite_left(st)
    cols = {
        "point": b.point.astype(np.int64),
        "trial": b.trial.astype(np.int64),
        "seed": b.seeds.astype(np.int64),  # derived seeds are < 2**63 (rng.py)
        **_per_trial(grid, b.point),
    }
    metrics = {
        "success": reached & (t_transport <= limit + 1e-9),
        "transported": reached.copy(),
        "transport_time_s": t_transport,
        "time_limit_s": limit,
        "path_length_m": st.path_m.astype(np.float64),
        "path_efficiency": st.path_m / straight,
        "steps": steps,
        "sim_time_s": steps * dt,
        "first_discovery_s": np.where(st.first_seen_step >= 0, st.first_seen_step * dt, np.nan),
        "recruitments": (st.entries * recruiting).sum(axis=1).astype(np.int64),
        "mean_pushers": (st.occupancy * pusher).sum(axis=1) / steps_f,
        "final_nest_dist_m": np.hypot(st.prey_x - arena["nest_x_m"], st.prey_y - arena["nest_y_m"]),
        "wall_touched": st.wall_gap_m <= WALL_TOUCH_M,
        "wall_gap_min_m": st.wall_gap_m.astype(np.float64),
        "line_dev_max_m": st.line_dev_m.astype(np.float64),
        "status": [
            STATUS_NAMES.get(int(s), str(int(s))) if not v else STATUS_NAMES[STATUS_NONFINITE]
            for s, v in zip(st.status, late)
        ],
        "error": [
            error_text(int(s), int(k), float(d)) if not v else _LATE_ERROR
            for s, k, d, v in zip(st.status, steps, dt, late)
        ],
    }
    # occupancy[:, k] is state k of each trial's own strategy: gather it by name
    for name in occ_columns(b):
        state = name[len(OCC_PREFIX) :]
        k = np.array([s.names.index(state) if state in s.names else -1 for s in b.strategies])[b.point]
        got = np.take_along_axis(st.occupancy, np.maximum(k, 0)[:, None], axis=1)[:, 0]
        metrics[name] = np.where(k >= 0, got, 0) / robot_steps
    return pd.DataFrame({**cols, **metrics})


def _samples(b: Batch):
    """(trial index, sample index, t_s) of every recorded sample inside its trial, in
    trial then sample order: samples 0..step // record_every of each trial (the ones the
    engine wrote), less any that are not finite (a trial stopped for a non-finite state)."""
    every, _ = _sample_clock(b, b.point)
    n_k = np.minimum(b.state.step // every + 1, b.rec.prey_x.shape[1])
    ti = np.repeat(np.arange(len(n_k)), n_k)
    ki = np.arange(len(ti)) - np.repeat(np.cumsum(n_k) - n_k, n_k)
    keep = np.isfinite(b.rec.prey_x[ti, ki])
    ti, ki = ti[keep], ki[keep]
    every, dt = _sample_clock(b, b.point[ti])
    return ti, ki, ki * every * dt


def trajectories(b: Batch, grid: pd.DataFrame) -> pd.DataFrame:
    """Long format: one row per recorded prey sample (sample k at t = k * record_every_s)."""
    ti, ki, t_s = _samples(b)
    rec = b.rec
    return pd.DataFrame(
        {
            "point": b.point[ti].astype(np.int64),
            "trial": b.trial[ti].astype(np.int64),
            **_per_trial(grid, b.point[ti]),
            "t_s": t_s,
            "prey_x": rec.prey_x[ti, ki],
            "prey_y": rec.prey_y[ti, ki],
            "prey_th_rad": rec.prey_th[ti, ki],
            "prey_speed": rec.prey_speed[ti, ki],
            "pushers": rec.pushers[ti, ki].astype(np.int64),
        }
    )


def robots(b: Batch) -> pd.DataFrame:
    """Long format: one row per robot per recorded sample (needs record=robots)."""
    rec = b.rec
    if rec.robot_x.shape[1] == 0:
        raise ValueError("the batch was run without robot records (record=robots)")
    n_rob = rec.robot_x.shape[2]
    valid = np.isfinite(rec.prey_x)[:, :, None] & (
        np.arange(n_rob)[None, None, :] < b.state.n_active[:, None, None]
    )
    ti, ki, ri = np.nonzero(valid)
    every, dt = _sample_clock(b, b.point[ti])
    n_states = b.state.occupancy.shape[1]
    state_names = np.array(
        [list(s.names) + [""] * (n_states - s.n_states) for s in b.strategies], dtype=object
    )
    led_names = np.array([LED_NAMES[k] for k in range(camera.N_LED)], dtype=object)
    return pd.DataFrame(
        {
            "point": b.point[ti].astype(np.int64),
            "trial": b.trial[ti].astype(np.int64),
            "t_s": ki * every * dt,
            "robot": ri.astype(np.int64),
            "x_m": rec.robot_x[ti, ki, ri].astype(np.float64),
            "y_m": rec.robot_y[ti, ki, ri].astype(np.float64),
            "phi_rad": rec.robot_phi[ti, ki, ri].astype(np.float64),
            "state": state_names[b.point[ti], rec.robot_state[ti, ki, ri]],
            "led": led_names[rec.robot_led[ti, ki, ri]],
        }
    )


def frames(b: Batch, grids: list[dict]) -> dict[str, pd.DataFrame]:
    """All tables of a finished batch; `grids[g]` maps grid column -> value at point g."""
    grid = grid_frame(grids)
    out = {"trials": trials(b, grid), "trajectories": trajectories(b, grid)}
    if b.rec.robot_x.shape[1] > 0:
        out["robots"] = robots(b)
    return out
