"""A trial is fully determined by (its config, its seed): bit-identical alone or inside a
batch of 64 mixed grid points, on 1 or 2 Numba threads, in one chunk of steps or many."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numba
import numpy as np
import pytest
import thesis_states as TS
from conftest import compose

import swarmvec
from swarmvec import batch

MASTER_SEED = 11
RW = ("sim.max_steps=1500", "strategy=random_walk")
# the thesis controller with the prey just beside the start box, so that in a short run
# robots find it, circle, wait, recruit and push (its rim is 1.2 m from the box's edge)
THESIS = ("sim.max_steps=3000", "prey.x_m=8.4", "prey.y_m=3.0", "controller.recruitment.wait_timeout_s=5")
POINTS = [
    RW,
    RW + ("prey_mass=4.5",),
    RW + ("n_robots=8",),  # wider robot arrays than the 5-robot trials
    THESIS + ("recruit=true",),
    THESIS + ("recruit=false", "prey_mass=4.5"),
]
# (grid point, trial index) of the trials checked alone
TARGETS = [(0, 5), (2, 1), (3, 2), (3, 9), (4, 7)]


def batch_ids() -> np.ndarray:
    """64 (point, trial) pairs, every point mixed in, shuffled; all TARGETS included."""
    pairs = [(g, k) for k in range(13) for g in range(len(POINTS))]
    pairs = [p for p in pairs if p not in TARGETS][: 64 - len(TARGETS)] + TARGETS
    order = np.random.default_rng(3).permutation(len(pairs))
    return np.array([pairs[i] for i in order], dtype=np.int64)


def run(cfgs, ids, threads=None, chunk_steps=2500) -> batch.Batch:
    b = batch.make_batch(cfgs, 0, MASTER_SEED, record_robots=True, trial_ids=ids)
    before = numba.get_num_threads()
    if threads is not None:
        numba.set_num_threads(threads)
    try:
        batch.run(b, chunk_steps=chunk_steps)
    finally:
        numba.set_num_threads(before)
    return b


def trial_arrays(b: batch.Batch, t: int) -> dict:
    """Every State and Records field of trial t, robots cut to the trial's own."""
    n = int(b.state.n_active[t])
    out = {}
    # the trial's own strategy's states (a batch of several pads its tables to the widest);
    # an older engine's batch (test_revision) has no strategies
    sts = getattr(b, "strategies", ())
    k = sts[b.point[t]].n_states if sts else None
    for name in type(b.state)._fields:
        a = getattr(b.state, name)[t]
        if name in ("entries", "occupancy"):
            assert k is None or not a[k:].any(), (name, "a padding state was counted")
            out["state." + name] = a[:k]
            continue
        out["state." + name] = a[:n] if (a.ndim == 1 and a.shape[0] == b.state.x.shape[1]) else a
    for name in type(b.rec)._fields:  # an older engine's own (test_revision)
        a = getattr(b.rec, name)[t]
        out["rec." + name] = a[..., :n] if a.ndim == 2 else a
    return out


def assert_identical(got: dict, want: dict, where: str):
    assert got.keys() == want.keys()
    for k in want:
        g, w = np.ascontiguousarray(got[k]), np.ascontiguousarray(want[k])
        if k.startswith("rec.") and g.shape[0] > w.shape[0]:
            # a batch with a longer step cap keeps more samples; the extra ones stay as
            # allocated (NaN or 0)
            extra = g[w.shape[0] :]
            blank = (np.isnan(extra) | (extra == 0)) if extra.dtype.kind == "f" else extra == 0
            assert blank.all(), (where, k)
            g = g[: w.shape[0]]
        assert g.dtype == w.dtype and g.shape == w.shape, (where, k, g.shape, w.shape)
        if g.tobytes() != w.tobytes():
            bad = np.argwhere(~((g == w) | (np.isnan(g) & np.isnan(w)) if g.dtype.kind == "f" else g == w))
            pytest.fail(f"{where}: {k} differs at {bad[:5].tolist()} ({bad.shape[0]} entries)")


@pytest.fixture(scope="module")
def cfgs():
    return [compose(*p) for p in POINTS]


@pytest.fixture(scope="module")
def big(cfgs):
    """The 64-trial batch, on the default number of threads."""
    ids = batch_ids()
    return ids, run(cfgs, ids)


def test_the_batch_exercises_the_engine(big):
    """Guard against a vacuous comparison: robots moved, the thesis trials went through
    their states, the prey was pushed in some."""
    ids, b = big
    assert b.state.done.all() and (b.state.status == 0).all()
    assert np.all(b.state.step == np.where(ids[:, 0] >= 3, 3000, 1500))
    thesis = ids[:, 0] >= 3
    for s in (TS.S_APPROACH, TS.S_CIRCLE, TS.S_PUSH):
        assert b.state.entries[thesis, s].sum() > 0, TS.STATE_NAMES[s]
    assert b.state.entries[~thesis][:, TS.S_AVOID].sum() > 0
    assert (b.state.path_m[thesis] > 0).any()
    moved = np.hypot(b.rec.robot_x[:, -1] - b.rec.robot_x[:, 0], b.rec.robot_y[:, -1] - b.rec.robot_y[:, 0])
    assert (moved[~thesis][:, :5] > 0.5).mean() > 0.5


@pytest.mark.parametrize("target", TARGETS)
def test_trial_alone_equals_trial_in_a_mixed_batch(cfgs, big, target):
    ids, b = big
    g, k = target
    alone = run([cfgs[g]], np.array([[0, k]]))
    t = int(np.flatnonzero((ids[:, 0] == g) & (ids[:, 1] == k))[0])
    assert_identical(trial_arrays(b, t), trial_arrays(alone, 0), f"trial {target}")
    # the batch's robot columns beyond this trial's swarm were never touched
    n = int(b.state.n_active[t])
    init = batch.make_batch(cfgs, 0, MASTER_SEED, trial_ids=ids).state
    for name in ("x", "y", "phi", "speed", "fsm_state", "led"):
        assert np.array_equal(getattr(b.state, name)[t, n:], getattr(init, name)[t, n:]), name


def test_other_seeds_give_other_trials(cfgs):
    a = run([cfgs[0]], np.array([[0, 5]]))
    b = run([cfgs[0]], np.array([[0, 6]]))
    assert not np.array_equal(a.state.x, b.state.x)


def _two_threads():
    if numba.config.NUMBA_NUM_THREADS < 2:  # a failure, not a skip: this machine has 2 cores
        pytest.fail("needs 2 Numba threads (NUMBA_NUM_THREADS)")


def test_one_and_two_threads_agree(cfgs, big):
    _two_threads()
    ids, b = big
    one = run(cfgs, ids, threads=1)
    two = run(cfgs, ids, threads=2)
    for t in range(len(ids)):
        want = trial_arrays(b, t)
        assert_identical(trial_arrays(one, t), want, f"1 thread, trial {t}")
        assert_identical(trial_arrays(two, t), want, f"2 threads, trial {t}")


def test_chunking_does_not_matter(cfgs, big):
    """batch.run stops and resumes the engine every chunk (progress bars, checkpoints)."""
    ids, b = big
    chunked = run(cfgs, ids, chunk_steps=137)
    for t in range(len(ids)):
        assert_identical(trial_arrays(chunked, t), trial_arrays(b, t), f"chunked, trial {t}")


_SUBPROCESS = """
import json, sys
import numpy as np
sys.path.insert(0, {tests!r})
import test_determinism as T
from swarmvec.config import compose_one
ids = T.batch_ids()
b = T.run([compose_one(list(p)) for p in T.POINTS], ids)
arrays = {{f"{{t}}/{{k}}": v for t in range(len(ids)) for k, v in T.trial_arrays(b, t).items()}}
np.savez({out!r}, **arrays)
import numba
print(json.dumps(dict(threads=numba.get_num_threads(), layer=numba.threading_layer())))
"""


@pytest.mark.slow
@pytest.mark.parametrize("n_threads", [1, 2])
def test_fresh_processes_with_1_and_2_threads_agree(big, tmp_path, n_threads):
    """NUMBA_NUM_THREADS fixes the pool at start-up: run the batch in a new process."""
    ids, b = big
    out = tmp_path / "arrays.npz"
    root = str(Path(swarmvec.__file__).resolve().parent.parent)
    env = dict(
        os.environ,
        NUMBA_NUM_THREADS=str(n_threads),
        PYTHONPATH=os.pathsep.join([root, os.environ.get("PYTHONPATH", "")]),
    )
    code = _SUBPROCESS.format(tests=str(Path(__file__).parent), out=str(out))
    proc = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    info = json.loads(proc.stdout.strip().splitlines()[-1])
    assert info["threads"] == n_threads
    got = np.load(out)
    for t in range(len(ids)):
        want = trial_arrays(b, t)
        assert_identical(
            {k: got[f"{t}/{k}"] for k in want}, want, f"{n_threads} threads ({info['layer']}), trial {t}"
        )


# ------------------------------------------------------------------ end to end, on the Parquet files

E2E = ["sim.max_steps=3000", "prey.x_m=9.0", "prey.y_m=4.0"]


def _rows(out, table, mass, recruit, trials):
    import pandas as pd

    df = pd.read_parquet(Path(out) / f"{table}.parquet")
    sel = df[(df["prey_mass"] == mass) & (df["recruit"] == recruit) & df["trial"].isin(trials)]
    return sel.drop(columns="point").reset_index(drop=True)


@pytest.fixture(scope="module")
def grid_a(tmp_path_factory):
    out = tmp_path_factory.mktemp("grid_a") / "run"
    swarmvec.run(["prey_mass=3,4.5", "recruit=on,off", *E2E], trials=3, seed=MASTER_SEED, out=out)
    return out


@pytest.mark.parametrize("table", ["trials", "trajectories"])
def test_a_trial_gives_the_same_rows_in_another_grid(grid_a, tmp_path, table):
    """Other batch size (10 vs 3 trials a point), other companions and point order."""
    import pandas as pd

    out = tmp_path / "b"
    swarmvec.run(["recruit=off,on", "prey_mass=4.5,2,3", *E2E], trials=10, seed=MASTER_SEED, out=out)
    for mass, rec in [(4.5, False), (3.0, True)]:
        want = _rows(grid_a, table, mass, rec, [0, 1, 2])
        got = _rows(out, table, mass, rec, [0, 1, 2])
        assert len(want) >= 3
        pd.testing.assert_frame_equal(got[want.columns.tolist()], want, check_exact=True)
    # and alone
    alone = tmp_path / "alone"
    swarmvec.run(["prey_mass=4.5", "recruit=off", *E2E], trials=3, seed=MASTER_SEED, out=alone)
    pd.testing.assert_frame_equal(
        _rows(alone, table, 4.5, False, [0, 1, 2]),
        _rows(grid_a, table, 4.5, False, [0, 1, 2]),
        check_exact=True,
    )


def test_the_written_tables_do_not_depend_on_the_thread_count(grid_a, tmp_path):
    _two_threads()
    import pandas as pd

    before = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        out = tmp_path / "one"
        swarmvec.run(["prey_mass=3,4.5", "recruit=on,off", *E2E], trials=3, seed=MASTER_SEED, out=out)
    finally:
        numba.set_num_threads(before)
    for table in ("trials", "trajectories"):
        pd.testing.assert_frame_equal(
            pd.read_parquet(out / f"{table}.parquet"),
            pd.read_parquet(grid_a / f"{table}.parquet"),
            check_exact=True,
        )


def test_a_trial_is_the_same_in_the_engine_compiled_with_the_obstacles():
    """A batch with no obstacles at any point runs an engine compiled without their code
    (world.obstacles_of, by the type of the Scratch's marker); a batch that also holds an
    obstacles point runs the one with it. The same open-arena trial must come out the same
    from both, and the obstacles must act in the second (a robot's IR sees them)."""
    from swarmvec import engine

    open_ = compose(*THESIS, "recruit=true")
    walls = compose("scenario=obstacles", "sim.max_steps=3000")
    alone = run([open_], np.array([[0, 3], [0, 10]]))
    mixed = run([walls, open_], np.array([[0, 2], [1, 3], [1, 10], [0, 4]]))
    assert engine.scratch(alone.params, 5).obstacles is None
    assert engine.scratch(mixed.params, 5).obstacles is True
    for t in (0, 1):
        assert_identical(trial_arrays(mixed, t + 1), trial_arrays(alone, t), f"open trial {t} by obstacles")
    # two engines were compiled: one whose Scratch marker is None, one whose is a bool
    at = engine.Scratch._fields.index("obstacles")
    kinds = {str(sig[8].types[at]) for sig in engine._work.signatures}
    assert {"none", "bool"} <= kinds, kinds
    # and the obstacles acted: their trials differ from the same config and seeds without them
    plain = run([compose("sim.max_steps=3000"), open_], np.array([[0, 2], [1, 3], [1, 10], [0, 4]]))
    for t in (0, 3):
        assert not np.array_equal(mixed.state.x[t], plain.state.x[t]), t


def test_a_disc_trial_is_the_same_in_the_engine_compiled_with_the_polygon():
    """A batch with no polygon prey runs an engine compiled without the polygon's solver
    (physics.polygon_step, by the contact scratch's type) and geometry (world.polygon_of, by
    the type of the Scratch's outline); a batch that also holds a polygon point runs the one
    with them. The same disc trial must come out the same from both."""
    from swarmvec import engine, physics

    disc = compose(*THESIS, "recruit=true")
    poly = compose("scenario=polygon", *THESIS)
    alone = run([disc], np.array([[0, 3], [0, 10]]))
    mixed = run([poly, disc], np.array([[0, 2], [1, 3], [1, 10], [0, 4]]))
    assert len(engine.scratch(alone.params, 5).contacts) == physics.N_DISC_SCRATCH
    assert len(engine.scratch(mixed.params, 5).contacts) > physics.N_DISC_SCRATCH
    assert engine.scratch(alone.params, 5).poly is None
    assert engine.scratch(mixed.params, 5).poly.shape == (1,)
    # two engines were compiled: one whose outline is None, one whose is a record array
    at = engine.Scratch._fields.index("poly")
    kinds = {type(sig[8].types[at]).__name__ for sig in engine._work.signatures}
    assert {"NoneType", "Array"} <= kinds, kinds
    assert alone.state.entries[:, TS.S_PUSH].min() > 0  # both trials pushed the prey
    for t in (0, 1):
        assert_identical(trial_arrays(mixed, t + 1), trial_arrays(alone, t), f"disc {t} beside a polygon")
    assert (mixed.state.path_m[[0, 3]] > 0.0).all()  # the polygons were pushed: their solver ran
