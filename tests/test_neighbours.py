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
    neighbours.grid(x, y, n, radius, 14.0, 10.0, nb, cnt, np.zeros(nx * ny + 1, np.int64),
                    np.zeros(n, np.int64), np.zeros(n, np.int64))
    d2 = (x[:, None] - x[None]) ** 2 + (y[:, None] - y[None]) ** 2
    for i in range(n):
        want = [j for j in range(n) if j != i and d2[i, j] <= radius ** 2]
        assert nb[i, :cnt[i]].tolist() == want          # ascending, nothing missed


def test_full_lists_are_every_other_robot():
    nb = np.zeros((4, 3), np.int64)
    cnt = np.zeros(4, np.int64)
    neighbours.full(4, nb, cnt)
    assert nb.tolist() == [[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]] and cnt.tolist() == [3] * 4


def test_grid_changes_no_result_of_a_large_swarm():
    ov = ["n_robots=30", "sim.max_steps=4000", "prey_mass=4.5"]
    runs = []
    for gmin in (1, 10_000):             # grid always / never
        b = batch.make_batch([config.compose_one(ov + [f"sim.grid_min_robots={gmin}"])], 3, 4)
        batch.run(b)
        runs.append(b)
    a, c = runs
    assert a.state.occupancy[:, 2:].sum() > 0                        # robots got to the prey
    for name in a.state._fields:
        np.testing.assert_array_equal(getattr(a.state, name), getattr(c.state, name), err_msg=name)
    np.testing.assert_array_equal(a.rec.prey_x, c.rec.prey_x)
