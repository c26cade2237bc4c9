"""Neighbour lists: the grid finds exactly the robots within the radius, sorted, and
using it changes no result of a large-swarm trial, bit for bit."""

import numpy as np
import pytest

from swarmvec import batch, config, neighbours


@pytest.mark.parametrize("seed", range(5))
def test_grid_lists_match_brute_force(seed):
    g = np.random.default_rng(seed)
    n = int(g.integers(2, 120))
    x, y = g.uniform(0, 14, n), g.uniform(0, 10, n)
    radius = float(g.uniform(0.3, 3.0))
    nx, ny = int(np.ceil(14 / radius)), int(np.ceil(10 / radius))
    nb = np.zeros((n, n - 1), np.int64)
    cnt = np.zeros(n, np.int64)
    neighbours.grid(
        x,
        y,
        n,
        radius,
        14.0,
        10.0,
        nb,
        cnt,
        np.zeros(nx * ny + 1, np.int64),
        np.zeros(n, np.int64),
        np.zeros(n, np.int64),
    )
    d2 = (x[:, None] - x[None]) ** 2 + (y[:, None] - y[None]) ** 2
    for i in range(n):
        want = [j for j in range(n) if j != i and d2[i, j] <= radius**2]
        assert nb[i, : cnt[i]].tolist() == want  # ascending, nothing missed


def test_full_lists_are_every_other_robot():
    nb = np.zeros((4, 3), np.int64)
    cnt = np.zeros(4, np.int64)
    neighbours.full(4, nb, cnt)
    assert nb.tolist() == [[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]] and cnt.tolist() == [3] * 4


def test_grid_changes_no_result_of_a_large_swarm():
    """... nor does the engine compiled without the grid (engine.Scratch.grid None: no
    trial of the batch has grid_min_robots robots), which the second batch runs."""
    from swarmvec import engine

    ov = ["n_robots=30", "sim.max_steps=4000", "prey_mass=4.5"]
    runs = []
    for gmin in (1, 10_000):  # grid always / never
        b = batch.make_batch([config.compose_one(ov + [f"sim.grid_min_robots={gmin}"])], 3, 4)
        batch.run(b)
        runs.append(b)
    a, c = runs
    assert engine.scratch(a.params, 30).grid is True and engine.scratch(c.params, 30).grid is None
    at = engine.Scratch._fields.index("grid")
    assert {str(sig[8].types[at]) for sig in engine._work.signatures} >= {"bool", "none"}
    assert a.state.occupancy[:, 2:].sum() > 0  # robots got to the prey
    for name in a.state._fields:
        np.testing.assert_array_equal(getattr(a.state, name), getattr(c.state, name), err_msg=name)
    np.testing.assert_array_equal(a.rec.prey_x, c.rec.prey_x)


def _robots_within(i, x, y, reach):
    d = np.hypot(x - x[i], y - y[i])
    return np.array([j for j in range(len(x)) if j != i and d[j] <= reach], dtype=np.int64)


@pytest.mark.parametrize("seed", range(4))
def test_each_sensor_reads_the_same_from_the_robots_within_its_declared_reach(seed, phys):
    """sensors.reach is what the neighbour radius covers: a sensor whose reading changed
    when the robots beyond its declared reach are left out would make the grid change
    results. Crowds of robots with their LEDs on, all sensors at close range."""
    from swarmvec import camera, sensors
    from swarmvec.world import World

    g = np.random.default_rng(seed)
    rr, p = phys.robot.radius_m, phys
    ir, bump, cam = p.sensors.ir, p.sensors.bumper, p.sensors.camera
    ctl = p.controller
    reach = {"ir": sensors.ir_reach(p), "bumper": sensors.bumper_reach(p), "camera": camera.reach(p)}
    assert max(reach.values()) == sensors.reach(p)
    compared = 0
    for _ in range(30):
        n = int(g.integers(5, 40))
        x, y = g.uniform(0.3, 4.0, n), g.uniform(0.3, 3.0, n)
        phi = g.uniform(-np.pi, np.pi, n)
        led = g.integers(1, camera.N_LED, n).astype(np.int8)
        w = World(4.3, 3.3, 6.0, 6.0, 1.0)
        for i in range(n):
            every = np.array([j for j in range(n) if j != i], dtype=np.int64)
            for name, r in reach.items():
                near = _robots_within(i, x, y, r)
                if name == "ir":
                    d = [
                        sensors.ir_distance_nb(
                            i, s * ir.offset_rad, 3, ir.opening_rad, x, y, phi, nb, len(nb), rr, w, ir.range_m
                        )
                        for nb in (every, near)
                        for s in (1, -1)
                    ]
                    a = [sensors.proximity(v, ir.range_m) for v in d]
                    assert a[:2] == a[2:], (name, i)
                elif name == "bumper":
                    a = [
                        sensors.bumpers_nb(i, 5, bump.span_rad, bump.size_m, x, y, phi, nb, len(nb), rr, w)
                        for nb in (every, near)
                    ]
                    assert a[0] == a[1], (name, i)
                else:
                    outs = []
                    for nb, peers in ((every, True), (near, True), (every, False), (near, False)):
                        out = np.zeros(camera.N_CF)
                        camera.look_nb(
                            out,
                            i,
                            np.uint64(seed * 1000 + i),
                            7,
                            x,
                            y,
                            phi,
                            led,
                            nb,
                            len(nb),
                            w,
                            1.2,
                            1.2,
                            0.2,
                            cam.range_m,
                            cam.dist_noise_sigma,
                            cam.bearing_noise_rad,
                            ctl.recruitment.pair_dist_m,
                            ctl.prepare.free_dist_m,
                            ctl.prepare.free_angle_rad,
                            peers,
                        )
                        outs.append(out)
                    assert outs[0].tobytes() == outs[1].tobytes(), (name, i)
                    assert outs[2].tobytes() == outs[3].tobytes(), (name, i)
                compared += len(every) > len(near)
    assert compared > 100  # robots beyond the reach were really left out
