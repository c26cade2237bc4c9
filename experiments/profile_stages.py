"""Where a robot-step's time goes: the engine's stages in each phase of a trial, over the
default sweep's real trial mix, beside the bench's search phase.

    python experiments/profile_stages.py [--trials 50] [--threads 1] [--rounds 7]

Runs prey_mass=3,4.5 x recruit=on,off (`--trials` per point, master seed 0) with the
engine's stage profile (engine.advance(..., profile=...): CPU cycles per stage, per trial
phase: search, gathering = the prey found but nobody pushing, pushing, near_wall = the
prey within two robot diameters of a wall), and prints ns per robot-step per stage
(cycles converted at the measured cycle-counter rate) and the contact solve's passes a step
(its early stop against the cap, sim.contact_iterations). Then the target of issue 15: the
real mix's cost per robot-step against the bench's (256 trials x 2000 steps from t = 0,
the search phase), both as CPU time of plain (unprofiled) runs on one thread, advanced in
turns of 50 steps (`interleaved`), for `--rounds` rounds: the median of the rounds' ratios.
"""

from __future__ import annotations

import time

import numba
import numpy as np
from numba import njit

from swarmvec import batch, bench, cli, config, engine


@njit
def _cycles():
    return engine._cycles()


def cycles_per_ns() -> float:
    _cycles()
    c0, t0 = _cycles(), time.perf_counter()
    time.sleep(0.3)
    return (_cycles() - c0) / ((time.perf_counter() - t0) * 1e9)


def sweep_configs():
    return [p.config for p in config.expand(["prey_mass=3,4.5", "recruit=on,off"]).points]


def profile(cfgs, trials: int) -> tuple[np.ndarray, batch.Batch]:
    b = batch.make_batch(cfgs, trials, 0)
    # each stage's cycles, the steps, the contact passes (engine.advance)
    prof = np.zeros((len(b.point), len(engine.PHASES), len(engine.STAGES) + 2), np.int64)
    limit = 0
    while not b.state.done.all():
        limit += 1000
        engine.advance(b.params, b.state, b.rec, b.point, b.seeds, limit, prof)
    return prof, b


def cpu_per_robot_step(cfgs, trials: int, steps: int | None = None) -> float:
    """CPU s per robot-step of a plain run (to the end, or `steps` steps)."""
    b = batch.make_batch(cfgs, trials, 0)
    c0 = time.process_time()
    if steps is None:
        batch.run(b, chunk_steps=1000)
    else:
        batch.advance(b.params, b.state, b.rec, b.point, b.seeds, steps)
    return (time.process_time() - c0) / float((b.state.step * b.state.n_active).sum())


def _robot_steps(b) -> float:
    return float((b.state.step.astype(np.int64) * b.state.n_active).sum())


def interleaved(mix_cfgs, trials: int, bench_cfgs, slice_steps: int = 50) -> tuple[float, float]:
    """(bench search phase, mix) CPU s per robot-step of plain runs advanced in turns of
    `slice_steps` steps (10-30 ms each): the mix (`trials` per point) from start to end, and
    beside it the bench's 256 trials x 2000 steps from t = 0, begun anew each time they end.
    The host's speed drifts over seconds by up to a third on this machine; in turns this
    short the drift falls on both alike (run one after the other, the two's ratio spread
    0.88-1.65 for the same code)."""
    mix = batch.make_batch(mix_cfgs, trials, 0)
    cap = int(mix.params.point["sim"]["max_steps"].max())
    search = batch.make_batch(bench_cfgs, 256, 0)
    s_cpu = m_cpu = s_steps = 0.0
    s_limit = m_limit = 0
    while not mix.state.done.all():
        if s_limit >= 2000:
            s_steps += _robot_steps(search)
            search = batch.make_batch(bench_cfgs, 256, 0)
            s_limit = 0
        s_limit += slice_steps
        c0 = time.process_time()
        batch.advance(search.params, search.state, search.rec, search.point, search.seeds, s_limit)
        c1 = time.process_time()
        m_limit = min(m_limit + 2 * slice_steps, cap)
        batch.advance(mix.params, mix.state, mix.rec, mix.point, mix.seeds, m_limit)
        c2 = time.process_time()
        s_cpu += c1 - c0
        m_cpu += c2 - c1
    s_steps += _robot_steps(search)
    return s_cpu / s_steps, m_cpu / _robot_steps(mix)


def main(argv=None) -> int:
    ap = cli.ScriptParser(__file__, description=__doc__.split("\n\n")[0])
    ap.add_argument("--trials", type=cli.whole(1), default=50)
    ap.add_argument("--threads", type=cli.threads(), default=1)
    ap.add_argument(
        "--rounds", type=cli.whole(1), default=7, help="interleaved runs of the mix and the search phase"
    )
    ap.add_argument("--no-stages", action="store_true", help="only the mix / search ratio")
    a = ap.parse_args(argv)
    numba.set_num_threads(a.threads)
    cfgs = sweep_configs()
    if not a.no_stages:
        stages(cfgs, a.trials, a.threads)
    ratio(cfgs, a.trials, a.rounds)
    return 0


def stages(cfgs, trials: int, threads: int) -> None:
    rate = cycles_per_ns()
    profile(cfgs, 1)  # compile / load, untimed
    prof, b = profile(cfgs, trials)
    n_rob = b.state.n_active.astype(np.int64)
    k_steps = len(engine.STAGES)
    steps = prof[:, :, k_steps].sum(axis=0)  # per phase
    passes = prof[:, :, k_steps + 1].sum(axis=0)
    robot_steps = (prof[:, :, k_steps] * n_rob[:, None]).sum(axis=0)
    cyc = (prof[:, :, :k_steps]).sum(axis=0)  # (phase, stage)
    cap = int(b.params.point["sim"]["contact_iterations"].max())
    total = robot_steps.sum()
    print(
        f"default sweep, {len(b.point)} trials, {total / 1e6:.1f} M robot-steps; ns per robot-step "
        f"(cycle counter {rate:.2f} GHz), {threads} thread(s)"
    )
    print(
        f"{'phase':>10} {'share':>6} "
        + " ".join(f"{s:>10}" for s in engine.STAGES)
        + f" {'total':>8}  contact passes a step (at the cap of {cap})"
    )
    for k, ph in enumerate(engine.PHASES):
        if robot_steps[k] == 0:
            continue
        per = cyc[k] / robot_steps[k] / rate
        print(
            f"{ph:>10} {robot_steps[k] / total:6.1%} "
            + " ".join(f"{v:10.1f}" for v in per)
            + f" {per.sum():8.1f}  {passes[k] / steps[k]:.2f}"
        )
    per = cyc.sum(axis=0) / total / rate
    print(
        f"{'all':>10} {1:6.0%} "
        + " ".join(f"{v:10.1f}" for v in per)
        + f" {per.sum():8.1f}  {passes.sum() / steps.sum():.2f}"
    )


def ratio(cfgs, trials: int, rounds: int) -> None:
    bench_cfg = bench.scenario_configs(2000)
    cpu_per_robot_step(bench_cfg, 4, 10)  # compile / load
    ratios, searches, mixes = [], [], []
    for _ in range(rounds):
        s, m = interleaved(cfgs, trials, bench_cfg)
        searches.append(s)
        mixes.append(m)
        ratios.append(m / s)
    print(
        f"\nplain runs in turns of 50 steps, CPU time per robot-step, {rounds} rounds (medians): bench "
        f"search phase {np.median(searches) * 1e9:.0f} ns, "
        f"default sweep's mix {np.median(mixes) * 1e9:.0f} ns: "
        f"mix / search = {np.median(ratios):.2f} (rounds {min(ratios):.2f}-{max(ratios):.2f})"
    )


if __name__ == "__main__":
    raise SystemExit(main())
