"""Run a batch: grid-point configs -> Params, trial seeds, initial State -> the engine,
in chunks of steps (for progress and checkpoints) -> per-trial results."""

from __future__ import annotations

from typing import Callable, NamedTuple

import numpy as np

from . import fsm, strategies
from . import params as P
from . import state as S
from .engine import advance
from .rng import derive_trial_seed


def compile_strategies(cfgs: list[dict]) -> list[strategies.Strategy]:
    """Each grid point's strategy file (cfg["strategy"]) compiled for its `recruit`."""
    try:
        return [strategies.compile_strategy(c["strategy"], bool(c["recruit"])) for c in cfgs]
    except strategies.StrategyError as e:
        raise P.ParamError(str(e)) from None


def build_params(cfgs: list[dict], sts: list[strategies.Strategy] | None = None) -> P.Params:
    """Params of a batch: one record (and one set of FSM tables) per grid point; `sts`:
    the points' compiled strategies (compile_strategies), padded here to one state count."""
    points = np.rec.array(np.array([P.build_point(c) for c in cfgs], dtype=P.POINT))
    sts = strategies.pad(compile_strategies(cfgs) if sts is None else sts)
    return P.Params(
        point=points,
        tables=fsm.Tables(
            trans_event=np.stack([s.trans_event for s in sts]),
            trans_next=np.stack([s.trans_next for s in sts]),
            action=np.stack([s.action for s in sts]),
            led=np.stack([s.led for s in sts]),
            timeout_steps=np.stack([s.timeout_steps(pt) for s, pt in zip(sts, points)]),
            enter_flags=np.stack([s.enter_flags for s in sts]),
            pusher=np.stack([s.pusher for s in sts]),
            alpha_source=np.array([s.alpha_source for s in sts], dtype=np.int64),
            needs=np.array([s.needs for s in sts], dtype=np.int64),
            near=np.stack([strategies.senses_near(s) for s in sts]),
            peers=np.stack([strategies.sees_peers(s) for s in sts]),
        ),
    )


class Batch(NamedTuple):
    params: P.Params
    point: np.ndarray  # (n_trials,) grid point index
    trial: np.ndarray  # (n_trials,) index within the grid point
    seeds: np.ndarray  # (n_trials,) uint64
    state: S.State
    rec: S.Records
    strategies: tuple = ()  # (n_points,) strategies.Strategy, unpadded (state names, roles)


def make_batch(
    cfgs: list[dict],
    trials: int,
    master_seed: int,
    record_robots: bool = False,
    trial_ids: np.ndarray | None = None,
) -> Batch:
    """All trials of all grid points, trial k of every point seeded alike (rng.derive_trial_seed)."""
    sts, prm, point, trial, seeds, st = _start(cfgs, trials, master_seed, trial_ids)
    sim = prm.point["sim"]
    n_rec = int(max(sim["max_steps"] // sim["record_every"])) + 1 if len(cfgs) else 1
    rec = S.allocate_records(len(point), n_rec, st.x.shape[1], record_robots)
    return Batch(prm, point, trial, seeds, st, rec, tuple(sts))


def _start(cfgs, trials, master_seed, trial_ids=None):
    """make_batch's strategies, parameters, trial ids and seeds, and the t = 0 state."""
    sts = compile_strategies(cfgs)
    prm = build_params(cfgs, sts)
    if trial_ids is None:
        point = np.repeat(np.arange(len(cfgs)), trials)
        trial = np.tile(np.arange(trials), len(cfgs))
    else:
        point, trial = trial_ids[:, 0].astype(np.int64), trial_ids[:, 1].astype(np.int64)
    seeds = np.array([derive_trial_seed(master_seed, int(k)) for k in trial], dtype=np.uint64)
    n_active = np.array([int(cfgs[g]["n_robots"]) for g in point], dtype=np.int32)
    st = S.initial(prm.point, point, seeds, n_active, prm.tables.action.shape[1] if len(cfgs) else 1)
    return sts, prm, point, trial, seeds, st


def check_start(cfgs: list[dict], trials: int, master_seed: int) -> None:
    """Raise what make_batch would (params.ParamError: a parameter the engine cannot take, a
    swarm that does not fit in its start box) without allocating the records."""
    _start(cfgs, trials, master_seed)


def run(b: Batch, chunk_steps: int = 2500, progress: Callable[[Batch, int], None] | None = None) -> Batch:
    """Advance until every trial is done; `progress(batch, step_limit)` after each chunk."""
    limit = 0
    cap = int(b.params.point["sim"]["max_steps"].max()) if len(b.point) else 0
    while len(b.point) and not b.state.done.all():
        limit = min(limit + chunk_steps, cap)
        advance(b.params, b.state, b.rec, b.point, b.seeds, limit)
        if progress is not None:
            progress(b, limit)
    return b
