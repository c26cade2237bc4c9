"""The batch engine: one jitted call advances every trial of a batch up to a step
limit, the time loop inside, each trial stopping on its own.

A step of a trial is a short pipeline of stages, each in the module of its concern
(thesis 2.3, Fig. 2.1, 2.2.5):

  neighbours.update   who is near whom (the grid, for large swarms)
  sensors.sense       camera of every robot, on the last step's LEDs; IR and bumpers of
                      the robots whose state reads them
  fsm.decide          percepts, events, FSM transitions, the LEDs shown from now on
  behaviours.act      each state's motor primitive -> motor voltages
  physics.step        motors and body dynamics (eq. 2.2, 2.5, 2.6), contacts (eq. 2.8),
                      prey-floor friction (eq. 2.7), positions
  odometry.update     the wheels' rotation into the pose estimate (2.2.3)
  metrics.step        path length, records, termination

The stages read the trial's robot rows (state.Robots), its readings (sensors.Readings),
neighbour lists (neighbours.Lists) and tables (fsm.Tables): small named tuples of
views of the batch's State and of the worker's Scratch. The engine is compiled without
Numba's reference counting (`_nrt=False`, jitflags.py): it allocates nothing, so handing
arrays from stage to stage costs nothing (the counting was half of its LLVM IR; without it
a step is 1.1-1.25x faster and the cold compile 11 % shorter: README, Speed). A stage
takes the fields it needs into locals at its top.

Parallelism: `advance` runs one worker per thread (numba.get_num_threads(); Python
threads, each in the jitted `_work` with the GIL released). Workers take trials one at
a time as they finish one (an atomic counter): a worker that drew short trials takes
more of them, so every core stays busy to the end of a chunk. (Numba's prange would
split the trials into fixed blocks, one per thread, and its parallel compilation costs
more than the rest of the engine.) Everything a trial computes depends only on its own
arrays and its seed, so a trial is bit-identical alone, in any batch, on any number of
threads. A trial runs in its worker's own robot rows (Scratch.rows), copied in when it
starts and back when it stops: the State's rows of neighbouring trials share cache lines,
and two workers writing them every step slowed each other by a fifth (false sharing).
For the same reason each worker's Scratch lies in a block of memory of its own (_private).
"""

import gc
import threading
import time
from contextlib import contextmanager
from typing import NamedTuple

import numba
import numpy as np
from llvmlite import ir
from numba import njit
from numba.core import cgutils, types
from numba.extending import intrinsic

from . import behaviours, camera, contacts, fsm, metrics, neighbours, odometry, physics, sensors
from . import state as S
from . import world as W
from .jitflags import INTERNAL
from .metrics import STATUS_NONFINITE, STATUS_OK  # noqa: F401  (the engine's statuses)
from .physics import step as physics_step
from .rng import robot_key
from .shapes import POLYGON
from .world import World

SLACK_M = 0.05  # neighbour radius beyond the farthest reach: each body's motion within a
# step (contacts test predicted positions, project at the new ones), rounding

# stages and trial phases of the profile (advance(..., profile=...), experiments/profile_stages.py)
STAGES = ("neighbours", "sense", "decide", "act", "physics", "odometry", "metrics")
PHASES = ("search", "gathering", "pushing", "near_wall")


class Scratch(NamedTuple):
    """Working memory of one worker thread (rewritten by every trial it runs): readings
    (sensors.Readings), neighbour lists (neighbours.Lists), motor voltages, the physics
    step's bodies (robots, then the prey), the robots' headings as unit vectors and the
    contact solver's scratch (contacts.scratch), and the robots' random-number keys."""

    ir: np.ndarray  # (n_robots, 2)
    bump: np.ndarray  # (n_robots,) int64
    cam: np.ndarray  # (n_robots, camera.N_CF)
    alpha: np.ndarray  # (n_robots,)
    nb: np.ndarray  # (n_robots, width) int64
    nb_cnt: np.ndarray  # (n_robots,) int64
    cell_start: np.ndarray  # (n_cells + 1,) int64
    cell_items: np.ndarray  # (n_robots,) int64
    cell_of: np.ndarray  # (n_robots,) int64
    u_l: np.ndarray  # (n_robots,) V
    u_r: np.ndarray
    bx: np.ndarray  # (n_robots + 1,) m
    by: np.ndarray
    bvx: np.ndarray  # m/s
    bvy: np.ndarray
    brad: np.ndarray  # m
    binv: np.ndarray  # 1/kg
    brest: np.ndarray
    prey: np.ndarray  # (6,): x, y, vx, vy, angle, angular velocity
    hx: np.ndarray  # (n_robots,)
    hy: np.ndarray
    contacts: tuple  # contacts.scratch(n_robots)
    keys: np.ndarray  # (n_robots,) uint64
    # (1,) geometry.POLY: a polygon prey's outline this step (n = 0: a disc); None when no
    # grid point has a polygon prey: the engine is then compiled without the polygon's
    # geometry (world.polygon_of)
    poly: np.ndarray | None
    rows: S.Robots  # the running trial's robot rows, (n_robots,) each
    occupancy: np.ndarray  # (n_states,) int64, its State.occupancy row
    entries: np.ndarray  # (n_states,) int32, its State.entries row
    # None when no grid point has an obstacle: the engine is then compiled without their
    # code (world.obstacles_of), else True
    obstacles: bool | None
    # None when no trial of the batch has enough robots for the neighbour grid
    # (sim.grid_min_robots): the engine is then compiled without it (neighbours.update)
    grid: bool | None


def scratch(prm, n_robots: int, n_states: int = 1) -> Scratch:
    """One worker's Scratch for trials of up to `n_robots` robots and `n_states` FSM states
    of the grid points of params.Params `prm`, in a block of memory of its own (_private)."""
    return _private(_scratch_arrays(prm, n_robots, n_states))


def _scratch_arrays(prm, n_robots: int, n_states: int) -> Scratch:
    pts = prm.point
    use_grid = bool((pts["sim"]["grid_min_robots"] <= n_robots).any())
    n_obst = int((pts["scenario"]["n_seg"] + pts["scenario"]["n_disc"]).max())
    n_vert = int(pts["prey_shape"]["n"].max())
    n_cells = max(
        neighbours.cells(float(p["arena"]["width_m"]), float(p["arena"]["height_m"]), interaction_radius(p))
        for p in pts
    )
    n = max(n_robots, 1)
    f = np.zeros
    i = lambda *shape: np.zeros(shape, np.int64)  # noqa: E731
    return Scratch(
        ir=f((n, 2)),
        bump=i(n),
        cam=f((n, camera.N_CF)),
        alpha=f(n),
        nb=i(n, neighbours.width(n, use_grid)),
        nb_cnt=i(n),
        cell_start=i(n_cells + 1),
        cell_items=i(n),
        cell_of=i(n),
        u_l=f(n),
        u_r=f(n),
        bx=f(n + 1),
        by=f(n + 1),
        bvx=f(n + 1),
        bvy=f(n + 1),
        brad=f(n + 1),
        binv=f(n + 1),
        brest=f(n + 1),
        prey=f(6),
        hx=f(n),
        hy=f(n),
        # only the disc's arrays when no point has a polygon prey: the engine is then
        # compiled without the polygon's solver (physics.polygon_step)
        contacts=contacts.scratch(n, n_obst, n_vert)[: None if n_vert else physics.N_DISC_SCRATCH],
        keys=np.zeros(n, np.uint64),
        poly=S.outline() if n_vert else None,
        rows=S.robot_rows(n),
        occupancy=np.zeros(n_states, np.int64),
        entries=np.zeros(n_states, np.int32),
        obstacles=True if n_obst > 0 else None,
        grid=True if use_grid else None,
    )


LINE = 128  # bytes: a cache line pair (the adjacent-line prefetcher fetches lines in pairs)


def _private(tree):
    """`tree` (a Scratch: named tuples and tuples of arrays) with every array moved into
    one block of memory of its own, each array on a LINE boundary, the block page-aligned
    and padded at its end.

    Why: the Scratch's arrays are small (40 bytes to a few hundred) and written every
    step. As separate allocations, NumPy's cache of freed small blocks handed the arrays
    one chunk's two workers freed to the next chunk's workers interleaved, so one worker's
    arrays shared cache lines with the other's, and the two cores took the lines from
    each other every step: two threads on twice the work took 1.18-1.31x the time of one
    thread on the work alone, 1.05-1.12x with each worker's arrays in a block of its own
    (README, Speed). The arrays are the same (dtype, shape, C order, aligned), so the
    engine's compiled code is too."""
    arrays = []

    def collect(node):
        if isinstance(node, np.ndarray):
            arrays.append(node)
        elif isinstance(node, tuple):
            for v in node:
                collect(v)

    def span(a):  # the bytes an array takes in the block: whole line pairs, at least one
        return -(-max(a.nbytes, 1) // LINE) * LINE

    collect(tree)
    size = sum(span(a) for a in arrays) + LINE
    raw = np.zeros(size + 4096, np.uint8)
    block = raw[(-raw.ctypes.data) % 4096 :]
    at = [0]

    def move(node):
        if isinstance(node, np.ndarray):
            a = block[at[0] : at[0] + node.nbytes].view(node.dtype).reshape(node.shape)
            at[0] += span(node)
            a[...] = node
            return a.view(type(node)) if isinstance(node, np.recarray) else a
        if isinstance(node, tuple):
            moved = [move(v) for v in node]
            return type(node)(*moved) if hasattr(node, "_fields") else tuple(moved)
        return node

    return move(tree)


@contextmanager
def collector_held(hold: bool = True):
    """Python's cyclic garbage collector off inside (with `hold`), on again after.

    Around a compile: the Numba compiler makes millions of short-lived objects, and the
    collector's passes over them were 10-13 % of the engine's cold compile (22 -> 20 s).
    What the compile leaves is freed by the collector's next pass."""
    if not hold or not gc.isenabled():
        yield
        return
    gc.disable()
    try:
        yield
    finally:
        gc.enable()


def advance(prm, st, rec, point, seeds, step_limit, profile=None):
    """Advance every unfinished trial until it is done or has made `step_limit` steps.

    prm: params.Params; st: state.State; rec: state.Records (all modified in place);
    point: (n_trials,) grid point of each trial; seeds: (n_trials,) uint64 trial seeds.
    Only the unfinished trials are handed out, on numba.get_num_threads() threads.
    profile: None, or an (n_trials, len(PHASES), len(STAGES) + 1) int64 array that gains
    each stage's CPU cycles per trial phase, then the steps made in each phase (and, given a
    column more, the contact passes the physics made); the results are the same either way.
    """
    order = np.flatnonzero(~st.done).astype(np.int64)
    if not len(order):
        return
    n_workers = min(numba.get_num_threads(), len(order))
    counter = np.zeros(1, np.int64)
    args = (prm, st, rec, point, seeds, step_limit, order, counter)
    errors = []

    def work(w):
        try:
            _work(*args, scratch(prm, st.x.shape[1], st.occupancy.shape[1]), profile)
        except BaseException as e:  # re-raised in the calling thread
            errors.append(e)

    threads = [threading.Thread(target=work, args=(w,), daemon=True) for w in range(1, n_workers)]
    for th in threads:
        th.start()
    # the first call compiles the engine (or loads it from the cache); in plain Python
    # (NUMBA_DISABLE_JIT) there is nothing to compile
    with collector_held(getattr(_work, "overloads", None) == {}):
        work(0)  # the calling thread is worker 0
    try:
        for th in threads:
            th.join()
    except KeyboardInterrupt:  # let the chunk finish, as one jitted call would
        for th in threads:
            th.join()
        raise
    if errors:
        raise errors[0]


@intrinsic
def _fetch_add(typingctx, counter, delta):
    """Atomically add `delta` to counter[0] (an int64 array) and return the old value."""
    if not (isinstance(counter, types.Array) and counter.dtype == types.int64):
        return None

    def codegen(context, builder, sig, args):
        arr = context.make_array(sig.args[0])(context, builder, args[0])
        ptr = cgutils.get_item_pointer(
            context, builder, sig.args[0], arr, [context.get_constant(types.intp, 0)]
        )
        return builder.atomic_rmw("add", ptr, args[1], "seq_cst")

    return types.int64(counter, types.int64), codegen


@njit(cache=True, **INTERNAL)
def _next(counter):
    return _fetch_add(counter, 1)


if numba.config.DISABLE_JIT:  # plain Python (NUMBA_DISABLE_JIT=1): no intrinsics
    _lock = threading.Lock()

    def _next(counter):  # noqa: F811
        with _lock:
            counter[0] += 1
            return counter[0] - 1


@njit(cache=True)
def interaction_radius(p):
    """Centre-to-centre distance (m) that covers every robot-robot interaction of point
    record p: the farthest sensor reach (each sensor declares its own) and contacts."""
    return max(sensors.reach(p), 2.0 * p.robot.radius_m) + SLACK_M


@njit(cache=True, nogil=True, _nrt=False)  # no reference counting: jitflags.py
def _work(prm, st, rec, point, seeds, step_limit, order, counter, sc, prof):
    """A worker with its own Scratch `sc`: run the next trial of `order` ((k,) indices,
    handed out by the shared `counter`) until none is left, each from its current step to
    step_limit or its end. (The loop and the trial are one function: a jitted callee is
    compiled to machine code again inside each caller, and the trial is most of the engine.)"""
    k = _next(counter)
    while k < order.shape[0]:
        t = order[k]
        g = point[t]
        seed = seeds[t]
        p = prm.point[g]
        n = st.n_active[t]
        tb = fsm.tables(prm, g)
        # the trial's rows in the worker's own arrays while it runs: a State row of 5 robots
        # shares its cache lines with the next trial's, which another thread may be running
        rows = S.robots(st, t)
        rb = sc.rows
        S.copy_robots(rb, rows)
        rd = sensors.Readings(sc.ir, sc.bump, sc.cam, sc.alpha)
        nl = neighbours.Lists(
            sc.nb,
            sc.nb_cnt,
            sc.cell_start,
            sc.cell_items,
            sc.cell_of,
            interaction_radius(p),
            n >= p.sim.grid_min_robots,
        )
        neighbours.prepare(nl, n)
        keys = sc.keys
        for i in range(n):
            keys[i] = robot_key(seed, i)
        u_l = sc.u_l
        u_r = sc.u_r
        # the bodies of the physics step: robots 0..n-1, the prey last
        bx = sc.bx
        by = sc.by
        bvx = sc.bvx
        bvy = sc.bvy
        brad = sc.brad
        binv = sc.binv
        brest = sc.brest
        brad[:n] = p.robot.radius_m
        binv[:n] = 1.0 / p.robot.mass_kg
        brest[:n] = p.robot.restitution
        brad[n] = p.prey.radius_m
        binv[n] = 1.0 / p.prey.mass_kg
        brest[n] = p.prey.restitution
        prey = sc.prey
        hx = sc.hx
        hy = sc.hy
        cs = sc.contacts
        prey[0] = st.prey_x[t]
        prey[1] = st.prey_y[t]
        prey[2] = st.prey_vx[t]
        prey[3] = st.prey_vy[t]
        prey[4] = st.prey_th[t]
        prey[5] = st.prey_om[t]
        # a polygon prey's outline, placed every step before the robots sense it
        polygon = p.prey_shape.kind == POLYGON
        poly = W.polygon_of(sc.poly)
        prey_bound = p.prey_shape.bound_m if polygon else p.prey.radius_m
        obst = W.obstacles_of(p, sc.obstacles)
        x = rb.x
        y = rb.y
        phi = rb.phi
        speed = rb.speed
        lat = rb.lat_speed
        yaw = rb.yaw_rate
        led = rb.led
        nb = nl.nb
        nb_cnt = nl.cnt
        occupancy = sc.occupancy
        entries = sc.entries
        occ_t = st.occupancy[t]
        ent_t = st.entries[t]
        for j in range(occupancy.shape[0]):  # loops, not slice copies: see S.copy_robots
            occupancy[j] = occ_t[j]
            entries[j] = ent_t[j]
        every = p.sim.record_every
        path = st.path_m[t]
        gap = st.wall_gap_m[t]
        dev = st.line_dev_m[t]
        line = metrics.start_line(p)
        first_seen = st.first_seen_step[t]
        end = metrics.RUNNING

        s = st.step[t]
        if s == 0:
            gap = metrics.wall_gap(prey, p, poly)
            metrics.record(t, s, rec, prey, rb, n, tb.pusher)
        while s < step_limit and end == metrics.RUNNING:
            ph = _phase(prof, prey, rb, n, tb, p, first_seen)
            c = _start(prof, t, ph)
            neighbours.update(nl, x, y, n, p, sc.grid)
            c = _tick(prof, t, ph, 0, c)
            if polygon:
                W.place_polygon(poly, p.prey_shape, prey[0], prey[1], prey[4])
            w = World(p.arena.width_m, p.arena.height_m, prey[0], prey[1], prey_bound, obst, poly)
            sensors.sense(s, n, keys, x, y, phi, led, rb.fsm_state, tb.near, tb.peers, w, nb, nb_cnt, p, rd)
            c = _tick(prof, t, ph, 1, c)
            if fsm.decide(s, n, keys, rb, rd, tb, p, occupancy, entries, w, nb, nb_cnt) and first_seen < 0:
                first_seen = s
            c = _tick(prof, t, ph, 2, c)
            behaviours.act(s, n, keys, rb, rd, tb, p, u_l, u_r)
            c = _tick(prof, t, ph, 3, c)
            ox = prey[0]
            oy = prey[1]
            passes = physics_step(
                x,
                y,
                phi,
                speed,
                lat,
                yaw,
                u_l,
                u_r,
                n,
                prey,
                bx,
                by,
                bvx,
                bvy,
                hx,
                hy,
                brad,
                binv,
                brest,
                nb,
                nb_cnt,
                cs,
                p,
                obst,
            )
            c = _tick(prof, t, ph, 4, c)
            _count_passes(prof, t, ph, passes)
            odometry.update(s, n, keys, rb, p)
            c = _tick(prof, t, ph, 5, c)
            s += 1
            travelled, gap_now, dev_now, end = metrics.step(s, prey, ox, oy, rb, n, p, line, poly)
            path += travelled
            gap = min(gap, gap_now)
            dev = max(dev, dev_now)
            if s % every == 0:
                metrics.record(t, s // every, rec, prey, rb, n, tb.pusher)
            c = _tick(prof, t, ph, 6, c)
        st.prey_x[t] = prey[0]
        st.prey_y[t] = prey[1]
        st.prey_vx[t] = prey[2]
        st.prey_vy[t] = prey[3]
        st.prey_th[t] = prey[4]
        st.prey_om[t] = prey[5]
        st.path_m[t] = path
        st.wall_gap_m[t] = gap
        st.line_dev_m[t] = dev
        st.first_seen_step[t] = first_seen
        st.step[t] = s
        S.copy_robots(rows, rb)
        for j in range(occupancy.shape[0]):
            occ_t[j] = occupancy[j]
            ent_t[j] = entries[j]
        metrics.finish(st, t, s, end)
        k = _next(counter)


# ---- the profile (a separate compilation, when `prof` is an array) --------------------


@intrinsic
def _cycles(typingctx):
    """The CPU's cycle counter (llvm.readcyclecounter; rdtsc on x86)."""

    def codegen(context, builder, sig, args):
        fn = cgutils.get_or_insert_function(
            builder.module, ir.FunctionType(ir.IntType(64), []), "llvm.readcyclecounter"
        )
        return builder.call(fn, [])

    return types.int64(), codegen


if numba.config.DISABLE_JIT:

    def _cycles():  # noqa: F811
        return time.perf_counter_ns()


@njit(cache=True, inline="always", **INTERNAL)
def _start(prof, t, phase):
    """Count a step of `phase` (prof[t, phase, len(STAGES)]); returns the cycle counter."""
    if prof is None:
        return 0
    prof[t, phase, len(STAGES)] += 1
    return _cycles()


@njit(cache=True, inline="always", **INTERNAL)
def _tick(prof, t, phase, k, c0):
    """Add the cycles since c0 to prof[t, phase, k]; returns the new start."""
    if prof is None:
        return c0
    c1 = _cycles()
    prof[t, phase, k] += c1 - c0
    return c1


@njit(cache=True, inline="always", **INTERNAL)
def _count_passes(prof, t, phase, passes):
    """Add the step's contact passes to prof[t, phase, len(STAGES) + 1], if it has that column."""
    if prof is None:
        return
    if prof.shape[2] > len(STAGES) + 1:
        prof[t, phase, len(STAGES) + 1] += passes


@njit(cache=True, inline="always", **INTERNAL)
def _phase(prof, prey, rb, n, tb, p, first_seen):
    """The trial's phase now (PHASES): the prey within two robot diameters of a wall,
    else some robot pushing, else the prey found, else search."""
    if prof is None:
        return 0
    a = p.arena
    r = p.prey_shape.bound_m + 0.8
    if prey[0] < r or prey[1] < r or prey[0] > a.width_m - r or prey[1] > a.height_m - r:
        return 3
    pusher = tb.pusher
    fsm_state = rb.fsm_state
    for i in range(n):
        if pusher[fsm_state[i]]:
            return 2
    return 1 if first_seen >= 0 else 0
