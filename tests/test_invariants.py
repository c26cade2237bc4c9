"""Physical invariants, property-based (hypothesis) over random start states, parameters
and long-ish runs, checked after every step of the compiled engine: no NaN/inf; robots
and prey inside the arena; no two bodies overlapping by more than 5 % of a robot radius;
the prey does not move without a push. Plus: a contact never creates momentum or kinetic
energy (contacts.solve, without its overlap correction); odometry's error on a straight
run stays within its noise model. And a soak run: 400 short trials written in chunks with flat memory."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import compose
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from swarmvec import batch, contacts, odometry
from swarmvec import params as P
from swarmvec.engine import advance

SETTINGS = dict(deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
STEPS = 500


@st.composite
def scenarios(draw):
    n = draw(st.integers(1, 9))
    x, y = draw(st.floats(1.0, 13.0)), draw(st.floats(1.0, 9.0))
    ov = [
        f"n_robots={n}",
        f"prey_mass={draw(st.sampled_from([0.5, 3.0, 4.5, 20.0]))}",
        f"prey.x_m={x:.3f}",
        f"prey.y_m={y:.3f}",
        f"recruit={draw(st.booleans())}",
        f"sim.max_steps={STEPS}",
        f"strategy={draw(st.sampled_from(['thesis', 'random_walk']))}",
    ]
    if math.hypot(x - 1.2, y - 1.2) < 1.0:
        # a prey starting at the nest is refused (it would arrive at step 1): the nest moves to
        # the far corner, and the prey stays by the near one for the physics there
        ov += ["arena.nest_x_m=12.8", "arena.nest_y_m=8.8"]
    seed = draw(st.integers(0, 2**32))
    kick = draw(st.floats(0.0, 0.6))  # random initial speeds, m/s
    return ov, seed, kick


def _start(ov, seed, kick):
    # every scenario the strategy draws has a start state (<= 9 robots always fit beside the
    # prey in the start box): a failure here is a failure, not a case to skip
    cfg = compose(*ov)
    b = batch.make_batch([cfg], 0, seed, trial_ids=np.array([[0, 0]]))
    r = np.random.default_rng(seed)
    n = int(b.state.n_active[0])
    b.state.speed[0, :n] = r.uniform(-kick, kick, n)
    b.state.yaw_rate[0, :n] = r.uniform(-3, 3, n)
    return cfg, b


def _bodies(b, ph):
    n = int(b.state.n_active[0])
    x = np.append(b.state.x[0, :n], b.state.prey_x[0])
    y = np.append(b.state.y[0, :n], b.state.prey_y[0])
    r = np.append(np.full(n, ph.robot.radius_m), ph.prey.radius_m)
    return n, x, y, r


@pytest.mark.slow
@settings(max_examples=6, **SETTINGS)
@given(scenarios())
def test_every_step_is_finite_inside_the_arena_without_overlap_or_unpushed_prey(sc):
    ov, seed, kick = sc
    cfg, b = _start(ov, seed, kick)
    ph = b.params.point[0]
    rr, pr, W, H = ph.robot.radius_m, ph.prey.radius_m, ph.arena.width_m, ph.arena.height_m
    reach = pr + rr + 0.02  # centre distance below which a robot may touch the prey
    for s in range(1, STEPS + 1):
        n, x, y, r = _bodies(b, ph)
        prey_still = b.state.prey_vx[0] == 0.0 and b.state.prey_vy[0] == 0.0
        d_before = np.hypot(x[:n] - x[n], y[:n] - y[n]).min() if n else np.inf
        p0 = (b.state.prey_x[0], b.state.prey_y[0])
        advance(b.params, b.state, b.rec, b.point, b.seeds, s)
        where = f"{ov} seed={seed} kick={kick} step {s}"
        n, x, y, r = _bodies(b, ph)
        for name in ("x", "y", "phi", "speed", "yaw_rate", "x_est", "y_est", "phi_est"):
            assert np.isfinite(getattr(b.state, name)[0, :n]).all(), (where, name)
        assert np.isfinite(
            [b.state.prey_x[0], b.state.prey_y[0], b.state.prey_vx[0], b.state.prey_vy[0]]
        ).all(), where
        assert b.state.status[0] == 0, where
        assert ((x[:n] >= rr) & (x[:n] <= W - rr) & (y[:n] >= rr) & (y[:n] <= H - rr)).all(), where
        assert pr <= x[n] <= W - pr and pr <= y[n] <= H - pr, where
        d = np.hypot(x[:, None] - x[None, :], y[:, None] - y[None, :])
        overlap = (r[:, None] + r[None, :] - d)[np.triu_indices(n + 1, 1)]
        assert (overlap <= 0.05 * rr).all(), (where, overlap.max())
        d_after = np.hypot(x[:n] - x[n], y[:n] - y[n]).min() if n else np.inf
        if prey_still and min(d_before, d_after) > reach:
            assert b.state.prey_vx[0] == 0.0 and b.state.prey_vy[0] == 0.0, where
            assert (b.state.prey_x[0], b.state.prey_y[0]) == p0, where
        if b.state.done[0]:
            break


@st.composite
def contact_sets(draw):
    n = draw(st.integers(2, 8))
    r = np.random.default_rng(draw(st.integers(0, 2**32)))
    px = r.uniform(-0.3, 0.3, n) + 50.0
    py = r.uniform(-0.3, 0.3, n) + 50.0
    vx = r.normal(0, draw(st.floats(0.01, 3.0)), n)
    vy = r.normal(0, 1.0, n)
    rad = r.uniform(0.05, 0.4, n)
    m = r.uniform(0.1, 10.0, n)
    rest = r.uniform(0.0, 1.0, n)
    walls = draw(st.booleans())
    return px, py, vx, vy, rad, 1.0 / m, rest, walls


@settings(max_examples=60, **SETTINGS)
@given(contact_sets())
def test_a_contact_never_creates_momentum_or_energy(cs):
    px, py, vx, vy, rad, inv_m, rest, walls = cs
    m = 1.0 / inv_m
    size = 50.3 if walls else 1000.0  # with walls, bodies sit at the box's corner
    p0 = np.array([(m * vx).sum(), (m * vy).sum()])
    e0 = 0.5 * (m * (vx**2 + vy**2)).sum()
    vx1, vy1 = vx.copy(), vy.copy()
    # no floor friction and no overlap correction (beta = 0): the bias that pushes overlaps
    # apart is the one term that may add energy, by design (contacts.py)
    contacts.solve_all(
        px,
        py,
        vx1,
        vy1,
        rad,
        inv_m,
        rest,
        len(px),
        size,
        size,
        0.5,
        5,
        0.01,
        0.0,
        0.002,
        0.0,
        0.2,
        np.ones(len(px)),
        np.zeros(len(px)),
        0.0,
    )
    e1 = 0.5 * (m * (vx1**2 + vy1**2)).sum()
    assert e1 <= e0 * (1 + 1e-12) + 1e-15
    if not walls:
        p1 = np.array([(m * vx1).sum(), (m * vy1).sum()])
        assert np.allclose(p1, p0, rtol=1e-12, atol=1e-12 * (np.abs(m * vx).sum() + 1))


@settings(max_examples=20, **SETTINGS)
@given(st.floats(0.02, 0.5), st.integers(100, 5000), st.integers(0, 2**32))
def test_odometry_error_on_a_straight_run_is_within_its_noise_model(v, n, seed):
    cfg = compose()
    ph = P.build_point(cfg)
    sigma, hb, dt = ph.sensors.odometry.wheel_noise_sigma, ph.robot.radius_m, ph.sim.dt_s
    r = np.random.default_rng(seed)
    x = y = phi = 0.0
    for nl, nr in r.standard_normal((n, 2)):
        x, y, phi = odometry.integrate(x, y, phi, v, v, hb, dt, nl, nr, sigma)
    # per step: distance v dt (1 + sigma (nl + nr) / 2), heading v dt sigma (nr - nl) / (2 hb)
    sd_dist = v * dt * sigma * np.sqrt(n / 2)
    sd_phi = v * dt * sigma * np.sqrt(2 * n) / (2 * hb)
    true = v * dt * n
    assert abs(phi) <= 6 * sd_phi + 1e-12
    assert abs(np.hypot(x, y) - true) <= 6 * sd_dist + true * (1 - np.cos(6 * sd_phi)) + 1e-12
    # cross-track: the heading error integrated along the way
    assert abs(y) <= 6 * sd_phi * true + 1e-12
    x0, y0, p0 = 0.0, 0.0, 0.0
    for _ in range(n):
        x0, y0, p0 = odometry.integrate(x0, y0, p0, v, v, hb, dt, 0.0, 0.0, sigma)
    assert p0 == 0.0 and y0 == 0.0 and np.isclose(x0, true, rtol=1e-9)


# ------------------------------------------------------------------ soak


def _rss_mb() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * 4096 / 2**20


@pytest.mark.slow
def test_soak_400_trials_in_chunks_with_flat_memory(tmp_path):
    import pandas as pd

    from swarmvec import api
    from swarmvec.config import expand

    rss = []
    for rep in range(3):
        plan = expand(["sim.max_steps=2000", "prey_mass=3,4.5", "recruit=on,off"])
        s = api.settle(plan, {"trials": 100, "seed": rep, "out": str(tmp_path / f"r{rep}"), "quiet": True})
        api.execute(plan, s, chunk_steps=100, on_chunk=lambda info: rss.append(_rss_mb()))
        t = pd.read_parquet(tmp_path / f"r{rep}" / "trials.parquet")
        assert len(t) == 400 and not t[["point", "trial"]].duplicated().any()
    per = len(rss) // 3
    late = np.array(rss[per:])  # after the first run's warm-up
    slope = np.polyfit(np.arange(len(late)), late, 1)[0]
    assert slope < 0.5, (slope, rss)  # MB per chunk
    assert max(rss[2 * per :]) - max(rss[per : 2 * per]) < 30, rss
