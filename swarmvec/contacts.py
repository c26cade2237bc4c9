"""Contacts and the prey's floor friction, solved together (thesis 2.2.5, eq. 2.7, 2.8).

Bodies are discs: robots 0..n-1 and the prey (index n) of one trial, with positions
`px, py`, velocities `vx, vy`, radii `rad`, inverse masses `inv_m` and restitutions
`rest` (all shape (n+1,)). Walls are the box [0, W] x [0, H], of infinite mass; the
scenario's obstacles (segments seg[:n_seg], discs disc[:n_disc], obstacles.py) are static
bodies too, each contact with one treated exactly as a wall contact (the same
speculative target, impact rule, restitution min(e_body, e_wall) and solver passes),
along the normal from the body's centre to the obstacle's nearest point.

The thesis's engine (2.2.5) applies eq. 2.8 at predicted positions five times and then
eq. 2.7 once. Applied literally, a pusher that the passes stop against a free prey is
free again once friction has stopped the prey, so it sinks in a little more every step;
and any position correction that moves the prey by its inverse mass creeps a prey that
friction should hold. Here the same ingredients are one sequential-impulse solve
(Catto, "Iterative dynamics with temporal coherence", GDC 2005; the scheme of Box2D and
Chipmunk, the engine of ARGoS's dynamics2d):

* a contact is a constraint on the relative normal velocity v_n = (V_B - V_A).n with an
  accumulated impulse that may never pull (>= 0), so a contact only pushes and only
  while the bodies approach: the thesis's rule "only where (V_B - V_A).n < 0";
* detection at predicted positions (thesis step 2) is a speculative contact: a pair
  apart by `gap` may close it this step but no more, v_n' >= -gap/dt;
* impacts come first: a pair that overlaps at its predicted positions and approaches
  faster than `v_bounce` along the normal between them gets eq. 2.8 once along that
  normal, j = -(1 + e) v_n / (1/m_A + 1/m_B), e = min(e_A, e_B), pairs in order, each
  with the velocities the earlier ones left (the thesis's pass, and
  Guendelman et al. 2003's collision phase). Restitution as a target of the iterated
  solve instead would add energy where three bodies meet at once. Slower approaches are
  inelastic, so a robot resting on the prey under motor push (per-step approach
  F dt / m < 0.08 m/s) does not bounce off it every step (as Box2D's
  b2_velocityThreshold);
* overlap beyond `slop` is removed by a bias velocity beta (depth - slop)/dt in the same
  solve (Baumgarte), so the velocities that move the bodies are the velocities they
  have afterwards, and the motors see the speed the robot really has;
* with robot.sideways=grip (the default is the thesis's skid, physics.py), a robot's
  wheels grip the floor sideways: a friction constraint on its velocity across its
  heading, capped at mu_w m g dt per step. A robot pushing the prey at an angle is then
  held in place by its wheels (and pushes along the contact normal with F / cos(angle));
  pushed harder than its grip, it slides, and its sideways speed persists
  (State.lat_speed) until the grip stops it. Odometry does not see a slip either way
  (the wheels did not turn);
* the prey's floor friction, eq. 2.7, is a friction constraint on the prey's velocity
  whose accumulated impulse is capped at mu m g dt per step, shared across the passes
  (the construction Chipmunk users build from a pivot joint with max force mu m g). A
  push below mu m g is absorbed whole and the prey does not move; alone (no contact)
  the constraint is eq. 2.7 exactly: V <- max(1 - mu g dt / |V|, 0) V.

The contact passes (thesis: five) each sweep the contacts in a fixed order, then the
robots' grip, then the prey's friction; they stop early once a pass changes no velocity
by more than SETTLED. Without
overlap correction (beta = 0) the passes never add kinetic energy: each is a projection
onto constraints that zero velocity satisfies.
"""

import numpy as np
from numba import njit

from . import jitflags  # noqa: F401  (Numba's cache saved under a lock: cachelock.py)
from .geometry import POLY, closest_on_segment, place, point_polygon
from .neighbours import full
from .obstacles import record

# a pass whose every velocity change is below this (m/s) has settled the contacts: further
# passes would only trade round-off (a nanometre per second)
SETTLED = 1e-9


# contacts a body can have with obstacles at once (a box's corner and two pillars; a
# contact beyond is dropped, as any beyond the scratch's capacity)
MAX_OBSTACLE_CONTACTS = 6


def scratch(n_robots, n_obstacles=0, n_vertices=0):
    """Contact scratch arrays for a trial of n_robots robots (and its prey, a polygon of
    n_vertices vertices or, with 0, a disc) among n_obstacles obstacles (segments and
    discs): body a, body b (-1: a wall), normal (a to b), effective mass, target v_n,
    accumulated impulse, restitution of an impact (0: none) and the impact's normal; the
    robots' grip flags and impulses; for a polygon prey, each contact's angular term
    (solve_polygon), the impact's and its effective mass, and the prey's outline now and
    at its predicted pose (geometry.POLY).
    Every robot pair fits up to 33 robots. Beyond, room for 16 pairs per robot: the pair
    filter keeps pairs less than 5 % of their radii (plus two steps' travel of the fastest
    body) apart, and a disc has at most 6 such neighbours of its size unless bodies cross
    a good part of their radius in one step."""
    pairs = n_robots * (n_robots - 1) // 2 if n_robots <= 33 else 16 * n_robots
    cap = pairs + 3 * n_robots + 2 + (n_robots + 1) * min(n_obstacles, MAX_OBSTACLE_CONTACTS)
    if n_vertices > 0:  # a vertex on each axis's wall; a segment's vertices and its two ends
        cap += 2 * n_vertices + (n_vertices + 2) * min(n_obstacles, MAX_OBSTACLE_CONTACTS)
    return (
        np.empty(cap, np.int64),
        np.empty(cap, np.int64),
        np.empty(cap),
        np.empty(cap),
        np.empty(cap),
        np.empty(cap),
        np.empty(cap),
        np.empty(cap),
        np.empty(cap),
        np.empty(cap),
        np.zeros(max(n_robots, 1), np.bool_),
        np.zeros(max(n_robots, 1)),
        np.zeros(cap),
        np.zeros(cap),
        np.zeros(cap),
        np.zeros(2, POLY),
    )


@njit(cache=True)
def _target(gap, dt, slop, beta):
    """The least relative normal velocity a contact must end the step with."""
    if gap >= 0.0:
        return -gap / dt  # speculative: close the gap, no more
    return beta * max(-gap - slop, 0.0) / dt  # push out what overlaps beyond slop


@njit(cache=True, forceinline=True)
def _gather(
    px,
    py,
    vx,
    vy,
    rad,
    inv_m,
    rest,
    n_robots,
    nb,
    cnt,
    width,
    height,
    wall_e,
    dt,
    slop,
    beta,
    v_bounce,
    cs,
    obst,
    with_prey=1,
):
    """Fill the contact scratch `cs` for this step; returns the number of contacts.
    with_prey = 0 leaves out every contact of the prey (a polygon's are solve_polygon's);
    `solve` omits it, so Numba compiles its call with the constant 1 (the disc's code).

    Order (fixed, so a trial's result does not depend on how its pairs were found):
    for each robot a, its neighbours above it ascending, then the prey, then its walls,
    then its obstacles (segments, then discs); the prey's walls and obstacles last. A pair
    is kept when it could touch this step: its gap is under 5 % of r_A + r_B plus twice the
    fastest body's travel in a step (a wall or an obstacle: under 5 % of r plus one travel);
    the others cannot push each other."""
    ca, cb, cnx, cny, ck, ct, cacc, ce, cix, ciy, grip, glat = cs[:12]
    m = 0
    prey = n_robots
    v2max = 0.0
    for a in range(n_robots + 1):
        v2max = max(v2max, vx[a] * vx[a] + vy[a] * vy[a])
    travel = 2.0 * np.sqrt(v2max) * dt  # the most any pair can close this step
    for a in range(n_robots + with_prey):
        if a < n_robots:
            for q in range(cnt[a] + with_prey):
                if q == cnt[a]:
                    b = prey
                else:
                    b = nb[a, q]
                    if b < a:
                        continue  # that pair is robot b's
                dx = px[b] - px[a]
                dy = py[b] - py[a]
                d2 = dx * dx + dy * dy
                reach = 1.05 * (rad[a] + rad[b]) + travel
                if d2 >= reach * reach or d2 == 0.0 or m >= ca.shape[0]:
                    continue
                d = np.sqrt(d2)
                gap = d - rad[a] - rad[b]
                nx = dx / d
                ny = dy / d
                ca[m] = a
                cb[m] = b
                grip[a] = True
                if b < n_robots:
                    grip[b] = True
                cnx[m] = nx
                cny[m] = ny
                ck[m] = 1.0 / (inv_m[a] + inv_m[b])
                ct[m] = _target(gap, dt, slop, beta)
                cacc[m] = 0.0
                # an impact (thesis 2.2.5): overlapping at the predicted positions and
                # approaching along the normal between them, faster than v_bounce
                ce[m] = 0.0
                qx = dx + (vx[b] - vx[a]) * dt
                qy = dy + (vy[b] - vy[a]) * dt
                q2 = qx * qx + qy * qy
                if q2 < (rad[a] + rad[b]) ** 2 and q2 > 0.0:
                    q = np.sqrt(q2)
                    cix[m] = qx / q
                    ciy[m] = qy / q
                    if (vx[b] - vx[a]) * cix[m] + (vy[b] - vy[a]) * ciy[m] < -v_bounce:
                        ce[m] = min(rest[a], rest[b])
                m += 1
        # walls: the nearer wall on each axis, normal pointing out of the arena
        r = rad[a]
        e = min(rest[a], wall_e)
        for axis in range(2):
            if axis == 0:
                pos = px[a]
                vel = vx[a]
                size = width
            else:
                pos = py[a]
                vel = vy[a]
                size = height
            if pos < 0.5 * size:
                gap = pos - r
                sgn = -1.0
            else:
                gap = size - pos - r
                sgn = 1.0
            if gap >= 0.05 * r + 0.5 * travel or m >= ca.shape[0]:
                continue
            vn0 = -sgn * vel  # (V_wall - V_a) . n, n = sgn along the axis
            ca[m] = a
            cb[m] = -1
            if a < n_robots:
                grip[a] = True
            cnx[m] = sgn if axis == 0 else 0.0
            cny[m] = sgn if axis == 1 else 0.0
            ck[m] = 1.0 / inv_m[a]
            ct[m] = _target(gap, dt, slop, beta)
            cacc[m] = 0.0
            # an impact: the predicted position crosses the wall, faster than v_bounce
            ce[m] = e if vn0 < -v_bounce and gap + vn0 * dt < 0.0 else 0.0
            cix[m] = cnx[m]
            ciy[m] = cny[m]
            m += 1
        # obstacles: the normal from the centre to the nearest point; an impact, as between
        # two bodies, along the normal at the predicted position (thesis 2.2.5)
        if obst is None:  # a batch without obstacles: Numba compiles none of this (its type)
            continue
        n_seg = obst.n_seg
        n_disc = obst.n_disc
        if n_seg + n_disc == 0:
            continue
        seg = obst.seg
        disc = obst.disc
        for k in range(n_seg + n_disc):
            cx = px[a] + vx[a] * dt  # the predicted centre
            cy = py[a] + vy[a] * dt
            if k < n_seg:
                x0, y0, x1, y1 = seg[k, 0], seg[k, 1], seg[k, 2], seg[k, 3]
                qx, qy = closest_on_segment(px[a], py[a], x0, y0, x1, y1)
                fx, fy = closest_on_segment(cx, cy, x0, y0, x1, y1)
                ro = 0.0
            else:
                qx = fx = disc[k - n_seg, 0]
                qy = fy = disc[k - n_seg, 1]
                ro = disc[k - n_seg, 2]
            dx = qx - px[a]
            dy = qy - py[a]
            d2 = dx * dx + dy * dy
            reach = 1.05 * r + ro + 0.5 * travel
            if d2 >= reach * reach or d2 == 0.0 or m >= ca.shape[0]:
                continue
            d = np.sqrt(d2)
            fx -= cx
            fy -= cy
            # written here, not in a helper taking `cs`: unpacking it again costs every
            # call of _gather a reference count per array, obstacles or none
            ca[m] = a
            cb[m] = -1
            if a < n_robots:
                grip[a] = True
            cnx[m] = dx / d
            cny[m] = dy / d
            ck[m] = 1.0 / inv_m[a]
            ct[m] = _target(d - r - ro, dt, slop, beta)
            cacc[m] = 0.0
            # an impact: overlapping at the predicted position (within r, plus a disc's
            # radius), approaching faster than v_bounce
            ce[m] = 0.0
            f2 = fx * fx + fy * fy
            if f2 < (r + ro) * (r + ro) and f2 > 0.0:
                f = np.sqrt(f2)
                cix[m] = fx / f
                ciy[m] = fy / f
                if -(vx[a] * cix[m] + vy[a] * ciy[m]) < -v_bounce:
                    ce[m] = e
            m += 1
    return m


@njit(cache=True, inline="always")
def _grip_start(n_robots, vx, vy, hx, hy, grip_budget, grip, glat):
    """Robots sliding sideways are gripped, touching or not; no grip impulse taken yet."""
    for i in range(n_robots):
        grip[i] = grip_budget > 0.0 and -vx[i] * hy[i] + vy[i] * hx[i] != 0.0
        glat[i] = 0.0


@njit(cache=True, inline="always")
def _grip_pass(n_robots, vx, vy, hx, hy, inv_m, grip_budget, grip, glat):
    """One pass of the wheels' sideways grip: a capped impulse across each gripped robot's
    heading (glat: taken so far this step). Returns whether a velocity changed by more
    than SETTLED."""
    changed = False
    for i in range(n_robots):
        if grip[i]:
            lat = -vx[i] * hy[i] + vy[i] * hx[i]
            g = glat[i] - lat / inv_m[i]
            g = min(max(g, -grip_budget), grip_budget)
            j = g - glat[i]
            if j != 0.0:
                glat[i] = g
                vx[i] -= j * hy[i] * inv_m[i]
                vy[i] += j * hx[i] * inv_m[i]
                changed |= abs(j) * inv_m[i] > SETTLED
    return changed


@njit(cache=True, inline="always")
def _floor_pass(vx, vy, prey, m_prey, inv_m_prey, budget, fx, fy):
    """One pass of the floor's friction on the prey (eq. 2.7 as a capped impulse): (fx, fy)
    taken so far this step; stop the prey if the budget left allows it (held: stopped
    exactly, eq. 2.7's max(., 0)), else take the whole budget against the motion (and a NaN
    velocity stays NaN, to be caught). Returns the impulse taken and whether the prey's
    velocity changed by more than SETTLED."""
    gx = fx - m_prey * vx[prey]
    gy = fy - m_prey * vy[prey]
    g = np.sqrt(gx * gx + gy * gy)
    if g <= budget:
        nvx = 0.0
        nvy = 0.0
    else:
        gx *= budget / g
        gy *= budget / g
        nvx = vx[prey] + (gx - fx) * inv_m_prey
        nvy = vy[prey] + (gy - fy) * inv_m_prey
    moved = max(abs(nvx - vx[prey]), abs(nvy - vy[prey])) > SETTLED
    vx[prey] = nvx
    vy[prey] = nvy
    return gx, gy, moved


@njit(cache=True, forceinline=True)
def solve(
    px,
    py,
    vx,
    vy,
    rad,
    inv_m,
    rest,
    n_robots,
    nb,
    cnt,
    width,
    height,
    wall_e,
    iters,
    dt,
    friction_budget,
    slop,
    beta,
    v_bounce,
    hx,
    hy,
    grip_budget,
    cs,
    obst,
):
    """Velocities of robots 0..n_robots-1 and the prey (index n_robots) after this step's
    contacts, the prey's floor friction and the robots' wheel grip, in place on vx, vy
    (see the module doc).

    nb, cnt: ascending neighbour lists (neighbours.py); friction_budget: mu m g dt (N s),
    the most floor friction can take from the prey's momentum this step; slop (m), beta
    (1/step) and v_bounce (m/s): position-error tolerance, its correction rate, and the
    impact speed from which contacts rebound; hx, hy: (n_robots,) the robots' headings as
    unit vectors; grip_budget: mu_w m g dt (N s), the most sideways impulse a robot's wheels
    take this step (0: no grip); cs: `scratch(n_robots, number of obstacles)`; obst: the
    obstacles, an obstacles.DTYPE record (one pointer to pass, however many there are), or
    None (world.obstacles_of: a batch with none).
    Returns the number of contact passes made."""
    ca, cb, cnx, cny, ck, ct, cacc, ce, cix, ciy, grip, glat = cs[:12]
    _grip_start(n_robots, vx, vy, hx, hy, grip_budget, grip, glat)
    m = _gather(
        px,
        py,
        vx,
        vy,
        rad,
        inv_m,
        rest,
        n_robots,
        nb,
        cnt,
        width,
        height,
        wall_e,
        dt,
        slop,
        beta,
        v_bounce,
        cs,
        obst,
    )
    # impacts: eq. 2.8 once per impacting pair, in order
    for c in range(m):
        if ce[c] > 0.0:
            a = ca[c]
            b = cb[c]
            if b >= 0:
                vn = (vx[b] - vx[a]) * cix[c] + (vy[b] - vy[a]) * ciy[c]
            else:
                vn = -(vx[a] * cix[c] + vy[a] * ciy[c])
            if vn < 0.0:  # still approaching after the impacts before it
                j = -(1.0 + ce[c]) * vn * ck[c]  # eq. 2.8a
                vx[a] -= j * cix[c] * inv_m[a]  # eq. 2.8b
                vy[a] -= j * ciy[c] * inv_m[a]
                if b >= 0:
                    vx[b] += j * cix[c] * inv_m[b]  # eq. 2.8c
                    vy[b] += j * ciy[c] * inv_m[b]
    prey = n_robots
    m_prey = 1.0 / inv_m[prey] if inv_m[prey] > 0.0 else 0.0
    fx = 0.0  # floor friction impulse taken so far this step (N s)
    fy = 0.0
    passes = 0
    for _ in range(iters):
        passes += 1
        changed = False
        for c in range(m):
            a = ca[c]
            b = cb[c]
            nx = cnx[c]
            ny = cny[c]
            if b >= 0:
                vn = (vx[b] - vx[a]) * nx + (vy[b] - vy[a]) * ny
            else:
                vn = -(vx[a] * nx + vy[a] * ny)
            acc = max(cacc[c] + (ct[c] - vn) * ck[c], 0.0)  # a contact never pulls
            j = acc - cacc[c]
            if j != 0.0:
                cacc[c] = acc
                vx[a] -= j * nx * inv_m[a]
                vy[a] -= j * ny * inv_m[a]
                dv = abs(j) * inv_m[a]
                if b >= 0:
                    vx[b] += j * nx * inv_m[b]
                    vy[b] += j * ny * inv_m[b]
                    dv += abs(j) * inv_m[b]
                changed |= dv > SETTLED
        if grip_budget > 0.0:
            changed |= _grip_pass(n_robots, vx, vy, hx, hy, inv_m, grip_budget, grip, glat)
        if friction_budget > 0.0 and m_prey > 0.0:
            # eq. 2.7 as a capped impulse: stop the prey if the budget left allows it
            fx, fy, moved = _floor_pass(vx, vy, prey, m_prey, inv_m[prey], friction_budget, fx, fy)
            changed |= moved
        if not changed:  # settled: the remaining passes would change nothing that matters
            break
    return passes


def solve_all(
    px,
    py,
    vx,
    vy,
    rad,
    inv_m,
    rest,
    n_bodies,
    width,
    height,
    wall_e,
    iters,
    dt,
    friction_budget,
    slop,
    beta,
    v_bounce,
    hx,
    hy,
    grip_budget,
    obst=None,
):
    """`solve` over all pairs of n_bodies bodies, the last one the prey (tests, tools),
    among the obstacles `obst` (an obstacles.record; None: none)."""
    n = n_bodies - 1
    nb = np.empty((max(n, 1), max(n - 1, 1)), np.int64)
    cnt = np.zeros(max(n, 1), np.int64)
    full(n, nb, cnt)
    o = record() if obst is None else obst
    return solve(
        px,
        py,
        vx,
        vy,
        rad,
        inv_m,
        rest,
        n,
        nb,
        cnt,
        width,
        height,
        wall_e,
        iters,
        dt,
        friction_budget,
        slop,
        beta,
        v_bounce,
        hx,
        hy,
        grip_budget,
        scratch(n, int(o.n_seg + o.n_disc)),
        o,
    )


@njit(cache=True)
def max_overlap(px, py, rad, n_robots, nb, cnt):
    """Deepest overlap (m) between any two bodies (robots and the prey, index n_robots)."""
    worst = 0.0
    prey = n_robots
    for a in range(n_robots):
        for q in range(cnt[a] + 1):
            b = prey if q == cnt[a] else nb[a, q]
            if b < a:
                continue
            d = np.sqrt((px[b] - px[a]) ** 2 + (py[b] - py[a]) ** 2)
            worst = max(worst, rad[a] + rad[b] - d)
    return worst


# ---- a polygon prey (shapes.py): contacts with a rotational term --------------------------
#
# The prey is a convex polygon turning at om (rad/s) with inverse moment of inertia inv_i.
# A contact's relative normal velocity gains the prey's rotation at its contact point,
# (om x r).n = om (r x n), r from the centroid: v_n = (V_B - V_A).n + cw om, with
# cw = r x n when the prey is body b and -(r x n) when it is body a (its walls and
# obstacles); an impulse j changes om by j cw inv_i, and the effective mass becomes
# 1 / (1/m_A + 1/m_B + cw^2 inv_i): eq. 2.8 with the angular term,
# j = -(1 + e) v_n / (1/m_A + 1/m_B + (r x n)^2 / I). Robots stay frictionless discs: a
# contact pushes them through their centres and does not turn them.
#
# Contacts: a robot (a disc) with the polygon along the normal from the polygon's nearest
# boundary point (inside it, the edge it is least deep behind); the polygon's vertices with
# the arena's walls and with a segment's interior (the segment's side the centroid is on);
# a segment's two ends and a pillar with the polygon as a robot is. Impacts as for discs:
# overlapping at the predicted poses (x + v dt, th + om dt), approaching faster than
# v_bounce along the normal there.


@njit(cache=True, inline="always")
def _put(m, a, b, nx, ny, cw, k, gap, dt, slop, beta, cs):
    """Write contact m (bodies a, b; normal n; angular term cw; effective mass k), with no
    impact yet (its impact normal and angular term default to the contact's)."""
    ca, cb, cnx, cny, ck, ct, cacc, ce, cix, ciy, grip, glat, cw_, cwi, cki, polys = cs
    ca[m] = a
    cb[m] = b
    cnx[m] = nx
    cny[m] = ny
    cw_[m] = cw
    ck[m] = k
    ct[m] = _target(gap, dt, slop, beta)
    cacc[m] = 0.0
    ce[m] = 0.0
    cix[m] = nx
    ciy[m] = ny
    cwi[m] = cw
    cki[m] = k


@njit(cache=True)
def _cross(rx, ry, nx, ny):
    return rx * ny - ry * nx


@njit(cache=True)
def _gather_polygon(
    m,
    px,
    py,
    vx,
    vy,
    rad,
    inv_m,
    rest,
    n_robots,
    width,
    height,
    wall_e,
    dt,
    slop,
    beta,
    v_bounce,
    om,
    inv_i,
    cs,
    obst,
):
    """Append the polygon prey's contacts to `cs` (after the robots' own, contacts m on);
    the outlines polys[0] (now) and polys[1] (predicted) must be placed. Returns the new
    number of contacts. Kept, as for discs, when the gap is under 5 % of the sizes plus
    what the bodies can close this step (the prey's fastest rim point: |V| + |om| R)."""
    ca, cb, cnx, cny, ck, ct, cacc, ce, cix, ciy, grip, glat, cw, cwi, cki, polys = cs
    q = polys[0]
    f = polys[1]
    prey = n_robots
    cap = ca.shape[0]
    ip = inv_m[prey]
    bound = 0.0
    for k in range(q.n):
        bound = max(bound, (q.v[k, 0] - q.x) ** 2 + (q.v[k, 1] - q.y) ** 2)
    bound = np.sqrt(bound)
    v2max = 0.0
    for a in range(n_robots):
        v2max = max(v2max, vx[a] * vx[a] + vy[a] * vy[a])
    own = (np.sqrt(vx[prey] ** 2 + vy[prey] ** 2) + abs(om) * bound) * dt  # the rim's travel
    travel = np.sqrt(v2max) * dt + own
    e_wall = min(rest[prey], wall_e)
    # robots
    for a in range(n_robots):
        d, ox, oy, qx, qy = point_polygon(px[a], py[a], q)
        gap = d - rad[a]
        if gap >= 0.05 * (rad[a] + bound) + travel or m >= cap:
            continue
        nx = -ox  # from the robot into the prey
        ny = -oy
        c = _cross(qx - q.x, qy - q.y, nx, ny)
        _put(m, a, prey, nx, ny, c, 1.0 / (inv_m[a] + ip + c * c * inv_i), gap, dt, slop, beta, cs)
        grip[a] = True
        fd, fx, fy, gx, gy = point_polygon(px[a] + vx[a] * dt, py[a] + vy[a] * dt, f)
        if fd < rad[a]:  # overlapping at the predicted poses: an impact if fast enough
            c = _cross(gx - f.x, gy - f.y, -fx, -fy)
            vn = -(vx[prey] - vx[a]) * fx - (vy[prey] - vy[a]) * fy + om * c
            if vn < -v_bounce:
                ce[m] = min(rest[a], rest[prey])
                cix[m] = -fx
                ciy[m] = -fy
                cwi[m] = c
                cki[m] = 1.0 / (inv_m[a] + ip + c * c * inv_i)
        m += 1
    # the arena's walls: each vertex against the nearer wall on each axis (the centroid's)
    for axis in range(2):
        if axis == 0:
            near_lo = q.x < 0.5 * width
            size = width
        else:
            near_lo = q.y < 0.5 * height
            size = height
        sgn = -1.0 if near_lo else 1.0
        nx = sgn if axis == 0 else 0.0
        ny = sgn if axis == 1 else 0.0
        for k in range(q.n):
            pos = q.v[k, axis]
            gap = pos if near_lo else size - pos
            if gap >= 0.05 * bound + own or m >= cap:
                continue
            c = -_cross(q.v[k, 0] - q.x, q.v[k, 1] - q.y, nx, ny)
            _put(m, prey, -1, nx, ny, c, 1.0 / (ip + c * c * inv_i), gap, dt, slop, beta, cs)
            # an impact: the vertex crosses the wall at the predicted pose, approaching there
            fpos = f.v[k, axis]
            if (fpos if near_lo else size - fpos) < 0.0:
                ci = -_cross(f.v[k, 0] - f.x, f.v[k, 1] - f.y, nx, ny)
                if -(vx[prey] * nx + vy[prey] * ny) + om * ci < -v_bounce:
                    ce[m] = e_wall
                    cwi[m] = ci
                    cki[m] = 1.0 / (ip + ci * ci * inv_i)
            m += 1
    # obstacles
    n_seg = obst.n_seg
    for j in range(n_seg + obst.n_disc):
        if j < n_seg:
            x0, y0, x1, y1 = obst.seg[j, 0], obst.seg[j, 1], obst.seg[j, 2], obst.seg[j, 3]
            ex = x1 - x0
            ey = y1 - y0
            L = np.sqrt(ex * ex + ey * ey)
            ux = ex / L
            uy = ey / L
            side = 1.0 if (q.x - x0) * -uy + (q.y - y0) * ux >= 0.0 else -1.0
            nx = side * uy  # from the prey towards the segment: against its side's normal
            ny = -side * ux
            for k in range(q.n):  # the polygon's vertices against the segment's interior
                wx = q.v[k, 0] - x0
                wy = q.v[k, 1] - y0
                t = wx * ux + wy * uy
                if t < 0.0 or t > L:
                    continue
                gap = -(wx * nx + wy * ny)
                if gap >= 0.05 * bound + own or m >= cap:
                    continue
                c = -_cross(q.v[k, 0] - q.x, q.v[k, 1] - q.y, nx, ny)
                _put(m, prey, -1, nx, ny, c, 1.0 / (ip + c * c * inv_i), gap, dt, slop, beta, cs)
                fx = f.v[k, 0] - x0
                fy = f.v[k, 1] - y0
                ft = fx * ux + fy * uy
                if ft >= 0.0 and ft <= L and fx * nx + fy * ny > 0.0:  # crossed it, predicted
                    ci = -_cross(f.v[k, 0] - f.x, f.v[k, 1] - f.y, nx, ny)
                    vn = -(vx[prey] * nx + vy[prey] * ny) + om * ci
                    if vn < -v_bounce:
                        ce[m] = e_wall
                        cwi[m] = ci
                        cki[m] = 1.0 / (ip + ci * ci * inv_i)
                m += 1
            n_pts = 2
        else:
            n_pts = 1
        for e in range(n_pts):  # a segment's ends and a pillar against the polygon
            if j < n_seg:
                cx = obst.seg[j, 2 * e]
                cy = obst.seg[j, 2 * e + 1]
                ro = 0.0
            else:
                cx = obst.disc[j - n_seg, 0]
                cy = obst.disc[j - n_seg, 1]
                ro = obst.disc[j - n_seg, 2]
            d, ox, oy, qx, qy = point_polygon(cx, cy, q)
            gap = d - ro
            if gap >= 0.05 * (bound + ro) + own or m >= cap:
                continue
            c = -_cross(qx - q.x, qy - q.y, ox, oy)
            _put(m, prey, -1, ox, oy, c, 1.0 / (ip + c * c * inv_i), gap, dt, slop, beta, cs)
            fd, fx, fy, gx, gy = point_polygon(cx, cy, f)
            if fd < ro:
                ci = -_cross(gx - f.x, gy - f.y, fx, fy)
                vn = -(vx[prey] * fx + vy[prey] * fy) + om * ci
                if vn < -v_bounce:
                    ce[m] = e_wall
                    cix[m] = fx
                    ciy[m] = fy
                    cwi[m] = ci
                    cki[m] = 1.0 / (ip + ci * ci * inv_i)
            m += 1
    return m


@njit(cache=True)
def solve_polygon(
    px,
    py,
    vx,
    vy,
    rad,
    inv_m,
    rest,
    n_robots,
    nb,
    cnt,
    width,
    height,
    wall_e,
    iters,
    dt,
    friction_budget,
    slop,
    beta,
    v_bounce,
    hx,
    hy,
    grip_budget,
    cs,
    obst,
    th,
    om,
    body,
    spin_budget,
):
    """`solve` with the prey (index n_robots) a convex polygon (shapes.DTYPE record `body`)
    at angle th turning at om: returns (the number of passes, its angular velocity after
    the solve); vx, vy in place as in `solve`; rad[n_robots] is not read.

    The floor's friction on the prey is two capped impulses, decoupled: the translational
    one of `solve` (mu m g dt, eq. 2.7) and a rotational one on om capped at spin_budget =
    mu m g r_eff dt (N m s), r_eff the footprint's mean distance from the centroid
    (shapes.py): what uniform pressure gives for a pure translation and a pure rotation
    about the centroid, shared across the passes likewise (in Chipmunk: a pivot joint with
    max force mu m g and a gear joint with max torque mu m g r_eff)."""
    ca, cb, cnx, cny, ck, ct, cacc, ce, cix, ciy, grip, glat, cw, cwi, cki, polys = cs
    _grip_start(n_robots, vx, vy, hx, hy, grip_budget, grip, glat)
    m = _gather(
        px,
        py,
        vx,
        vy,
        rad,
        inv_m,
        rest,
        n_robots,
        nb,
        cnt,
        width,
        height,
        wall_e,
        dt,
        slop,
        beta,
        v_bounce,
        cs,
        obst,
        0,
    )
    for c in range(m):  # the robots' own contacts do not turn the prey
        cw[c] = 0.0
        cwi[c] = 0.0
        cki[c] = ck[c]
    prey = n_robots
    inv_i = 1.0 / body.inertia_kgm2
    place(polys[0], body, px[prey], py[prey], th)
    place(polys[1], body, px[prey] + vx[prey] * dt, py[prey] + vy[prey] * dt, th + om * dt)
    m = _gather_polygon(
        m,
        px,
        py,
        vx,
        vy,
        rad,
        inv_m,
        rest,
        n_robots,
        width,
        height,
        wall_e,
        dt,
        slop,
        beta,
        v_bounce,
        om,
        inv_i,
        cs,
        obst,
    )
    # impacts and passes as in `solve`, with the prey's angular terms (cw, cwi, om): kept
    # apart from `solve`'s loops, which would otherwise carry them for every disc prey;
    # the grip and the floor's friction are the same helpers
    # impacts: eq. 2.8 with the angular term, once per impacting pair, in order
    for c in range(m):
        if ce[c] > 0.0:
            a = ca[c]
            b = cb[c]
            if b >= 0:
                vn = (vx[b] - vx[a]) * cix[c] + (vy[b] - vy[a]) * ciy[c]
            else:
                vn = -(vx[a] * cix[c] + vy[a] * ciy[c])
            vn += cwi[c] * om
            if vn < 0.0:
                j = -(1.0 + ce[c]) * vn * cki[c]  # eq. 2.8a
                vx[a] -= j * cix[c] * inv_m[a]  # eq. 2.8b
                vy[a] -= j * ciy[c] * inv_m[a]
                if b >= 0:
                    vx[b] += j * cix[c] * inv_m[b]  # eq. 2.8c
                    vy[b] += j * ciy[c] * inv_m[b]
                om += j * cwi[c] * inv_i
    m_prey = 1.0 / inv_m[prey]
    i_prey = body.inertia_kgm2
    fx = 0.0  # floor friction impulse taken so far this step (N s), and its torque (N m s)
    fy = 0.0
    fr = 0.0
    passes = 0
    for _ in range(iters):
        passes += 1
        changed = False
        for c in range(m):
            a = ca[c]
            b = cb[c]
            nx = cnx[c]
            ny = cny[c]
            if b >= 0:
                vn = (vx[b] - vx[a]) * nx + (vy[b] - vy[a]) * ny
            else:
                vn = -(vx[a] * nx + vy[a] * ny)
            vn += cw[c] * om
            acc = max(cacc[c] + (ct[c] - vn) * ck[c], 0.0)  # a contact never pulls
            j = acc - cacc[c]
            if j != 0.0:
                cacc[c] = acc
                vx[a] -= j * nx * inv_m[a]
                vy[a] -= j * ny * inv_m[a]
                dv = abs(j) * inv_m[a]
                if b >= 0:
                    vx[b] += j * nx * inv_m[b]
                    vy[b] += j * ny * inv_m[b]
                    dv += abs(j) * inv_m[b]
                dw = j * cw[c] * inv_i
                om += dw
                changed |= dv + abs(dw) * body.bound_m > SETTLED  # (the rim's change)
        if grip_budget > 0.0:
            changed |= _grip_pass(n_robots, vx, vy, hx, hy, inv_m, grip_budget, grip, glat)
        if friction_budget > 0.0:
            # eq. 2.7 as a capped impulse (as in `solve`)
            fx, fy, moved = _floor_pass(vx, vy, prey, m_prey, inv_m[prey], friction_budget, fx, fy)
            changed |= moved
        if spin_budget > 0.0:
            # the floor's torque, capped likewise: stop the spin if the budget left allows
            g = fr - i_prey * om
            if abs(g) <= spin_budget:
                nom = 0.0
            else:
                g = spin_budget if g > 0.0 else -spin_budget
                nom = om + (g - fr) * inv_i
            changed |= abs(nom - om) * body.bound_m > SETTLED
            om = nom
            fr = g
        if not changed:
            break
    return passes, om
