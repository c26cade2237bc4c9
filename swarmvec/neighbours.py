"""Neighbour lists for the robot-robot loops of sensing and contacts.

Small swarms use the full list (every other robot). Large ones (sim.grid_min_robots
and more) use a uniform grid of
cells at least `radius` wide, rebuilt every step, so the cost per robot grows with
the local density, not with the swarm size. Lists are sorted ascending, so a loop over
them visits robots in the same order as a loop over all robots that skips the far
ones: with `radius` covering every sensor's and contact's reach, the grid changes no
result, bit for bit (tests/test_neighbours.py). The engine sets the radius to the
largest reach of any robot-robot interaction (engine.interaction_radius).

`Lists` holds one trial's lists and the grid's scratch (rows of the engine's Scratch);
`update` is the engine's neighbour stage.
"""

from typing import NamedTuple

import numpy as np
from numba import njit
from numba.extending import overload

from .jitflags import INTERNAL
from .world import none_type

MAX_NEIGHBOURS = 192  # list width with the grid (a 1.75 m disc holds < 80 robots)


class Lists(NamedTuple):
    """Neighbour lists of one trial: nb[i, :cnt[i]] ascending; with the grid, rebuilt
    every step in the scratch cell_start, cell_items, cell_of (see `grid`)."""

    nb: np.ndarray
    cnt: np.ndarray
    cell_start: np.ndarray
    cell_items: np.ndarray
    cell_of: np.ndarray
    radius_m: float
    use_grid: bool


def width(n_max: int, use_grid: bool) -> int:
    """Columns of the lists for up to n_max robots: every other robot, or with the grid
    the robots within the radius (discs packed at most hexagonally: far fewer than
    MAX_NEIGHBOURS, however large the swarm)."""
    return max(min(n_max - 1, MAX_NEIGHBOURS) if use_grid else n_max - 1, 1)


def cells(width_m: float, height_m: float, radius_m: float) -> int:
    """Cells of the grid of `radius`-wide cells over the arena."""
    return int(np.ceil(width_m / radius_m)) * int(np.ceil(height_m / radius_m))


@njit(cache=True, **INTERNAL)
def prepare(nl, n):
    """Lists for a trial of n robots: the all-pairs lists are filled once here, the grid's
    at every step by `update`."""
    if not nl.use_grid:
        full(n, nl.nb, nl.cnt)


@njit(cache=True, inline="always", **INTERNAL)
def update(nl, x, y, n, p, marker):
    """The neighbour stage: rebuild the grid's lists from the positions x, y (nothing to do
    for all-pairs lists). marker: None when no trial of the engine's batch has enough robots
    for the grid (engine.Scratch.grid): the grid's code is then not compiled."""
    nb = nl.nb
    cnt = nl.cnt
    cell_start = nl.cell_start
    cell_items = nl.cell_items
    cell_of = nl.cell_of
    if nl.use_grid:
        rebuild(
            marker,
            x,
            y,
            n,
            nl.radius_m,
            p.arena.width_m,
            p.arena.height_m,
            nb,
            cnt,
            cell_start,
            cell_items,
            cell_of,
        )


def rebuild(marker, *args):
    """`grid(*args)`; compiled for marker None (a batch that never uses the grid, so never
    reached), nothing."""
    if marker is not None:
        grid(*args)


@overload(rebuild)
def _rebuild(marker, *args):
    if none_type(marker):
        return lambda marker, *args: None
    return lambda marker, *args: grid(*args)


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
    for i in range(n):  # counting sort: each cell's items stay ascending
        c = cell_of[i]
        cell_items[cell_start[c]] = i
        cell_start[c] += 1  # now the start of cell c + 1 ...
    for c in range(n_cells, 0, -1):  # ... so shift back: no scratch array per step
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
                    if (
                        j != i and (x[j] - x[i]) ** 2 + (y[j] - y[i]) ** 2 <= r2 and k < nb.shape[1]
                    ):  # cannot fill up: see MAX_NEIGHBOURS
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
