"""The engine against the engine it was restructured from (revision.BASELINE_REV: the
monolithic `_trial`, same physics), imported beside it from git: every trial of a mixed
batch ends in the same State and Records, bit for bit, on 1 and 2 threads and in chunks.
A deliberate change of behaviour has to move BASELINE_REV to a commit that has it."""

from __future__ import annotations

import copy

import numba
import numpy as np
import pytest
import thesis_states as TS
from conftest import compose
from test_determinism import POINTS, batch_ids, trial_arrays

from swarmvec import batch, revision

pytestmark = pytest.mark.slow
SEED = 5


@pytest.fixture(scope="module")
def old():
    return revision.load()


def for_old(cfgs: list[dict], names: list[str]) -> list[dict]:
    """The configs as the baseline engine reads them: it names its strategy in
    controller.strategy (this engine reads the strategy file, cfg["strategy"])."""
    out = []
    for c, name in zip(cfgs, names):
        c = copy.deepcopy(c)
        c["controller"]["strategy"] = name
        out.append(c)
    return out


def same(got: np.ndarray, want: np.ndarray, name: str) -> bool:
    """Equal bit for bit; the baseline engine counted entries and occupancy over its fixed
    ten states, this one over the strategy's own (random_walk: two), the rest being zero."""
    if name.split(".")[-1] in ("entries", "occupancy") and want.shape[-1] > got.shape[-1]:
        k = got.shape[-1]
        return not want[..., k:].any() and same(got, np.ascontiguousarray(want[..., :k]), "")
    return np.ascontiguousarray(got).tobytes() == np.ascontiguousarray(want).tobytes()


def _run(make, adv, cfgs, ids, threads, chunk):
    b = make(cfgs, 0, SEED, record_robots=True, trial_ids=ids)
    before = numba.get_num_threads()
    numba.set_num_threads(threads)
    try:
        limit, cap = 0, int(max(c["sim"]["max_steps"] for c in cfgs))
        while not b.state.done.all():
            limit = min(limit + chunk, cap)
            adv(b.params, b.state, b.rec, b.point, b.seeds, limit)
    finally:
        numba.set_num_threads(before)
    return b


@pytest.mark.parametrize("threads,chunk", [(1, 10_000), (2, 10_000), (2, 333)])
def test_same_trials_as_the_baseline_engine(old, threads, chunk):
    if threads > numba.config.NUMBA_NUM_THREADS:
        pytest.fail(f"needs {threads} Numba threads; NUMBA_NUM_THREADS={numba.config.NUMBA_NUM_THREADS}")
    cfgs = [compose(*p) for p in POINTS]
    ids = batch_ids()
    new = _run(batch.make_batch, batch.advance, cfgs, ids, threads, chunk)
    names = ["random_walk" if "strategy=random_walk" in p else "thesis" for p in POINTS]
    ref = _run(old.batch.make_batch, old.engine.advance, for_old(cfgs, names), ids, threads, chunk)
    assert new.state.entries[:, TS.S_PUSH].sum() > 0  # robots pushed: the comparison is not idle
    for t in range(len(ids)):
        got, want = trial_arrays(new, t), trial_arrays(ref, t)
        for k in want:
            assert same(got[k], want[k], k), (t, k)


def test_the_default_sweep_is_unchanged(old):
    """prey_mass=3,4.5 x recruit=on,off, full-length trials (the calibrated scenario, up to
    50,000 steps), 3 trials per point: every State field equal."""
    cfgs = [compose(f"prey_mass={m}", f"recruit={r}") for m in (3, 4.5) for r in ("true", "false")]
    new = batch.run(batch.make_batch(cfgs, 3, 0))
    ref = old.batch.make_batch(for_old(cfgs, ["thesis"] * 4), 3, 0)
    while not ref.state.done.all():
        old.engine.advance(
            ref.params, ref.state, ref.rec, ref.point, ref.seeds, int(ref.state.step.max()) + 5000
        )
    assert new.state.transport_step.max() > 0
    got, want = new.state._asdict(), ref.state._asdict()
    for name in want:
        assert same(got[name], want[name], name), name
    got = new.rec._asdict()
    for name, b in ref.rec._asdict().items():  # by name: this engine records more (prey_th)
        assert np.ascontiguousarray(got[name]).tobytes() == np.ascontiguousarray(b).tobytes(), name
