"""Neighbour lists for the robot-robot loops of sensing and contacts.

Small swarms use the full list (every other robot). Large ones (sim.grid_min_robots
and more) use a uniform grid of
cells at least `radius` wide, rebuilt every step, so the cost per robot grows with
the local density, not with the swarm size. Lists are sorted ascending, so a loop over
them visits robots in the same order as a loop over all robots that skips the far
ones: with `radius` covering every sensor's and contact's reach, the grid changes no
result, bit for bit (tests/test_neighbours.py).
"""
import numpy as np
from numba import njit


@njit(cache=True)
def full(n, nb, cnt):
    """nb[i, :n-1] = every robot but i, ascending."""
    for i in range(n):
        k = 0
        for j in range(n):
            if j != i:
                nb[i, k] = j
                k += 1
        cnt[i] = k


@njit(cache=True)
def grid(x, y, n, radius, width, height, nb, cnt, cell_start, cell_items, cell_of):
    """nb[i, :cnt[i]] = robots within `radius` of robot i (centre to centre), ascending.

    cell_start: (nx*ny + 1,) and cell_items, cell_of: (n,) int scratch arrays, with
    nx = ceil(width / radius), ny = ceil(height / radius)."""
    nx = int(np.ceil(width / radius))
    ny = int(np.ceil(height / radius))
    n_cells = nx * ny
    cell_start[:] = 0
    for i in range(n):
        cx = min(max(int(x[i] / radius), 0), nx - 1)
        cy = min(max(int(y[i] / radius), 0), ny - 1)
        c = cy * nx + cx
        cell_of[i] = c
        cell_start[c + 1] += 1
    for c in range(n_cells):
        cell_start[c + 1] += cell_start[c]
    for i in range(n):                   # counting sort: each cell's items stay ascending
        c = cell_of[i]
        cell_items[cell_start[c]] = i
        cell_start[c] += 1               # now the start of cell c + 1 ...
    for c in range(n_cells, 0, -1):      # ... so shift back: no scratch array per step
        cell_start[c] = cell_start[c - 1]
    cell_start[0] = 0
    r2 = radius * radius
    for i in range(n):
        cx = cell_of[i] % nx
        cy = cell_of[i] // nx
        k = 0
        for gy in range(max(cy - 1, 0), min(cy + 2, ny)):
            for gx in range(max(cx - 1, 0), min(cx + 2, nx)):
                c = gy * nx + gx
                for q in range(cell_start[c], cell_start[c + 1]):
                    j = cell_items[q]
                    if j != i and (x[j] - x[i]) ** 2 + (y[j] - y[i]) ** 2 <= r2 \
                            and k < nb.shape[1]:    # cannot fill up: see engine.MAX_NEIGHBOURS
                        nb[i, k] = j
                        k += 1
        # insertion sort: lists are short
        for a in range(1, k):
            v = nb[i, a]
            b = a - 1
            while b >= 0 and nb[i, b] > v:
                nb[i, b + 1] = nb[i, b]
                b -= 1
            nb[i, b + 1] = v
        cnt[i] = k


@njit(cache=True)
def others(i, n):
    """Every robot but i, ascending (the full list of one robot)."""
    out = np.empty(max(n - 1, 0), np.int64)
    k = 0
    for j in range(n):
        if j != i:
            out[k] = j
            k += 1
    return out
