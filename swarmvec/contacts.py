"""Collision detection at predicted positions and impulse response (thesis 2.2.5,
eq. 2.8), and the prey's floor friction (eq. 2.7).

Bodies are circles: robots 0..n-1 and the prey (index n) of one trial, with
positions `px, py`, velocities `vx, vy`, radii `rad`, inverse masses `inv_m`
and restitutions `rest` (all shape (n+1,)). Walls are the box [0, W] x [0, H]
with infinite mass.
"""
import numpy as np
from numba import njit

from .neighbours import full


@njit(cache=True, inline="always")
def pair_impulse(pax, pay, pbx, pby, vax, vay, vbx, vby, ra, rb, inv_a, inv_b, e, dt):
    """Impulse j along n (A to B) for one pair, eq. 2.8a; 0 if the pair does not
    overlap at its predicted positions or is not approaching."""
    dx = (pbx + vbx * dt) - (pax + vax * dt)
    dy = (pby + vby * dt) - (pay + vay * dt)
    d2 = dx * dx + dy * dy
    rr = ra + rb
    if d2 >= rr * rr or d2 == 0.0:
        return 0.0, 0.0, 0.0
    d = np.sqrt(d2)
    nx = dx / d
    ny = dy / d
    vrel = (vbx - vax) * nx + (vby - vay) * ny
    if vrel >= 0.0:          # separating: no impulse (thesis: only where (V_B - V_A).n < 0)
        return 0.0, nx, ny
    return -(1.0 + e) * vrel / (inv_a + inv_b), nx, ny


@njit(cache=True)
def resolve(px, py, vx, vy, rad, inv_m, rest, n_bodies, width, height, wall_e, iters, dt):
    """Repeat detection and response `iters` times (thesis: five), in place on vx, vy,
    over all pairs of bodies. Returns the number of impulses applied."""
    nb, cnt = _all_pairs(n_bodies - 1)
    return resolve_nb(px, py, vx, vy, rad, inv_m, rest, n_bodies - 1, nb, cnt, width, height,
                      wall_e, iters, dt)


@njit(cache=True)
def resolve_nb(px, py, vx, vy, rad, inv_m, rest, n_robots, nb, cnt, width, height, wall_e, iters,
               dt):
    """resolve for robots 0..n_robots-1 and the prey (index n_robots), robot pairs taken
    from the ascending neighbour lists nb[a, :cnt[a]] (neighbours.py): the same pairs in
    the same order as all pairs, less those too far apart to touch."""
    hits = 0
    prey = n_robots
    for _ in range(iters):
        before = hits
        for a in range(n_robots + 1):
            if a < n_robots:
                for q in range(cnt[a] + 1):
                    b = _partner(a, q, nb, cnt, prey)
                    if b < 0:
                        continue
                    e = min(rest[a], rest[b])
                    j, nx, ny = pair_impulse(px[a], py[a], px[b], py[b], vx[a], vy[a], vx[b], vy[b],
                                             rad[a], rad[b], inv_m[a], inv_m[b], e, dt)
                    if j > 0.0:
                        vx[a] -= j * nx * inv_m[a]     # eq. 2.8b
                        vy[a] -= j * ny * inv_m[a]
                        vx[b] += j * nx * inv_m[b]     # eq. 2.8c
                        vy[b] += j * ny * inv_m[b]
                        hits += 1
            hits += wall_impulse(a, px, py, vx, vy, rad, rest, width, height, wall_e, dt)
        if hits == before:      # nothing changed: the remaining passes would find the same
            break
    return hits


@njit(cache=True)
def _all_pairs(n):
    nb = np.empty((max(n, 1), max(n - 1, 1)), np.int64)
    cnt = np.zeros(max(n, 1), np.int64)
    full(n, nb, cnt)
    return nb, cnt


@njit(cache=True, inline="always")
def _partner(a, q, nb, cnt, prey):
    """The q-th partner of robot a: its neighbours above it, ascending, then the prey;
    -1 for a neighbour below it (that pair is robot b's)."""
    if q == cnt[a]:
        return prey
    b = nb[a, q]
    return b if b > a else -1


@njit(cache=True, inline="always")
def wall_impulse(a, px, py, vx, vy, rad, rest, width, height, wall_e, dt):
    """eq. 2.8 against a wall of infinite mass: v.n -> -e v.n where the predicted
    position crosses the wall and the body moves into it."""
    e = min(rest[a], wall_e)
    r = rad[a]
    hits = 0
    qx = px[a] + vx[a] * dt
    qy = py[a] + vy[a] * dt
    if (qx < r and vx[a] < 0.0) or (qx > width - r and vx[a] > 0.0):
        vx[a] = -e * vx[a]
        hits += 1
    if (qy < r and vy[a] < 0.0) or (qy > height - r and vy[a] > 0.0):
        vy[a] = -e * vy[a]
        hits += 1
    return hits


@njit(cache=True, inline="always")
def floor_friction(vx, vy, mu, grav, dt):
    """Prey-floor friction as micro-impulses, eq. 2.7: V <- max(1 - mu g dt / |V|, 0) V."""
    speed = np.sqrt(vx * vx + vy * vy)
    if speed == 0.0:
        return 0.0, 0.0
    f = max(1.0 - mu * grav * dt / speed, 0.0)
    return f * vx, f * vy


@njit(cache=True)
def separate(px, py, rad, inv_m, n_bodies, slop):
    """Position projection over all pairs of bodies (see separate_nb)."""
    nb, cnt = _all_pairs(n_bodies - 1)
    return separate_nb(px, py, rad, inv_m, n_bodies - 1, nb, cnt, slop)


@njit(cache=True)
def separate_nb(px, py, rad, inv_m, n_robots, nb, cnt, slop):
    """Position projection after the positions advance: pairs still overlapping by more
    than `slop` (m) are moved apart along their normal, in inverse proportion to mass.
    Bodies: robots 0..n_robots-1 (pairs from the neighbour lists) and the prey.

    Not in the thesis: its five impulse iterations do not always converge when a robot
    is wedged between others and the prey under motor push, and the residual overlap
    then accumulates step after step until bodies pass through each other. Velocities
    are not touched, so no momentum or energy is added. Returns the largest overlap
    found (m) before correction."""
    worst = 0.0
    prey = n_robots
    for a in range(n_robots):
        for q in range(cnt[a] + 1):
            b = _partner(a, q, nb, cnt, prey)
            if b < 0:
                continue
            dx = px[b] - px[a]
            dy = py[b] - py[a]
            rr = rad[a] + rad[b]
            d2 = dx * dx + dy * dy
            if d2 >= rr * rr:
                continue
            d = np.sqrt(d2)
            depth = rr - d
            worst = max(worst, depth)
            if depth <= slop or d == 0.0:
                continue
            k = (depth - slop) / (inv_m[a] + inv_m[b]) / d
            px[a] -= k * inv_m[a] * dx
            py[a] -= k * inv_m[a] * dy
            px[b] += k * inv_m[b] * dx
            py[b] += k * inv_m[b] * dy
    return worst
