"""The engine's stage profile (engine.advance(..., profile=...)): it leaves every result
as it is, counts each step once in the phase it belongs to, and times every stage. And a
worker's own robot rows (engine.Scratch.rows) carry every field. Sensing only what a
state reads (fsm.Tables.near, .peers) changes no result. The garbage collector is held off
around the engine's first call in a process (its compile) and only then."""

from __future__ import annotations

import ast
import gc

import numba
import numpy as np
import pytest
import runs
import thesis_states as TS
from conftest import compose
from numba import njit
from test_determinism import THESIS, trial_arrays

from swarmvec import batch, engine
from swarmvec import state as S


def _run(cfg, trials, profile=None, threads=2, sense_all=False):
    b = batch.make_batch([cfg], trials, 3, record_robots=True)
    if sense_all:  # every state senses everything, as before fsm.Tables.near and .peers
        tb = b.params.tables
        tb = tb._replace(near=np.ones_like(tb.near), peers=np.ones_like(tb.peers))
        b = b._replace(params=b.params._replace(tables=tb))
    if threads > numba.config.NUMBA_NUM_THREADS:  # a failure, not a quiet 1-thread run
        pytest.fail(f"needs {threads} Numba threads (NUMBA_NUM_THREADS): this machine has 2 cores")
    before = numba.get_num_threads()
    numba.set_num_threads(threads)
    try:
        limit = 0
        while not b.state.done.all():
            limit += 700
            engine.advance(b.params, b.state, b.rec, b.point, b.seeds, limit, profile)
    finally:
        numba.set_num_threads(before)
    return b


def test_the_profile_changes_no_result_and_counts_every_step():
    cfg = compose(*THESIS, "recruit=true")
    plain = _run(cfg, 6)
    prof = np.zeros((6, len(engine.PHASES), len(engine.STAGES) + 1), np.int64)
    profiled = _run(cfg, 6, prof)
    for t in range(6):
        got, want = trial_arrays(profiled, t), trial_arrays(plain, t)
        for k in want:
            assert np.ascontiguousarray(got[k]).tobytes() == np.ascontiguousarray(want[k]).tobytes(), (t, k)
    steps = prof[:, :, -1]
    assert np.array_equal(steps.sum(axis=1), profiled.state.step)  # each step in one phase
    search, gathering, pushing = (engine.PHASES.index(p) for p in ("search", "gathering", "pushing"))
    assert steps[:, search].sum() > 0 and steps[:, gathering].sum() > 0 and steps[:, pushing].sum() > 0
    assert profiled.state.entries[:, [TS.S_PUSH, TS.S_PUSH_FLAGGED]].sum() > 0
    cycles = prof[:, :, :-1].sum(axis=(0, 1))
    assert (cycles > 0).all()  # every stage was timed
    # the stages that do the work dominate the bookkeeping one
    assert cycles[engine.STAGES.index("sense")] > cycles[engine.STAGES.index("neighbours")]


def test_the_profile_counts_the_contact_passes_of_every_step():
    """Given a column more, the profile counts the solve's contact passes: at least one a
    step and at most sim.contact_iterations, more while robots push than while they search."""
    cfg = compose(*THESIS, "recruit=true")
    plain = _run(cfg, 4)
    prof = np.zeros((4, len(engine.PHASES), len(engine.STAGES) + 2), np.int64)
    profiled = _run(cfg, 4, prof)
    assert np.array_equal(profiled.state.step, plain.state.step)  # the same trials
    steps = prof[:, :, len(engine.STAGES)].sum(axis=0)
    passes = prof[:, :, len(engine.STAGES) + 1].sum(axis=0)
    assert steps.sum() == profiled.state.step.sum()
    cap = cfg["sim"]["contact_iterations"]
    assert (steps <= passes).all() and (passes <= cap * steps).all()
    search, pushing = engine.PHASES.index("search"), engine.PHASES.index("pushing")
    assert passes[pushing] / steps[pushing] > passes[search] / steps[search]


@pytest.mark.parametrize("strategy", ["thesis", "stagnation"])
def test_sensing_only_what_a_state_reads_changes_no_result(strategy):
    """fsm.Tables.near: the sense stage skips the IR and bumpers of robots whose state
    reads neither, and fsm.decide senses them for a robot that leaves such a state;
    fsm.Tables.peers: the camera tells a robot whose state reads nothing else of other
    robots only whether a leader is in view. The trials must be the same, bit for bit, as
    with every robot sensing everything every step."""
    cfg = compose(*THESIS, "recruit=true", f"strategy={strategy}")
    lazy, full = _run(cfg, 8), _run(cfg, 8, sense_all=True)
    for t in range(8):
        got, want = trial_arrays(lazy, t), trial_arrays(full, t)
        for k in want:
            assert np.ascontiguousarray(got[k]).tobytes() == np.ascontiguousarray(want[k]).tobytes(), (t, k)
    near = lazy.params.tables.near[0]
    skipped = lazy.state.occupancy[:, ~near].sum()  # robot-steps that did not sense the IR
    # robots that left such a state (and sensed in fsm.decide): entries less those still in one
    left = lazy.state.entries[:, ~near].sum() - 5 * 8
    assert skipped > 0.15 * lazy.state.occupancy.sum() and left > 20, (skipped, left)
    lean = lazy.params.tables.peers[0]
    assert lazy.state.occupancy[:, ~lean].sum() > 0.1 * lazy.state.occupancy.sum()


@njit
def _copy_robots(dst, src):
    S.copy_robots(dst, src)


def test_a_workers_robot_rows_take_every_field():
    """engine._work runs a trial in its worker's own robot rows (state.robot_rows) and
    copies them back at the end: every field of state.Robots must make the round trip."""
    src = S.robot_rows(7)
    for k, a in enumerate(src):
        a[:] = (np.arange(7) + 3 * k + 1) % 120  # nonzero, and not the same in every field
    dst = S.robot_rows(7)
    _copy_robots(dst, src)
    for name, a, b in zip(S.Robots._fields, dst, src):
        assert a.dtype == b.dtype and np.array_equal(a, b), name
        assert a.dtype == getattr(S.allocate(1, 7, 1), name).dtype, name


def _arrays(tree):
    if isinstance(tree, np.ndarray):
        return [tree]
    return [a for v in tree for a in _arrays(v)] if isinstance(tree, tuple) else []


def _lines(a):
    start = a.ctypes.data // engine.LINE
    return set(range(start, (a.ctypes.data + max(a.nbytes, 1) - 1) // engine.LINE + 1))


def test_two_workers_scratch_share_no_cache_line_in_a_run(monkeypatch):
    """In a run of several chunks on two threads, the two workers' Scratch of each chunk
    share no line pair. (Allocated as separate arrays, on 5168e85, they shared 89 in this
    run: NumPy's cache of small blocks hands one chunk's freed arrays of either thread to
    the next chunk's workers, interleaved; the threads then slowed each other by a fifth.)"""
    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.fail("needs 2 Numba threads (NUMBA_NUM_THREADS): this machine has 2 cores")
    chunks = []
    scratch, advance = engine.scratch, batch.advance

    def recorded(*a):
        sc = scratch(*a)
        chunks[-1].append(set().union(*map(_lines, _arrays(sc))))  # no reference kept
        return sc

    def chunk(*a):
        chunks.append([])
        return advance(*a)

    monkeypatch.setattr(engine, "scratch", recorded)
    monkeypatch.setattr(batch, "advance", chunk)
    numba.set_num_threads(2)
    try:
        batch.run(batch.make_batch([compose(f"prey_mass={m}") for m in (3, 4.5)], 8, 0))
    finally:
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    two = [c for c in chunks if len(c) == 2]
    assert len(two) >= 10
    assert sum(len(a & b) for a, b in two) == 0


@pytest.mark.parametrize("scenario", ["thesis", "obstacles", "polygon"])
def test_a_workers_scratch_shares_no_cache_line_with_another_workers(scenario):
    """Every worker writes its Scratch every step: no line pair (engine.LINE) may hold
    bytes of two workers' arrays, nor of two arrays of one worker (so no allocation
    placed between them can land there). The arrays keep what engine._work was compiled
    for (dtype, shape, C order, alignment, writeable) and their contents."""
    b = batch.make_batch([compose(f"scenario={scenario}")], 2, 0)
    plain = [engine._scratch_arrays(b.params, 5, 4) for _ in range(3)]  # as allocated
    workers = [engine._private(sc) for sc in plain]
    assert type(engine.scratch(b.params, 5, 4)) is engine.Scratch
    seen = set()
    for sc, src in zip(workers, plain):
        arrays = _arrays(sc)
        assert len(arrays) == len(_arrays(src)) > 30
        for a, p in zip(arrays, _arrays(src)):
            assert (type(a), a.dtype, a.shape) == (type(p), p.dtype, p.shape)
            assert a.flags.c_contiguous and a.flags.aligned and a.flags.writeable
            assert a.ctypes.data % engine.LINE == 0
            assert np.array_equal(a.view(np.uint8), p.view(np.uint8))
            lines = _lines(a)
            assert not lines & seen
            seen |= lines
    assert type(workers[0].rows) is S.Robots and type(workers[0].contacts) is tuple


# ---- the collector held off while the engine compiles --------------------------------------


def test_collector_held_turns_the_collector_off_inside_and_back_on_after_even_on_error():
    assert gc.isenabled()
    with engine.collector_held():
        assert not gc.isenabled()
    assert gc.isenabled()
    with pytest.raises(RuntimeError), engine.collector_held():
        raise RuntimeError("in the compile")
    assert gc.isenabled()
    with engine.collector_held(False):
        assert gc.isenabled()
    gc.disable()  # off already (the command's imports): left off
    try:
        with engine.collector_held():
            pass
        assert not gc.isenabled()
    finally:
        gc.enable()


FIRST_CALL_PROBE = """
from swarmvec import batch, engine
from swarmvec.config import compose_one
held = []
real = engine.collector_held
def probe(hold=True):
    held.append(hold)
    return real(hold)
engine.collector_held = probe
for _ in range(2):
    batch.run(batch.make_batch([compose_one(["sim.max_steps=2"])], 1, 0))
print(held)
"""


def test_only_the_engines_first_call_in_a_process_holds_the_collector():
    p = runs.python(FIRST_CALL_PROBE)
    assert p.returncode == 0, p.stderr
    held = ast.literal_eval(p.stdout.strip().splitlines()[-1])  # one entry per engine call
    assert held[0] is True and len(held) >= 2 and not any(held[1:])


ALLOCATION_PROBE = """
import os
os.environ["NUMBA_NRT_STATS"] = "1"  # read when Numba is imported
from numba.core.runtime import rtsys
from swarmvec import batch, config
cfgs = [p.config for p in config.expand(["prey_mass=3,4.5", "recruit=on,off"]).points]
b = batch.make_batch(cfgs, 3, 0)
batch.advance(b.params, b.state, b.rec, b.point, b.seeds, 1)
out = []
for limit in (11, 3001):
    s0 = rtsys.get_allocation_stats()
    batch.advance(b.params, b.state, b.rec, b.point, b.seeds, limit)
    s1 = rtsys.get_allocation_stats()
    out.append((s1.alloc - s0.alloc, s1.mi_alloc - s0.mi_alloc))
# the counter's control: a kernel that allocates one array
import numpy as np
from numba import njit
one = njit(lambda n: np.empty(n))
one(3)
s0 = rtsys.get_allocation_stats()
one(3)
s1 = rtsys.get_allocation_stats()
out.append((s1.alloc - s0.alloc, s1.mi_alloc - s0.mi_alloc))
print(out, int(b.state.step.sum()))
"""


def test_the_engine_allocates_nothing_per_step():
    # the engine runs without reference counting (jitflags.py): an allocation in a kernel
    # it calls would never be freed. Neither ten steps nor three thousand allocate anything
    # (the workers' Scratch is made by NumPy before each call), while the same counter sees
    # the one array a kernel allocates
    p = runs.python(ALLOCATION_PROBE)
    assert p.returncode == 0, p.stderr
    out, steps = p.stdout.strip().splitlines()[-1].rsplit(" ", 1)
    short, long, control = ast.literal_eval(out)
    assert int(steps) > 12 * 2000  # the long call ran the trials on
    assert control == (1, 1), control
    assert short == long == (0, 0), (short, long)
