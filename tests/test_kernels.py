"""Every kernel against its slow twin in naive.py, on random inputs."""

from __future__ import annotations

import math

import naive
import numba
import numpy as np
import pytest
import thesis_states as TS
from numba import njit

from swarmvec import (
    behaviours,
    camera,
    config,
    contacts,
    dynamics,
    fsm,
    motors,
    odometry,
    rng,
    sensors,
    strategies,
    world,
)
from swarmvec import vocabulary as V
from swarmvec.obstacles import record

SEEDS = [0, 1, 2]


def motor_consts(g: np.random.Generator) -> tuple:
    """Random but physically plausible (c_t, c_e, R, c_C, c_v, G)."""
    return (
        g.uniform(0.01, 0.1),
        g.uniform(0.01, 0.1),
        g.uniform(1.0, 30.0),
        g.uniform(0.0, 0.01),
        g.uniform(0.0, 1e-4),
        g.uniform(5.0, 50.0),
    )


# ---------------------------------------------------------------------------- motors, eq. 2.2


@pytest.mark.parametrize("seed", SEEDS)
def test_output_torque_matches_eq_2_2(seed):
    g = np.random.default_rng(seed)
    for _ in range(300):
        consts = motor_consts(g)
        volt = g.uniform(-12, 12)
        shaft = 0.0 if g.random() < 0.1 else g.uniform(-400, 400)  # sign(0) = 0
        got = motors.output_torque(volt, shaft, *consts)
        assert got == pytest.approx(naive.output_torque(volt, shaft, *consts), rel=1e-12, abs=1e-15)


def test_output_torque_limits(phys):
    """Stall torque G c_t U / R; no-load shaft speed where tau_g balances the friction."""
    mo = phys.robot.motor
    c = (
        mo.torque_const_nmpa,
        mo.emf_const_vspr,
        mo.resistance_ohm,
        mo.coulomb_nm,
        mo.viscous_nmspr,
        mo.gear_ratio,
    )
    c_t, c_e, r_ohm, c_c, c_v, gear = c
    u = phys.robot.motor.voltage_max_v
    assert motors.output_torque(u, 0.0, *c) == pytest.approx(gear * c_t * u / r_ohm)
    w0 = (c_t / r_ohm * u - c_c) / (c_e * c_t / r_ohm + c_v)
    assert motors.output_torque(u, w0, *c) == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("seed", SEEDS)
def test_wheel_speeds_and_voltages(seed):
    g = np.random.default_rng(seed)
    for _ in range(200):
        v, w, hb = g.uniform(-1, 1), g.uniform(-5, 5), g.uniform(0.05, 0.5)
        assert motors.wheel_speeds(v, w, hb) == pytest.approx(naive.wheel_speeds(v, w, hb), rel=1e-14)
        f, t, um = g.uniform(-1.5, 1.5), g.uniform(-1.5, 1.5), g.uniform(1, 24)
        assert motors.voltages(f, t, um) == pytest.approx(naive.voltages(f, t, um), rel=1e-14)


# ---------------------------------------------------------------------------- dynamics, eq. 2.5/2.6


@pytest.mark.parametrize("seed", SEEDS)
def test_advance_velocity_matches_eq_2_5(seed):
    g = np.random.default_rng(seed)
    for _ in range(300):
        args = (
            g.uniform(-0.8, 0.8),
            g.uniform(-4, 4),
            g.uniform(-12, 12),
            g.uniform(-12, 12),
            g.uniform(0.001, 0.05),
            g.uniform(0.5, 5),
            g.uniform(0.01, 0.2),
            g.uniform(0, 5),
            g.uniform(0, 0.5),
            g.uniform(0.05, 0.3),
            g.uniform(0.02, 0.1),
        ) + motor_consts(g)
        got = dynamics.advance_velocity(*args)
        want = naive.advance_velocity(*args)
        assert got == pytest.approx(want, rel=1e-11, abs=1e-12)


def test_advance_velocity_symmetry(phys):
    """Equal voltages drive straight; opposite voltages turn on the spot."""
    rb, mo = phys.robot, phys.robot.motor
    body = (
        phys.sim.dt_s,
        rb.mass_kg,
        rb.inertia_kgm2,
        rb.lin_damping_nspm,
        rb.rot_damping_nms,
        rb.radius_m,
        rb.wheel_radius_m,
        mo.torque_const_nmpa,
        mo.emf_const_vspr,
        mo.resistance_ohm,
        mo.coulomb_nm,
        mo.viscous_nmspr,
        mo.gear_ratio,
    )
    v, w = dynamics.advance_velocity(0.0, 0.0, 6.0, 6.0, *body)
    assert v > 0 and w == 0.0
    v, w = dynamics.advance_velocity(0.0, 0.0, -6.0, 6.0, *body)
    assert v == 0.0 and w > 0  # right wheel forward: counter-clockwise (eq. 2.3b)


# ---------------------------------------------------------------------------- contacts, eq. 2.7/2.8


def random_bodies(g, n, width, height):
    """n circles crowded near the arena's lower-left corner (contacts with walls and each
    other likely), the last one heavy and large like the prey."""
    rad = np.full(n, 0.2)
    rad[-1] = g.uniform(0.3, 1.0)
    px = g.uniform(0.1, 1.6, n)
    py = g.uniform(0.1, 1.6, n)
    vx = g.uniform(-1, 1, n)
    vy = g.uniform(-1, 1, n)
    inv_m = 1 / g.uniform(1, 5, n)
    rest = g.uniform(0, 1, n)
    return px, py, vx, vy, rad, inv_m, rest


def random_solver_settings(g):
    return dict(
        wall_e=g.uniform(0, 1),
        iters=int(g.integers(1, 12)),
        dt=0.01 * g.uniform(0.5, 5),
        friction_budget=0.0 if g.random() < 0.2 else g.uniform(0, 0.5),
        slop=g.uniform(0, 0.01),
        beta=g.uniform(0, 0.5),
        v_bounce=g.uniform(0, 0.5),
        grip_budget=0.0 if g.random() < 0.2 else g.uniform(0, 0.5),
    )


def headings(g, n):
    """Unit headings of the n - 1 robots (the last body is the prey)."""
    a = g.uniform(-np.pi, np.pi, max(n - 1, 1))
    return np.cos(a), np.sin(a)


@pytest.mark.parametrize("seed", SEEDS)
def test_solve_matches_its_twin(seed):
    g = np.random.default_rng(seed)
    passes = 0
    for _ in range(100):
        n = int(g.integers(1, 8))
        width, height = 3.0, 2.5
        kw = random_solver_settings(g)
        px, py, vx, vy, rad, inv_m, rest = random_bodies(g, n, width, height)
        kvx, kvy = vx.copy(), vy.copy()
        hx, hy = headings(g, n)
        got = contacts.solve_all(
            px,
            py,
            kvx,
            kvy,
            rad,
            inv_m,
            rest,
            n,
            width,
            height,
            kw["wall_e"],
            kw["iters"],
            kw["dt"],
            kw["friction_budget"],
            kw["slop"],
            kw["beta"],
            kw["v_bounce"],
            hx,
            hy,
            kw["grip_budget"],
        )
        rvx, rvy, want = naive.solve(
            px,
            py,
            vx,
            vy,
            rad,
            inv_m,
            rest,
            n,
            width,
            height,
            kw["wall_e"],
            kw["iters"],
            kw["dt"],
            kw["friction_budget"],
            kw["slop"],
            kw["beta"],
            kw["v_bounce"],
            hx,
            hy,
            kw["grip_budget"],
        )
        assert got == want
        np.testing.assert_allclose(kvx, rvx, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(kvy, rvy, rtol=1e-10, atol=1e-12)
        passes += got
    assert passes > 150  # contacts were found and solved, not a run of empty scenes


@pytest.mark.parametrize("seed", SEEDS)
def test_solve_conserves_momentum_and_never_adds_energy(seed):
    """Away from the walls and with no floor friction, contacts exchange momentum only;
    with e <= 1 and no overlap correction (beta = 0) none adds kinetic energy."""
    g = np.random.default_rng(seed)
    for _ in range(100):
        n = int(g.integers(2, 8))
        px, py, vx, vy, rad, inv_m, rest = random_bodies(g, n, 3.0, 3.0)
        px += 5.0
        py += 5.0  # far from every wall of a 20 x 20 arena
        m = 1 / inv_m
        p0 = np.array([np.sum(m * vx), np.sum(m * vy)])
        ke0 = 0.5 * np.sum(m * (vx**2 + vy**2))
        hx, hy = headings(g, n)
        contacts.solve_all(
            px,
            py,
            vx,
            vy,
            rad,
            inv_m,
            rest,
            n,
            20.0,
            20.0,
            1.0,
            5,
            0.01,
            0.0,
            0.002,
            0.0,
            g.uniform(0, 0.3),
            hx,
            hy,
            0.0,
        )
        np.testing.assert_allclose([np.sum(m * vx), np.sum(m * vy)], p0, atol=1e-12)
        assert 0.5 * np.sum(m * (vx**2 + vy**2)) <= ke0 * (1 + 1e-12) + 1e-15


@pytest.mark.parametrize("seed", SEEDS)
def test_friction_alone_is_eq_2_7(seed):
    """A prey touching nothing: the capped friction impulse is eq. 2.7 exactly."""
    g = np.random.default_rng(seed)
    for _ in range(300):
        vx, vy = (0.0, 0.0) if g.random() < 0.05 else tuple(g.normal(0, 0.3, 2))
        mu, grav, dt, m = g.uniform(0, 2), g.uniform(1, 10), g.uniform(0.001, 0.05), g.uniform(1, 9)
        v = np.array([[vx], [vy]])
        contacts.solve_all(
            np.array([50.0]),
            np.array([50.0]),
            v[0],
            v[1],
            np.array([1.0]),
            np.array([1 / m]),
            np.array([0.5]),
            1,
            100.0,
            100.0,
            1.0,
            5,
            dt,
            mu * m * grav * dt,
            0.002,
            0.2,
            0.2,
            np.ones(1),
            np.zeros(1),
            0.2,
        )
        want = naive.floor_friction(vx, vy, mu, grav, dt)
        assert (v[0][0], v[1][0]) == pytest.approx(want, rel=1e-12, abs=1e-15)


def test_friction_stops_a_slow_prey_and_keeps_direction():
    def slide(vx, vy):
        v = np.array([[vx], [vy]])
        contacts.solve_all(
            np.array([50.0]),
            np.array([50.0]),
            v[0],
            v[1],
            np.array([1.0]),
            np.array([1 / 3]),
            np.array([0.5]),
            1,
            100.0,
            100.0,
            1.0,
            5,
            0.01,
            1.2 * 3 * 9.81 * 0.01,
            0.002,
            0.2,
            0.2,
            np.ones(1),
            np.zeros(1),
            0.2,
        )
        return v[0][0], v[1][0]

    assert slide(0.01, -0.01) == (0.0, 0.0)
    vx, vy = slide(0.6, 0.8)
    assert math.hypot(vx, vy) == pytest.approx(1.0 - 1.2 * 9.81 * 0.01)
    assert vy / vx == pytest.approx(0.8 / 0.6)


def test_solve_room_for_a_packed_crowd():
    """Robots packed hexagonally round one another, all touching: every contact found
    fits the scratch arrays (a dropped contact would let bodies pass through)."""
    r = 0.2
    pts = [
        (5.0 + 2 * r * (i + 0.5 * (j % 2)), 5.0 + 2 * r * np.sqrt(3) / 2 * j)
        for i in range(8)
        for j in range(8)
    ]
    n = len(pts)
    px = np.array([q[0] for q in pts] + [20.0])
    py = np.array([q[1] for q in pts] + [20.0])
    vx = np.zeros(n + 1)
    vy = np.zeros(n + 1)
    rad = np.array([r] * n + [1.0])
    nb = np.empty((n, n - 1), np.int64)
    cnt = np.zeros(n, np.int64)
    from swarmvec import neighbours

    neighbours.full(n, nb, cnt)
    cs = contacts.scratch(n)
    m = contacts._gather(
        px,
        py,
        vx,
        vy,
        rad,
        np.full(n + 1, 1 / 3),
        np.full(n + 1, 0.5),
        n,
        nb,
        cnt,
        30.0,
        30.0,
        1.0,
        0.01,
        0.002,
        0.2,
        0.2,
        cs,
        record(),
    )
    touching = sum(
        1 for a in range(n) for b in range(a + 1, n) if np.hypot(px[a] - px[b], py[a] - py[b]) < 2 * r + 1e-9
    )
    assert m == touching > 2 * n and m < cs[0].shape[0]


# ---------------------------------------------------------------------------- rays and sensors


@pytest.mark.parametrize("seed", SEEDS)
def test_ray_circle_matches_projection(seed):
    g = np.random.default_rng(seed)
    n_hit = 0
    for _ in range(500):
        o = g.uniform(-2, 2, 2)
        a = g.uniform(-np.pi, np.pi)
        d = np.array([np.cos(a), np.sin(a)])
        c = g.uniform(-2, 2, 2)
        r = g.uniform(0.05, 1.5)
        got = world.ray_circle(o[0], o[1], d[0], d[1], c[0], c[1], r)
        want = naive.ray_circle(o, d, c, r)
        if math.isinf(want):
            assert math.isinf(got)
            continue
        assert got == pytest.approx(want, rel=1e-9, abs=1e-9)
        if got > 0:
            n_hit += 1
            # the hit lies on the circle, and nothing before it is inside the circle
            assert np.linalg.norm(o + got * d - c) == pytest.approx(r, rel=1e-9)
            ts = np.linspace(0, got, 50, endpoint=False)
            assert np.all(np.linalg.norm(o + ts[:, None] * d - c, axis=1) > r - 1e-12)
    assert n_hit > 20


@pytest.mark.parametrize("seed", SEEDS)
def test_ray_box_matches_wall_lines(seed):
    g = np.random.default_rng(seed)
    for _ in range(500):
        width, height = g.uniform(1, 20, 2)
        o = g.uniform(0, 1, 2) * (width, height)
        a = g.choice([0.0, np.pi / 2, np.pi, -np.pi / 2]) if g.random() < 0.1 else g.uniform(-np.pi, np.pi)
        d = np.array([np.cos(a), np.sin(a)])
        d[np.abs(d) < 1e-15] = 0.0
        got = world.ray_box(o[0], o[1], d[0], d[1], width, height)
        assert got == pytest.approx(naive.ray_box(o, d, width, height), rel=1e-12)
        q = o + got * d  # the exit point is on the boundary
        assert min(q[0], width - q[0], q[1], height - q[1]) == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("dist", [0.0, 0.2, 0.799, 0.8, 3.0, math.inf])
def test_proximity(dist):
    assert sensors.proximity(dist, 0.8) == pytest.approx(naive.proximity(dist, 0.8))


def test_wrap():
    g = np.random.default_rng(0)
    for a in list(g.uniform(-30, 30, 300)) + [0.0, np.pi, -np.pi, 3 * np.pi]:
        w = world.wrap(a)
        assert -np.pi <= w < np.pi
        assert naive.angle_diff(w, a) < 1e-12


def test_wrap_is_bit_for_bit_the_python_modulo_it_shortcuts():
    # the fast path (no fmod for a + pi in [0, 2 pi)) must not move a single bit
    g = np.random.default_rng(1)
    two_pi = 2.0 * np.pi
    edges = [0.0, -0.0, np.pi, -np.pi, two_pi, -two_pi, 3 * np.pi, 1e-300, -1e-300, 5e-324]
    turns = [v * np.pi for v in (-3, -1, 1, 3)]  # a + pi at -2 pi, 0, 2 pi, 4 pi: the cases' ends
    edges += turns + [np.nextafter(v, d) for v in turns for d in (-9.0, 9.0)]
    edges += [-np.pi - 1e-17, 1e6, -1e6, 1e300, -1e300, np.inf, -np.inf, np.nan]
    for a in [*g.uniform(-12, 12, 4000), *g.uniform(-1e4, 1e4, 500), *edges]:
        want = (a + np.pi) % two_pi - np.pi  # Python's float modulo, the formula before
        got = world.wrap(a)
        assert np.isnan(want) and np.isnan(got) or np.float64(got).tobytes() == np.float64(want).tobytes(), a


def random_swarm(g, n, width=4.0, height=3.0):
    """Robots scattered round a prey in a small arena: many rays and bumpers hit something."""
    x = g.uniform(0.25, width - 0.25, n)
    y = g.uniform(0.25, height - 0.25, n)
    phi = g.uniform(-np.pi, np.pi, n)
    prey = (g.uniform(1.0, width - 1.0), g.uniform(1.0, height - 1.0), g.uniform(0.3, 1.0))
    return x, y, phi, prey


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("n_rays", [1, 3, 5])
def test_ir_distance_matches_all_bodies_raycast(seed, n_rays):
    g = np.random.default_rng(seed)
    width, height, robot_r, range_m = 4.0, 3.0, 0.2, 0.8
    n_in_range = 0
    for _ in range(40):
        n = int(g.integers(1, 9))
        x, y, phi, (qx, qy, qr) = random_swarm(g, n, width, height)
        for i in range(n):
            for side in (np.pi / 4, -np.pi / 4):
                got = sensors.ir_distance(
                    i,
                    side,
                    n_rays,
                    np.pi / 3,
                    x,
                    y,
                    phi,
                    n,
                    robot_r,
                    world.World(width, height, qx, qy, qr),
                    range_m,
                )
                want = naive.ir_distance(
                    i, side, n_rays, np.pi / 3, x, y, phi, n, robot_r, qx, qy, qr, width, height, range_m
                )
                if want < range_m:
                    n_in_range += 1
                    assert got == pytest.approx(want, rel=1e-9, abs=1e-12)
                else:  # beyond the range only "nothing in range" matters (the kernel culls)
                    assert got >= range_m
    assert n_in_range > 50


@pytest.mark.parametrize("seed", SEEDS)
def test_bumpers_match_polygon_overlap(seed):
    g = np.random.default_rng(seed)
    width, height, robot_r = 3.0, 2.5, 0.2
    fired = total = 0
    for _ in range(60):
        n = int(g.integers(1, 10))
        x, y, phi, (qx, qy, qr) = random_swarm(g, n, width, height)
        for i in range(n):
            args = (i, 5, np.pi / 3, 0.05, x, y, phi, n, robot_r)
            got = sensors.bumpers(*args, world.World(width, height, qx, qy, qr))
            want = naive.bumpers(*args, qx, qy, qr, width, height)
            assert got == want, (i, bin(got), bin(want))
            fired += bin(got).count("1")
            total += 5
    assert 0.02 * total < fired < 0.9 * total  # both branches well exercised


def test_bumpers_contact_geometry():
    """Touching fires the facing bumper and its neighbours, not the outer ones; a gap just
    under the bumper's depth fires only the facing one; a wider gap none."""
    x = np.array([5.0, 5.4])
    y = np.array([5.0, 5.0])
    phi = np.array([0.0, np.pi])
    args = (5, np.pi / 3, 0.05)
    w = world.World(30.0, 30.0, 20.0, 20.0, 1.0)  # prey far away, in a 30 x 30 m arena
    assert sensors.bumpers(0, *args, x, y, phi, 2, 0.2, w) == 0b01110
    x[1] = 5.4 + 0.051
    assert sensors.bumpers(0, *args, x, y, phi, 2, 0.2, w) == 0
    x[1] = 5.4 + 0.049
    assert sensors.bumpers(0, *args, x, y, phi, 2, 0.2, w) == 0b00100


# ---------------------------------------------------------------------------- camera


def test_naive_camera_indices_follow_the_kernel():
    assert naive.N_CF == camera.N_CF
    for name, k in naive.CF.items():
        assert getattr(camera, "CF_" + name.upper()) == k
    assert (naive.LED_OFF, naive.LED_WHITE, naive.LED_PURPLE, naive.LED_RECRUITER, naive.LED_FLAGGED) == (
        camera.LED_OFF,
        camera.LED_WHITE,
        camera.LED_PURPLE,
        camera.LED_RECRUITER,
        camera.LED_FLAGGED,
    )
    assert naive.STREAM_CAM == rng.STREAM_CAM


FREE_ANGLE = np.deg2rad(50.0)


def kernel_look(
    i,
    key,
    step,
    x,
    y,
    phi,
    led,
    n,
    prey,
    nest,
    cam_range,
    d_sigma,
    b_sigma,
    pair_dist=0.9,
    free_dist=0.55,
    free_angle=FREE_ANGLE,
):
    out = np.full(camera.N_CF, -7.0)  # look must overwrite every slot
    w = world.World(50.0, 50.0, *prey)  # walls play no part in what the camera sees
    camera.look(
        out,
        i,
        np.uint64(key),
        step,
        x,
        y,
        phi,
        led,
        n,
        w,
        *nest,
        cam_range,
        d_sigma,
        b_sigma,
        pair_dist,
        free_dist,
        free_angle,
    )
    return out


def test_look_zero_noise_geometry():
    """Exact distances to rims and centres, bearings relative to the heading."""
    x = np.array([5.0, 5.5, 4.0])
    y = np.array([5.0, 5.0, 5.0])
    phi = np.array([np.pi / 2, 0.0, 0.0])
    led = np.array([0, camera.LED_WHITE, camera.LED_PURPLE], dtype=np.int8)
    prey = (5.0, 6.5, 1.0)  # rim 0.5 m straight ahead
    nest = (2.0, 5.0, 0.2)  # rim 2.8 m away: out of range
    out = kernel_look(0, 1, 0, x, y, phi, led, 3, prey, nest, 1.0, 0.0, 0.0)
    assert out[camera.CF_PREY_SEEN] == 1 and out[camera.CF_PREY_D] == pytest.approx(0.5)
    assert out[camera.CF_PREY_B] == pytest.approx(0.0, abs=1e-12)
    assert out[camera.CF_NEST_SEEN] == 0
    # robot 1 (white) 0.5 m to the right: bearing -90 deg, the leader, a partner nearby
    assert out[camera.CF_LEAD_SEEN] == 1 and out[camera.CF_LEAD_D] == pytest.approx(0.5)
    assert out[camera.CF_LEAD_B] == pytest.approx(-np.pi / 2)
    assert out[camera.CF_WHITE_NEAR] == 1 and out[camera.CF_PURPLE] == 1
    assert out[camera.CF_ASSIGNED] == 0 and out[camera.CF_RECRUITER] == 0
    assert out[camera.CF_OCCUPIED] == 0  # 90 deg off the prey's bearing
    # an LED that is off hides the robot
    led[1] = camera.LED_OFF
    out = kernel_look(0, 1, 0, x, y, phi, led, 3, prey, nest, 1.0, 0.0, 0.0)
    assert out[camera.CF_LEAD_SEEN] == 0 and out[camera.CF_WHITE_NEAR] == 0


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("sigmas", [(0.0, 0.0), (0.05, 0.05), (0.3, 0.2)])
def test_look_matches_twin_with_the_same_draws(seed, sigmas):
    g = np.random.default_rng(seed)
    d_sigma, b_sigma = sigmas
    seen = {"prey": 0, "lead": 0, "occupied": 0}
    for _ in range(60):
        n = int(g.integers(1, 9))
        x, y, phi, prey = random_swarm(g, n, 4.0, 3.0)
        nest = (g.uniform(0, 4), g.uniform(0, 3), 0.2)
        led = g.integers(0, camera.N_LED, n).astype(np.int8)
        key, step = int(g.integers(0, 2**63)), int(g.integers(0, 50000))
        for i in range(n):
            got = kernel_look(i, key, step, x, y, phi, led, n, prey, nest, 1.0, d_sigma, b_sigma)
            want = naive.look(
                i, key, step, x, y, phi, led, n, *prey, *nest, 1.0, d_sigma, b_sigma, 0.9, 0.55, FREE_ANGLE
            )
            np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-12)
            seen["prey"] += got[camera.CF_PREY_SEEN] > 0
            seen["lead"] += got[camera.CF_LEAD_SEEN] > 0
            seen["occupied"] += got[camera.CF_OCCUPIED] > 0
    assert min(seen.values()) > 0, seen


ROBOT_FEATURES = [
    camera.CF_LEAD_D,
    camera.CF_LEAD_B,
    camera.CF_WHITE_NEAR,
    camera.CF_ASSIGNED,
    camera.CF_RECRUITER,
    camera.CF_PURPLE,
    camera.CF_OCCUPIED,
]


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("d_sigma", [0.0, 0.05, 0.3])
def test_look_without_peers_tells_the_same_leader_in_view(seed, d_sigma):
    """camera.look_nb(..., peers=False), for states that read nothing else of other robots
    (fsm.Tables.peers): every feature as with peers except the other robot features (0),
    and CF_LEAD_SEEN the same, also for leaders at the edge of the range, where the noise
    decides and the same draw must be made."""
    g = np.random.default_rng(seed)
    edge = 0
    for _ in range(80):
        n = int(g.integers(2, 9))
        x, y, phi, prey = random_swarm(g, n, 3.0, 2.5)
        led = g.integers(0, camera.N_LED, n).astype(np.int8)
        w = world.World(50.0, 50.0, *prey)
        key, step = np.uint64(g.integers(0, 2**63)), int(g.integers(0, 50000))
        for i in range(n):
            outs = []
            for peers in (True, False):
                out = np.full(camera.N_CF, -7.0)
                nb = np.array([j for j in range(n) if j != i], dtype=np.int64)
                camera.look_nb(
                    out, i, key, step, x, y, phi, led, nb, len(nb), w, 1.0, 1.0, 0.2,
                    1.0, d_sigma, 0.05, 0.9, 0.55, FREE_ANGLE, peers,
                )  # fmt: skip
                outs.append(out)
            full, lean = outs
            assert lean[ROBOT_FEATURES].tobytes() == np.zeros(len(ROBOT_FEATURES)).tobytes()
            rest = [k for k in range(camera.N_CF) if k not in ROBOT_FEATURES]
            assert full[rest].tobytes() == lean[rest].tobytes(), i
            d = np.hypot(x - x[i], y - y[i])
            lead = np.isin(led, [camera.LED_WHITE, camera.LED_RECRUITER, camera.LED_FLAGGED])
            edge += int(np.any(lead & (d > 1.0 / (1.0 + camera.NOISE_MAX * d_sigma)) & (d < 1.3)))
    assert edge > 20  # leaders where the draw decides were there


def test_no_camera_draw_exceeds_the_noise_bound():
    """camera.NOISE_MAX bounds |N(0,1)| of rng.normal_pair: its smallest u1 is 2^-33."""
    largest = np.sqrt(-2.0 * np.log((0.0 + 0.5) * rng._INV32))  # u1 of a draw whose high half is 0
    assert largest < camera.NOISE_MAX and largest > camera.NOISE_MAX - 0.1  # and it is tight


def test_look_noise_is_eq_2_1():
    """Distance noise is multiplicative, S' = S N(1, sigma): its spread scales with S."""
    x, y, phi = np.array([5.0]), np.array([5.0]), np.array([0.0])
    led = np.zeros(1, np.int8)
    for rim in (0.2, 0.6):
        ds = [
            kernel_look(
                0, 99, s, x, y, phi, led, 1, (5.0 + 1.0 + rim, 5.0, 1.0), (0.0, 0.0, 0.2), 5.0, 0.05, 0.0
            )[camera.CF_PREY_D]
            for s in range(4000)
        ]
        assert np.mean(ds) == pytest.approx(rim, rel=0.01)
        assert np.std(ds) == pytest.approx(0.05 * rim, rel=0.05)


# ---------------------------------------------------------------------------- odometry


@pytest.mark.parametrize("seed", SEEDS)
def test_odometry_integrate_matches_eq_2_3_2_6(seed):
    g = np.random.default_rng(seed)
    for _ in range(300):
        args = (
            g.uniform(0, 14),
            g.uniform(0, 10),
            g.uniform(-np.pi, np.pi),
            g.uniform(-0.6, 0.6),
            g.uniform(-0.6, 0.6),
            g.uniform(0.1, 0.3),
            g.uniform(0.001, 0.05),
            g.normal(),
            g.normal(),
            g.uniform(0, 0.2),
        )
        assert odometry.integrate(*args) == pytest.approx(naive.odometry(*args), rel=1e-12, abs=1e-14)


def test_odometry_noise_free_follows_the_true_pose():
    """With sigma = 0 odometry integrates the same Euler steps as the body (eq. 2.6)."""
    x = y = ph = 0.0
    xe, ye, pe = x, y, ph
    for k in range(1000):
        v, w = 0.3, 0.5 * np.sin(k / 100)
        vl, vr = motors.wheel_speeds(v, w, 0.2)
        xe, ye, pe = odometry.integrate(xe, ye, pe, vl, vr, 0.2, 0.01, 1.0, -1.0, 0.0)
        x, y, ph = x + v * np.cos(ph) * 0.01, y + v * np.sin(ph) * 0.01, ph + w * 0.01
    assert (xe, ye, pe) == pytest.approx((x, y, ph), abs=1e-12)


# ---------------------------------------------------------------------------- rng


@njit
def _fill(key, n_steps, stream, out_u, out_n):
    for s in range(n_steps):
        for k in range(out_u.shape[1]):
            out_u[s, k] = rng.uniform(key, s, stream, k)
            out_n[s, k] = rng.normal(key, s, stream, k)


def test_rng_matches_pure_python_twin():
    g = np.random.default_rng(5)
    for _ in range(300):
        seed, robot = int(g.integers(0, 2**63)), int(g.integers(0, 4096))
        step, stream, k = int(g.integers(0, 2**31)), int(g.integers(0, 256)), int(g.integers(0, 2**20))
        key = np.uint64(rng.robot_key(np.uint64(seed), robot))  # uint64, as in the engine
        assert int(key) == naive.robot_key(seed, robot)
        assert int(rng.draw_u64(key, step, stream, k)) == naive.draw_u64(int(key), step, stream, k)
        assert rng.uniform(key, step, stream, k) == naive.uniform(int(key), step, stream, k)
        assert rng.normal(key, step, stream, k) == pytest.approx(
            naive.normal(int(key), step, stream, k), rel=1e-13, abs=1e-13
        )


def test_rng_uniform_and_normal_moments():
    # 10**6 draws of each (10**5 when the kernels run as plain Python, NUMBA_DISABLE_JIT=1)
    n_steps, n_k = (200 if numba.config.DISABLE_JIT else 2000), 500
    u = np.empty((n_steps, n_k))
    z = np.empty((n_steps, n_k))
    _fill(np.uint64(rng.robot_key(np.uint64(123456789), 3)), n_steps, rng.STREAM_WALK, u, z)
    assert u.min() >= 0.0 and u.max() < 1.0
    se = 1 / np.sqrt(u.size)
    assert abs(u.mean() - 0.5) < 5 * se * np.sqrt(1 / 12)
    assert abs(u.var() - 1 / 12) < 5 * se * np.sqrt(1 / 180)
    counts, _ = np.histogram(u, bins=20, range=(0, 1))
    chi2 = np.sum((counts - u.size / 20) ** 2 / (u.size / 20))
    assert chi2 < 50  # 19 dof: p ~ 1e-4
    assert abs(z.mean()) < 5 * se
    assert abs(z.var() - 1) < 5 * se * np.sqrt(2)
    assert abs(np.mean(z**3)) < 5 * se * np.sqrt(15)
    assert abs(np.mean(z**4) - 3) < 5 * se * np.sqrt(96)
    assert np.all(np.isfinite(z))
    # neighbouring counters are not correlated
    assert abs(np.corrcoef(u[:, :-1].ravel(), u[:, 1:].ravel())[0, 1]) < 5 * se
    assert abs(np.corrcoef(u[:-1].ravel(), u[1:].ravel())[0, 1]) < 5 * se


def test_rng_is_a_pure_function_of_its_counters():
    key = np.uint64(rng.robot_key(np.uint64(42), 1))
    a = [rng.uniform(key, s, rng.STREAM_IR, k) for s in range(5) for k in range(3)]
    rng.uniform(np.uint64(rng.robot_key(np.uint64(7), 0)), 3, rng.STREAM_ODO, 0)  # other draws in between
    b = [rng.uniform(key, s, rng.STREAM_IR, k) for s in range(5) for k in range(3)]
    assert a == b
    # every counter component changes the draw
    base = rng.uniform(key, 10, rng.STREAM_IR, 0)
    assert base != rng.uniform(key, 11, rng.STREAM_IR, 0)
    assert base != rng.uniform(key, 10, rng.STREAM_CAM, 0)
    assert base != rng.uniform(key, 10, rng.STREAM_IR, 1)
    for other in (rng.robot_key(np.uint64(42), 2), rng.robot_key(np.uint64(43), 1)):
        assert base != rng.uniform(np.uint64(other), 10, rng.STREAM_IR, 0)


def test_derive_trial_seed():
    seeds = [rng.derive_trial_seed(7, k) for k in range(10000)]
    assert len(set(seeds)) == len(seeds)
    assert all(0 <= s < 2**63 for s in seeds)
    assert seeds == [rng.derive_trial_seed(7, k) for k in range(10000)]
    assert rng.derive_trial_seed(8, 0) != seeds[0]
    with pytest.raises(ValueError):
        rng.derive_trial_seed(-1, 0)
    with pytest.raises(ValueError):
        rng.derive_trial_seed(0, -1)


# ---------------------------------------------------------------------------- FSM


@pytest.mark.parametrize("seed", SEEDS)
def test_transition_matches_ordered_scan(seed):
    g = np.random.default_rng(seed)
    n_s, n_e = 8, V.N_EVENTS
    for _ in range(300):
        ev_t = np.full((n_s, n_e), -1, np.int16)
        nx_t = np.full((n_s, n_e), -1, np.int16)
        for s in range(n_s):
            k = int(g.integers(0, 6))
            ev_t[s, :k] = g.permutation(n_e)[:k]
            nx_t[s, :k] = g.integers(0, n_s, k)
        state = int(g.integers(0, n_s))
        ev = int(g.integers(0, 2**n_e)) & int(g.integers(0, 2**n_e))  # sparse-ish masks
        assert fsm.transition(state, ev, ev_t, nx_t) == naive.transition_ordered(state, ev, ev_t, nx_t)


def test_thesis_lists_follow_the_old_event_priority():
    """The thesis file lists each state's transitions in the order of the event bits, so its
    ordered tables decide as the dense table of the engine before strategy files did."""
    for st in (TS.THESIS, TS.THESIS_OFF, TS.RANDOM_WALK):
        table = naive.dense(st.trans_event, st.trans_next, V.N_EVENTS)
        for s in range(st.n_states):
            for k in range(V.N_EVENTS):
                for ev in (1 << k, (1 << k) | (1 << (V.N_EVENTS - 1)), (2**V.N_EVENTS - 1)):
                    got = fsm.transition(s, ev, st.trans_event, st.trans_next)
                    assert got == naive.transition(s, ev, table)
            row = [e for e in st.trans_event[s] if e >= 0]
            assert row == sorted(row), st.names[s]


@pytest.mark.parametrize("seed", SEEDS)
def test_alpha_matches_vector_angle(seed):
    g = np.random.default_rng(seed)
    for _ in range(300):
        args = (g.uniform(-np.pi, np.pi), g.uniform(0, 14), g.uniform(0, 10), g.uniform(-10, 10), 1.2, 1.2)
        got = fsm.alpha(*args)
        assert -np.pi <= got < np.pi
        assert naive.angle_diff(got, naive.alpha(*args)) < 1e-10


def test_alpha_zero_behind_the_prey():
    """A robot with the prey between itself and the nest has alpha = 0 (Fig. 3.3a)."""
    # robot at (5, 5) facing east, nest at (1.2, 1.2) to the south-west, prey seen on that line
    to_nest = np.arctan2(1.2 - 5, 1.2 - 5)
    bearing = world.wrap(to_nest - 0.0)
    assert fsm.alpha(bearing, 5.0, 5.0, 0.0, 1.2, 1.2) == pytest.approx(0.0, abs=1e-12)
    assert fsm.alpha(bearing + 0.3, 5.0, 5.0, 0.0, 1.2, 1.2) == pytest.approx(0.3)


@pytest.mark.parametrize("name,recruit", [("thesis", True), ("thesis", False), ("random_walk", False)])
def test_strategy_tables_have_no_dead_ends(name, recruit):
    st = config.load_strategy(name, recruit)
    reachable = st.reachable()
    assert TS.S_WALK in reachable
    assert np.all(st.trans_next < st.n_states)
    for s in reachable:
        assert any(t >= 0 and t != s for t in st.trans_next[s]), st.names[s]
    if name == "thesis":
        assert TS.S_PUSH in reachable
        assert (TS.S_RECRUIT_OUT in reachable) == recruit


def _events(phys, cam, ir=(0.0, 0.0), bump=0):
    al = fsm.alpha(cam[camera.CF_PREY_B], 5.0, 5.0, 0.0, phys.arena.nest_x_m, phys.arena.nest_y_m)
    return fsm.events(cam, ir[0], ir[1], bump, 0, 0, 0, 0, 0, 5.0, 5.0, al, -1.0, -1, phys)


def test_events_prey_near_is_rim_to_rim(phys):
    """controller.approach.near_m is a rim-to-rim gap (conf/controller): a robot whose
    rim is closer than that to the prey's rim is near it. The camera measures from the
    robot's centre to the prey's rim, so that distance is robot radius + gap."""
    cam = np.zeros(camera.N_CF)
    cam[camera.CF_PREY_SEEN] = 1.0
    cam[camera.CF_PREY_B] = 0.0
    near = 1 << fsm.EV_PREY_NEAR
    for gap, is_near in (
        (0.5 * phys.controller.approach.near_m, True),
        (0.0, True),
        (1.5 * phys.controller.approach.near_m, False),
    ):
        cam[camera.CF_PREY_D] = phys.robot.radius_m + gap
        assert bool(_events(phys, cam) & near) == is_near, gap
    assert _events(phys, cam) & (1 << fsm.EV_PREY_SEEN)


def test_events_obstacle_from_ir_or_bumpers(phys):
    cam = np.zeros(camera.N_CF)
    obstacle = 1 << fsm.EV_OBSTACLE
    thr = phys.controller.avoid.ir_threshold
    assert not _events(phys, cam, ir=(0.5 * thr, 0.0)) & obstacle
    assert _events(phys, cam, ir=(0.0, min(1.0, 1.1 * thr))) & obstacle
    assert _events(phys, cam, bump=0b00100) & obstacle


@njit
def _fill_pairs(key, n, out):
    for s in range(n):
        out[s, 0], out[s, 1] = rng.normal_pair(key, s, rng.STREAM_ODO, 0)


def test_rng_normal_pair_matches_twin_and_its_halves_are_independent_normals():
    key = np.uint64(rng.robot_key(np.uint64(99), 1))
    for s in range(0, 5000, 97):
        assert rng.normal_pair(key, s, 4, 7) == pytest.approx(
            naive.normal_pair(int(key), s, 4, 7), rel=1e-13, abs=1e-13
        )
    z = np.empty((200_000 if not numba.config.DISABLE_JIT else 20_000, 2))
    _fill_pairs(key, z.shape[0], z)
    se = 1 / np.sqrt(z.shape[0])
    assert np.all(abs(z.mean(axis=0)) < 5 * se)
    assert np.all(abs(z.var(axis=0) - 1) < 5 * se * np.sqrt(2))
    assert abs(np.corrcoef(z.T)[0, 1]) < 5 * se
    assert abs(np.corrcoef(z.T**2)[0, 1]) < 5 * se * 2  # Box-Muller halves: independent


# ---- what reads the IR and the bumpers (fsm.Tables.near: only those states sense them) ----


def test_only_the_ir_actions_read_the_ir(phys):
    """vocabulary.IR_ACTIONS is what the sense stage trusts: a primitive outside it must
    give the same command whatever the IR reads, and each one in it must read it."""
    cam = np.zeros(camera.N_CF)
    cam[camera.CF_PREY_SEEN] = 1.0
    cam[camera.CF_PREY_D] = 0.5
    cam[camera.CF_PREY_B] = 0.3
    cam[camera.CF_LEAD_D] = 0.8
    cam[camera.CF_LEAD_B] = -0.2
    readings = [(0.0, 0.0), (0.9, 0.1), (0.1, 0.95), (0.6, 0.6)]
    for a in range(V.N_ACTIONS):
        got = {
            behaviours.command(a, cam, l, r, 5.0, 5.0, 0.3, 0.7, 1, -1, 9.0, 6.0, 0.2, phys)
            for l, r in readings
        }
        assert (len(got) > 1) == (a in V.IR_ACTIONS), V.ACTION_NAMES[a]


def test_only_the_obstacle_event_reads_the_ir_and_bumpers(phys):
    cam = np.zeros(camera.N_CF)
    cam[camera.CF_PREY_SEEN] = 1.0
    cam[camera.CF_PREY_D] = 0.3
    cam[camera.CF_PREY_B] = 0.1
    obstacle = 1 << fsm.EV_OBSTACLE
    base = _events(phys, cam)
    for ir, bump in (((0.9, 0.0), 0), ((0.0, 0.99), 0), ((0.0, 0.0), 0b10001), ((0.9, 0.9), 0b11111)):
        assert _events(phys, cam, ir=ir, bump=bump) & ~obstacle == base & ~obstacle


def test_the_states_that_sense_near_obstacles():
    thesis = config.load_strategy("thesis", True)
    near = strategies.senses_near(thesis)
    want = {"walk", "avoid", "follow", "recruit_out", "recruit_back"}  # obstacle event or IR action
    assert {thesis.names[s] for s in np.flatnonzero(near)} == want
    for name in ("thesis", "stagnation", "occlusion", "random_walk", "decide_recruit"):
        for recruit in (False, True):
            st = config.load_strategy(name, recruit)
            near = strategies.senses_near(st)
            for s in range(st.n_states):
                tests_obstacle = V.EV_OBSTACLE in st.trans_event[s]
                assert near[s] == (tests_obstacle or st.action[s] in V.IR_ACTIONS), (name, st.names[s])


def test_the_states_that_see_peers():
    thesis = config.load_strategy("thesis", True)
    peers = strategies.sees_peers(thesis)
    # walk: leader_seen -> follow acts on the leader's place on the same step
    want = {"walk", "follow", "circle", "wait", "recruit_out"}
    assert {thesis.names[s] for s in np.flatnonzero(peers)} == want
    follow = np.isin(thesis.action, V.PEER_ACTIONS)
    for s in range(thesis.n_states):
        nxt = thesis.trans_next[s][thesis.trans_next[s] >= 0]
        reads = np.isin(thesis.trans_event[s], V.PEER_EVENTS).any() or follow[s] or follow[nxt].any()
        assert peers[s] == reads, thesis.names[s]


def test_only_the_peer_events_read_the_other_robots(phys):
    """vocabulary.PEER_EVENTS: the robot features of the camera other than CF_LEAD_SEEN
    change no other event; and of the primitives only PEER_ACTIONS read the leader's place."""
    cam = np.zeros(camera.N_CF)
    cam[camera.CF_PREY_SEEN] = 1.0
    cam[camera.CF_PREY_D] = 0.3
    cam[camera.CF_PREY_B] = 0.0
    peer_bits = sum(1 << e for e in V.PEER_EVENTS)
    base = fsm.events(cam, 0.0, 0.0, 0, 0, 0, 0, 1000, 0, 5.0, 5.0, 0.0, -1.0, 10**6, phys)
    changed = 0
    g = np.random.default_rng(1)
    for _ in range(200):
        c = cam.copy()
        c[ROBOT_FEATURES] = g.integers(0, 2, len(ROBOT_FEATURES)) * g.uniform(0.1, 1.0, len(ROBOT_FEATURES))
        ev = fsm.events(c, 0.0, 0.0, 0, 0, 0, 0, 1000, 0, 5.0, 5.0, 0.0, -1.0, 10**6, phys)
        assert ev & ~peer_bits == base & ~peer_bits
        changed += ev != base
    assert changed > 50
    for a in range(V.N_ACTIONS):
        got = set()
        for lead_d, lead_b in ((0.2, 0.0), (0.9, 0.6), (0.7, -1.0)):
            c = cam.copy()
            c[camera.CF_LEAD_D], c[camera.CF_LEAD_B] = lead_d, lead_b
            got.add(behaviours.command(a, c, 0.0, 0.0, 5.0, 5.0, 0.3, 0.7, 1, -1, 9.0, 6.0, 0.2, phys))
        assert (len(got) > 1) == (a in V.PEER_ACTIONS), V.ACTION_NAMES[a]
