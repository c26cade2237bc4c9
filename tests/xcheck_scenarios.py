"""The cross-check's scenarios: each world, what is measured in it, the closed form where
there is one, and the tolerance with its reason. tests/test_crosscheck.py asserts them;
experiments/crosscheck.py prints them as one table. Worlds run once per engine (cached).

Constants come from conf/ (the composed config), never typed in: the prey's floor
friction mu m g, a robot's drive force F(v) (xcheck_harness.drive_force: eq. 2.2 + 2.5a),
its stall push F(0), masses, radii and restitutions.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Callable

import numpy as np
import pymunk_ref
import xcheck_harness as H
from xcheck_world import Robot, Trajectory, World, jitter, pair_overlap, wall_penetration

from swarmvec.config import compose_one

PREY_AT = (7.0, 5.0)  # the middle of the 14 x 10 m arena: 6 m of floor ahead
TOUCH = 1e-6  # m: bodies meant to start in contact overlap by this much, so
# that both engines see the contact from the first step
MOTORLESS = (
    "robot.motor.torque_const_nmpa=0",
    "robot.motor.coulomb_nm=0",
    "robot.motor.viscous_nmspr=0",
    "robot.lin_damping_nspm=0",
)  # a pusher disc
FREE_PREY = ("prey.friction_coeff=0",)  # a free disc, for collisions
ENGINES = {"swarmvec": H.run, "pymunk": pymunk_ref.run}


@functools.lru_cache(maxsize=None)
def config(overrides: tuple[str, ...] = ()) -> dict:
    return compose_one(list(overrides))


def friction_force(cfg: dict) -> float:
    """mu m g of the prey (N)."""
    return cfg["prey"]["friction_coeff"] * cfg["prey_mass"] * cfg["sim"]["gravity_mps2"]


def stall_push(cfg: dict) -> float:
    """One robot's push at standstill, full voltage (N)."""
    return H.drive_force(cfg, 0.0, cfg["robot"]["motor"]["voltage_max_v"])


def column_speed(cfg: dict, n: int) -> float:
    """The closed-form steady speed of n robots at full voltage pushing the prey in a
    column: n F(v) = mu m g (frictionless contacts pass each robot's push on), or 0 when
    even the stall push n F(0) cannot overcome the friction."""
    u = cfg["robot"]["motor"]["voltage_max_v"]
    need = friction_force(cfg) / n
    if H.drive_force(cfg, 0.0, u) <= need:
        return 0.0
    lo, hi = 0.0, 1.0
    while H.drive_force(cfg, hi, u) > need:
        hi *= 2.0
    for _ in range(200):  # F(v) decreases with v: bisection
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if H.drive_force(cfg, mid, u) > need else (lo, mid)
    return 0.5 * (lo + hi)


# ---------------------------------------------------------------------------- checks


@dataclass(frozen=True)
class Tol:
    abs: float = 0.0
    rel: float = 0.0

    def bound(self, target: float) -> float:
        return self.abs + self.rel * abs(target)

    def holds(self, value: float, target: float) -> bool:
        return bool(abs(value - target) <= self.bound(target))

    def text(self, scale: float = 1.0) -> str:
        """ "3%", "1e-09 rel", "0.01", "1%+0.5": the absolute part shown times `scale`."""
        rel = [f"{self.rel:.0%}" if self.rel >= 0.01 else f"{self.rel:.0e} rel"] if self.rel else []
        return "+".join(rel + ([f"{self.abs * scale:.3g}"] if self.abs else []))

    def __str__(self) -> str:
        return self.text()


@dataclass(frozen=True)
class Check:
    """One measured quantity of one scenario.

    closed: the closed form; None: none, the quantity is checked against pymunk only.
    tol: allowed |value - closed|, for swarmvec and the reference alike. ref_tol: allowed
    |swarmvec - pymunk|; None for a bound (closed = 0, tol the bound: a value at most
    closed + tol passes, whatever its sign), which each engine must meet on its own."""

    scenario: str
    quantity: str
    unit: str
    measure: Callable[[World, Trajectory], float]
    closed: float | None
    tol: Tol | None
    ref_tol: Tol | None
    why: str

    @property
    def id(self) -> str:
        return f"{self.scenario}: {self.quantity}"

    @property
    def is_bound(self) -> bool:
        return self.ref_tol is None

    def meets_closed_form(self, v: float) -> bool:
        if self.is_bound:
            return bool(v <= self.closed + self.tol.bound(self.closed))
        return self.tol.holds(v, self.closed)

    def meets_reference(self, v: float, ref: float) -> bool:
        return self.ref_tol.holds(v, ref)


WORLDS: dict[str, World] = {}
CHECKS: list[Check] = []


def _world(name: str, world: World) -> str:
    assert name not in WORLDS, name
    WORLDS[name] = world
    return name


def _check(scenario, quantity, unit, measure, closed, tol, ref_tol, why):
    CHECKS.append(Check(scenario, quantity, unit, measure, closed, tol, ref_tol, why))


@functools.lru_cache(maxsize=None)
def trajectory(engine: str, scenario: str) -> Trajectory:
    return ENGINES[engine](WORLDS[scenario])


def value(check: Check, engine: str) -> float:
    return float(check.measure(WORLDS[check.scenario], trajectory(engine, check.scenario)))


# ---------------------------------------------------------------------------- collisions

ROUND_OFF = Tol(abs=1e-9)
WHY_ROUND_OFF = (
    "one impulse (eq. 2.8) of a few floating-point operations: round-off only; "
    "both engines detect at the same candidate positions"
)


def _vel(traj: Trajectory, body: int) -> np.ndarray:
    """(T, 2) velocity of robot `body`, or of the prey for body -1."""
    return traj.prey_vel if body < 0 else traj.rob_vel[:, body]


def _pos(traj: Trajectory, body: int) -> np.ndarray:
    return traj.prey_pos if body < 0 else traj.rob_pos[:, body]


def _impact(traj: Trajectory, bodies) -> int:
    """The first step at which any of `bodies`' velocities jumps (an impulse)."""
    jump = np.zeros(traj.prey_vel.shape[0] - 1, bool)
    for b in bodies:
        jump |= np.linalg.norm(np.diff(_vel(traj, b), axis=0), axis=1) > 1e-6
    assert jump.any(), "no impact in the run"
    return int(np.argmax(jump)) + 1


def _first_contact(pa, va, pb, vb, reach, dt) -> np.ndarray:
    """The unit normal A -> B at the first candidate positions p + k v dt (k >= 1) at which
    two bodies moving freely overlap (thesis 2.2.5: detection at the candidate positions)."""
    pa, va, pb, vb = (np.asarray(q, float) for q in (pa, va, pb, vb))
    for k in range(1, 100_000):
        gap = (pb + k * vb * dt) - (pa + k * va * dt)
        if gap @ gap < reach * reach:
            return gap / np.linalg.norm(gap)
    raise AssertionError("the bodies never meet")


def _two_disc(name, a: Robot, b, b_is_prey: bool, cfg: dict, oblique: bool):
    """Robot A against robot B or the (free) prey: restitution, momentum, A's velocity
    change and, for an oblique impact, the tangential velocities."""
    rr, dt = cfg["robot"]["radius_m"], cfg["sim"]["dt_s"]
    m_a, e_a = cfg["robot"]["mass_kg"], cfg["robot"]["restitution"]
    if b_is_prey:
        robots, prey, ib = (a,), tuple(b), -1
        m_b, e_b, r_b = cfg["prey_mass"], cfg["prey"]["restitution"], cfg["prey"]["radius_m"]
        pb, vb = b[:2], b[2:]
    else:
        robots, prey, ib = (a, b), (*PREY_AT, 0.0, 0.0), 1
        m_b, e_b, r_b = m_a, e_a, rr
        pb, vb = (b.x, b.y), (b.speed * math.cos(b.phi), b.speed * math.sin(b.phi))
    steps = 80
    _world(name, World(cfg, robots, prey, steps))
    va = np.array([a.speed * math.cos(a.phi), a.speed * math.sin(a.phi)])
    vb = np.asarray(vb, float)
    n = _first_contact((a.x, a.y), va, pb, vb, rr + r_b, dt)
    e = min(e_a, e_b)
    j = (1.0 + e) * ((va - vb) @ n) / (1.0 / m_a + 1.0 / m_b)  # eq. 2.8a

    def state(traj):
        k = _impact(traj, (0, ib))
        pre = [_vel(traj, q)[k - 1] for q in (0, ib)]
        post = [_vel(traj, q)[k] for q in (0, ib)]
        pa_, pb_ = (_pos(traj, q)[k - 1] + v * dt for q, v in zip((0, ib), pre))
        nn = (pb_ - pa_) / np.linalg.norm(pb_ - pa_)
        return pre, post, nn

    def restitution(_w, traj):
        (va0, vb0), (va1, vb1), nn = state(traj)
        return -((vb1 - va1) @ nn) / ((vb0 - va0) @ nn)

    def momentum(_w, traj):
        (va0, vb0), (va1, vb1), _ = state(traj)
        return float(np.linalg.norm(m_a * (va1 - va0) + m_b * (vb1 - vb0)))

    def dv_a(_w, traj):
        (va0, _), (va1, _), _ = state(traj)
        return float(np.linalg.norm(va1 - va0))

    def tangential(_w, traj):
        pre, post, nn = state(traj)
        t = np.array([-nn[1], nn[0]])
        return float(sum(abs((v1 - v0) @ t) for v0, v1 in zip(pre, post)))

    why_e = "eq. 2.8: the smaller restitution of the pair; " + WHY_ROUND_OFF
    _check(name, "restitution", "", restitution, e, Tol(rel=1e-9), Tol(rel=1e-9), why_e)
    _check(
        name,
        "momentum change",
        "kg m/s",
        momentum,
        0.0,
        ROUND_OFF,
        ROUND_OFF,
        "momentum is conserved; " + WHY_ROUND_OFF,
    )
    _check(
        name,
        "A's velocity change",
        "m/s",
        dv_a,
        j / m_a,
        ROUND_OFF,
        ROUND_OFF,
        "eq. 2.8a-b at the first overlapping candidate positions; " + WHY_ROUND_OFF,
    )
    if oblique:
        _check(
            name,
            "tangential velocity change",
            "m/s",
            tangential,
            0.0,
            ROUND_OFF,
            ROUND_OFF,
            "frictionless contacts act along the normal only; " + WHY_ROUND_OFF,
        )


def _cruising(cfg, x, y, phi, v) -> Robot:
    """A robot cruising at v: at its steady voltage the motor neither drives nor brakes it,
    so until the impact it is a free body."""
    u = H.steady_voltage(cfg, v)
    return Robot(x, y, phi, speed=v, volt=(u, u))


def _collisions():
    cfg = config(FREE_PREY + ("prey_mass=4.5",))
    rr = cfg["robot"]["radius_m"]
    _two_disc(
        "head-on robot-robot",
        _cruising(cfg, 4.0, 5.0, 0.0, 0.4),
        _cruising(cfg, 4.0 + 2 * rr + 0.05, 5.0, math.pi, 0.25),
        False,
        cfg,
        False,
    )
    _two_disc(
        "oblique robot-robot", _cruising(cfg, 4.0, 5.0, 0.0, 0.4), Robot(4.5, 5.2, 1.0), False, cfg, True
    )
    pr = cfg["prey"]["radius_m"]
    _two_disc(
        "head-on robot-prey",
        _cruising(cfg, 4.0, 5.0, 0.0, 0.4),
        (4.0 + rr + pr + 0.03, 5.0, -0.2, 0.0),
        True,
        cfg,
        False,
    )
    _two_disc("oblique robot-prey", _cruising(cfg, 4.0, 5.0, 0.0, 0.4), (5.2, 5.6, 0.0, 0.0), True, cfg, True)
    # conf/ gives robots and prey the same restitution, under which the smaller and the
    # larger of the pair are one: here they differ, so eq. 2.8's rule is seen
    odd = config(FREE_PREY + ("prey_mass=4.5", "robot.restitution=0.8", "prey.restitution=0.3"))
    _two_disc(
        "head-on robot-prey, unequal restitutions",
        _cruising(odd, 4.0, 5.0, 0.0, 0.4),
        (4.0 + rr + pr + 0.03, 5.0, -0.2, 0.0),
        True,
        odd,
        False,
    )


def _wall_bounces():
    _bounces(config(FREE_PREY + ("prey_mass=4.5",)), "")
    # conf/'s walls (1.0) and bodies (0.5): the smaller and the product are one; here not
    _bounces(config(FREE_PREY + ("prey_mass=4.5", "arena.wall_restitution=0.6")), ", wall e 0.6")


def _bounces(cfg, tag):
    rr, pr = cfg["robot"]["radius_m"], cfg["prey"]["radius_m"]
    w = cfg["arena"]["width_m"]
    e_w = cfg["arena"]["wall_restitution"]
    cases = [  # (name, body, the wall's normal into the arena, a point of the wall, radius, e, world)
        (
            "robot off the bottom wall" + tag,
            0,
            np.array([0.0, 1.0]),
            np.array([0.0, 0.0]),
            rr,
            cfg["robot"]["restitution"],
            World(cfg, (_cruising(cfg, 4.0, rr + 0.03, -1.2, 0.4),), (*PREY_AT, 0.0, 0.0), 30),
        ),
        (
            "prey off the right wall" + tag,
            -1,
            np.array([-1.0, 0.0]),
            np.array([w, 0.0]),
            pr,
            cfg["prey"]["restitution"],
            World(cfg, (), (w - pr - 0.0215, 5.0, 0.5, 0.3), 30),  # not a whole number of steps away
        ),
    ]
    for name, body, normal, wall, radius, e_body, world in cases:
        _world(name, world)
        e = min(e_body, e_w)

        def where(_w, traj, body=body, normal=normal, wall=wall, radius=radius):
            """|the rim's gap to the wall| on the step before the bounce, in steps of the
            approach."""
            k = _impact(traj, (body,))
            gap = (_pos(traj, body)[k - 1] - wall) @ normal - radius
            return float(abs(gap) / (-(_vel(traj, body)[k - 1] @ normal) * traj.dt))

        _check(
            name,
            "gap before the bounce (steps of approach)",
            "",
            where,
            0.0,
            Tol(abs=1.0 + 1e-9),
            None,
            "the bounce comes within one step's travel of the wall (swarmvec: the step whose "
            "candidate position would cross it, thesis 2.2.5; pymunk: the step after overlap)",
        )

        def pre_post(traj, body=body):
            k = _impact(traj, (body,))
            return _vel(traj, body)[k - 1], _vel(traj, body)[k]

        def restitution(_w, traj, normal=normal, pre_post=pre_post):
            v0, v1 = pre_post(traj)
            return -(v1 @ normal) / (v0 @ normal)

        def tangential(_w, traj, normal=normal, pre_post=pre_post):
            v0, v1 = pre_post(traj)
            return abs((v1 - v0) @ np.array([-normal[1], normal[0]]))

        _check(
            name,
            "restitution",
            "",
            restitution,
            e,
            Tol(rel=1e-9),
            Tol(rel=1e-9),
            "eq. 2.8 against an infinite mass: v.n -> -e v.n, e the smaller of body and wall; "
            + WHY_ROUND_OFF,
        )
        _check(
            name,
            "tangential velocity change",
            "m/s",
            tangential,
            0.0,
            ROUND_OFF,
            ROUND_OFF,
            "frictionless walls; " + WHY_ROUND_OFF,
        )


# ---------------------------------------------------------------------------- floor friction


def _sliding():
    cfg = config(("prey_mass=3",))
    mu, g, dt = cfg["prey"]["friction_coeff"], cfg["sim"]["gravity_mps2"], cfg["sim"]["dt_s"]
    heading = np.array([0.8, -0.6])
    for v0 in (1.0, 2.0):
        name = _world(
            f"prey sliding from {v0:g} m/s",
            World(cfg, (), (*PREY_AT, *(v0 * heading)), int(1.5 * v0 / (mu * g) / dt) + 10),
        )

        def stop_time(_w, traj):
            moving = np.linalg.norm(traj.prey_vel, axis=1) > 1e-9
            return float(np.argmin(moving) * traj.dt)

        def distance(_w, traj):
            return float(np.linalg.norm(traj.prey_pos[-1] - traj.prey_pos[0]))

        same = "both engines take mu g dt off the speed each step: the same sequence, round-off only"
        _check(
            name,
            "stop time",
            "s",
            stop_time,
            v0 / (mu * g),
            Tol(abs=dt),
            ROUND_OFF,
            f"eq. 2.7 in Euler steps stops within one step (dt) of v0/(mu g); {same}",
        )
        _check(
            name,
            "distance",
            "m",
            distance,
            v0**2 / (2 * mu * g),
            Tol(abs=v0 * dt),
            ROUND_OFF,
            f"within one step's travel v0 dt of v0^2/(2 mu g); {same}",
        )


def _displacement(_w, traj):
    return float(np.linalg.norm(traj.prey_pos[-1] - traj.prey_pos[0]))


def _acceleration(_w, traj):
    """Mean acceleration of the prey along x from 0.2 s to the end (m/s^2)."""
    k0 = int(round(0.2 / traj.dt))
    return float((traj.prey_vel[-1, 0] - traj.prey_vel[k0, 0]) / ((len(traj.prey_vel) - 1 - k0) * traj.dt))


CREEP = Tol(abs=1e-3)
WHY_CREEP = (
    "a push below mu m g moves nothing (the references: < 0.1 mm); 1 mm is one step's travel at 0.1 m/s"
)


def _pushes():
    """A constant force on the prey, applied to it directly or through a motorless pusher
    disc (a robot body with its motor constants zeroed) in contact behind it."""
    for via in ("prey", "pusher"):
        cfg = config(("prey_mass=3",) + (MOTORLESS if via == "pusher" else ()))
        rr, pr, m_r = cfg["robot"]["radius_m"], cfg["prey"]["radius_m"], cfg["robot"]["mass_kg"]
        fric = friction_force(cfg)
        m_p = cfg["prey_mass"]
        for frac, seconds in [(f, s) for f in (0.5, 0.8, 0.95) for s in (3, 10)] + [(1.5, 1), (2.0, 1)]:
            force = frac * fric
            x0 = PREY_AT[0] if frac < 1 else 4.0  # room to accelerate
            steps = int(round(seconds / cfg["sim"]["dt_s"]))
            if via == "prey":
                world = World(cfg, (), (x0, PREY_AT[1], 0.0, 0.0), steps, prey_force=(force, 0.0))
            else:
                pusher = Robot(x0 - pr - rr + TOUCH, PREY_AT[1], 0.0, push=force)
                world = World(cfg, (pusher,), (x0, PREY_AT[1], 0.0, 0.0), steps)
            name = _world(f"{frac:g} mu m g on the prey via the {via}, {seconds} s", world)
            if frac < 1:
                _check(name, "prey displacement", "m", _displacement, 0.0, CREEP, None, WHY_CREEP)
            else:
                mass = m_p + (m_r if via == "pusher" else 0.0)
                _check(
                    name,
                    "prey acceleration",
                    "m/s^2",
                    _acceleration,
                    (force - fric) / mass,
                    Tol(rel=0.01),
                    Tol(rel=0.01),
                    "Newton: (F - mu m g)/m (with the pusher's mass when it pushes), integrated "
                    "exactly by Euler steps; 1 % lets a contact settle over its first steps",
                )


# ---------------------------------------------------------------------------- motor-driven teams


def _steady_speed(_w, traj):
    """The prey's mean speed over the second half of the run (m/s)."""
    h = len(traj.prey_pos) // 2
    seconds = (len(traj.prey_pos) - 1 - h) * traj.dt
    return float(np.linalg.norm(traj.prey_pos[-1] - traj.prey_pos[h]) / seconds)


def _column(cfg, n, x0, y0=PREY_AT[1], seconds=10) -> World:
    """n robots in a row behind the prey, all at full voltage along +x, touching."""
    rr, pr = cfg["robot"]["radius_m"], cfg["prey"]["radius_m"]
    u = cfg["robot"]["motor"]["voltage_max_v"]
    robots = tuple(Robot(x0 - pr - rr - 2 * rr * i + TOUCH * (i + 1), y0, 0.0, volt=(u, u)) for i in range(n))
    return World(cfg, robots, (x0, y0, 0.0, 0.0), int(round(seconds / cfg["sim"]["dt_s"])))


def _columns():
    for n, mass in [(1, 3), (1, 4.5), (2, 3), (2, 4.5), (3, 3), (3, 4.5)]:
        cfg = config((f"prey_mass={mass}",))
        name = _world(f"column of {n} vs {mass:g} kg", _column(cfg, n, PREY_AT[0]))
        v = column_speed(cfg, n)
        if v > 0.0:
            _check(
                name,
                "steady prey speed",
                "m/s",
                _steady_speed,
                v,
                Tol(rel=0.03),
                Tol(rel=0.03),
                "the issue's 3 % of the closed form n F(v) = mu m g (F from eq. 2.2 + 2.5a), "
                "over the last 5 s of 10",
            )
        else:
            _check(
                name, "prey displacement (n F(0) < mu m g)", "m", _displacement, 0.0, CREEP, None, WHY_CREEP
            )


def _second(traj, a, b):
    k = int(round(1.0 / traj.dt))
    return slice(a * k, b * k + 1)


def _overlap_max(w, traj):
    return float(pair_overlap(w, traj).max())


def _overlap_growth(w, traj):
    """Deepest overlap beyond the contact slop in the last second, less that in the second
    second (m). Overlap within the slop is left alone by design (sim.contact_slop_m,
    Box2D's linearSlop): a team may sink into it slowly; what must not grow is what lies
    beyond it, which the solver is meant to push out."""
    slop = float(w.cfg["sim"]["contact_slop_m"])
    ov = np.maximum(pair_overlap(w, traj) - slop, 0.0)
    last = len(ov) - 1 - int(round(1.0 / traj.dt))
    return float(ov[last:].max() - ov[_second(traj, 1, 2)].max())


def _late_jitter(_w, traj):
    return jitter(traj, since=len(traj.prey_vel) // 2)


OVERLAP = Tol(abs=5e-3)
WHY_OVERLAP = (
    "2.5 % of a robot's radius, about the limit of what a plot shows; a converged "
    "contact solver holds it to its slop (pymunk: 0.1 mm)"
)
GROWTH = Tol(abs=5e-4)
WHY_GROWTH = (
    "overlap beyond the slop that a solver fails to remove accumulates step after "
    "step (to > 1 cm in 8 s); 0.5 mm allows for contacts that form late as the team "
    "settles"
)
JITTER = Tol(abs=2e-3)
WHY_JITTER = (
    "RMS step-to-step velocity change of the shakiest body over the last 5 s: a steady "
    "push changes velocities by < 1e-4 m/s a step (pymunk: < 3e-5), chattering "
    "contacts by F dt / m ~ 0.05-0.1 m/s"
)


def _team_checks(name):
    _check(name, "deepest overlap", "m", _overlap_max, 0.0, OVERLAP, None, WHY_OVERLAP)
    _check(
        name,
        "overlap growth beyond the slop (last s - 2nd s)",
        "m",
        _overlap_growth,
        0.0,
        GROWTH,
        None,
        WHY_GROWTH,
    )
    _check(name, "jitter (RMS dv per step)", "m/s", _late_jitter, 0.0, JITTER, None, WHY_JITTER)


def _wedges():
    """Three robots behind the prey, the middle one on its axis, the others touching both it
    and the prey, all facing the prey's centre at full voltage: they drive on along those
    headings, so the side robots squeeze the middle one between them and the prey (the
    wedge in which impulse passes alone leave overlap)."""
    for mass in (3, 4.5):
        cfg = config((f"prey_mass={mass}",))
        rr, pr = cfg["robot"]["radius_m"], cfg["prey"]["radius_m"]
        u = cfg["robot"]["motor"]["voltage_max_v"]
        d = pr + rr - TOUCH
        th = 2.0 * math.asin(rr / (pr + rr)) - TOUCH  # side robots touch the middle one
        px, py = 5.0, PREY_AT[1]
        robots = tuple(
            Robot(px - d * math.cos(a), py + d * math.sin(a), -a, volt=(u, u)) for a in (-th, 0.0, th)
        )
        name = _world(f"wedge of 3 vs {mass:g} kg", World(cfg, robots, (px, py, 0.0, 0.0), 1000))
        _team_checks(name)
        _check(
            name,
            "lateral drift",
            "m",
            lambda _w, t: float(abs(t.prey_pos[-1, 1] - t.prey_pos[0, 1])),
            0.0,
            Tol(abs=0.01),
            None,
            "a mirror-symmetric push drives the prey straight; 1 cm in 10 s (~1 m travelled)",
        )
        _check(
            name,
            "steady prey speed",
            "m/s",
            _steady_speed,
            None,
            None,
            Tol(rel=0.03),
            "no closed form (the wedge's geometry evolves); the issue's 3 %, against pymunk",
        )


def _walls():
    """A column pushing the prey into the right wall (it starts 5 cm from it)."""
    for n, mass in [(2, 3), (3, 3), (3, 4.5)]:
        cfg = config((f"prey_mass={mass}",))
        x0 = cfg["arena"]["width_m"] - cfg["prey"]["radius_m"] - 0.05
        name = _world(f"column of {n} pushing {mass:g} kg into a wall", _column(cfg, n, x0))
        _team_checks(name)

        def pressed(w, traj):
            return float(wall_penetration(w, traj, prey_only=True)[len(traj.prey_pos) // 2 :].max())

        def at_rest(_w, traj):
            return float(np.linalg.norm(traj.prey_vel[len(traj.prey_vel) // 2 :], axis=1).mean())

        def short_of_it(w, traj):  # the rim's largest gap to the wall over the last 5 s
            x = traj.prey_pos[len(traj.prey_pos) // 2 :, 0]
            return float((w.cfg["arena"]["width_m"] - w.cfg["prey"]["radius_m"] - x).max())

        _check(
            name,
            "prey in the wall (last 5 s)",
            "m",
            pressed,
            0.0,
            Tol(abs=5e-4),
            None,
            "the wall holds the prey: at most a contact slop deep (pymunk: 0.1 mm)",
        )
        _check(
            name,
            "prey speed against the wall",
            "m/s",
            at_rest,
            0.0,
            Tol(abs=1e-3),
            None,
            "mean over the last 5 s: the prey is pressed still",
        )
        _check(
            name,
            "prey short of the wall (last 5 s)",
            "m",
            short_of_it,
            0.0,
            Tol(abs=1e-3),
            Tol(abs=1e-3),
            "pushed into the wall, the prey reaches it (the bounds above hold for a prey that stops short)",
        )


def _grip():
    """robot.sideways=grip: a motorless pusher disc pushes a robot at rest across its
    heading with a constant force: below the wheels' grip mu_w m g nothing moves; above
    it the pair accelerates at (F - mu_w m g) / (2 m) (the pusher's push is along its own
    heading, which its grip does not resist). And the wedge of three with grip."""
    cfg = config(("robot.sideways=grip",) + MOTORLESS)
    rr, m_r = cfg["robot"]["radius_m"], cfg["robot"]["mass_kg"]
    grip = cfg["robot"]["wheel_grip_coeff"] * m_r * cfg["sim"]["gravity_mps2"]
    x0, y0 = 3.0, 3.0  # far from the prey (at PREY_AT)
    for frac, seconds in ((0.5, 3), (0.95, 3), (1.5, 1)):
        pusher = Robot(x0 - 2 * rr + TOUCH, y0, 0.0, push=frac * grip)
        target = Robot(x0, y0, math.pi / 2)
        name = _world(
            f"grip: {frac:g} mu_w m g across a robot's heading, {seconds} s",
            World(cfg, (pusher, target), (*PREY_AT, 0.0, 0.0), int(round(seconds / cfg["sim"]["dt_s"]))),
        )

        def moved(_w, traj):
            return float(np.linalg.norm(traj.rob_pos[-1, 1] - traj.rob_pos[0, 1]))

        def accel(_w, traj):
            k0 = int(round(0.2 / traj.dt))
            v = traj.rob_vel[:, 1, 0]
            return float((v[-1] - v[k0]) / ((len(v) - 1 - k0) * traj.dt))

        if frac < 1:
            _check(
                name,
                "robot displacement",
                "m",
                moved,
                0.0,
                CREEP,
                None,
                "a sideways push below the wheels' grip moves nothing; 1 mm as for the prey",
            )
        else:
            _check(
                name,
                "robot acceleration",
                "m/s^2",
                accel,
                (frac - 1) * grip / (2 * m_r),
                Tol(rel=0.01),
                Tol(rel=0.01),
                "Newton: (F - mu_w m g) / (2 m): pusher and robot move together; 1 % lets the contact settle",
            )


_collisions()
_wall_bounces()
_sliding()
_pushes()
_columns()
_wedges()
_walls()
_grip()


# ---------------------------------------------------------------------------- whole trials

THESIS_MASSES = (3.0, 4.5)


def weak_teams() -> list[tuple[int, float]]:
    """(n_robots, prey_mass) of every team whose summed stall push n F(0) is below the
    prey's mu m g, at the thesis's prey masses, from conf/."""
    out = []
    for mass in THESIS_MASSES:
        cfg = config((f"prey_mass={mass:g}",))
        n = 1
        while n * stall_push(cfg) < friction_force(cfg):
            out.append((n, mass))
            n += 1
    return out


def max_displacement(trajectories) -> np.ndarray:
    """Each trial's largest distance (m) of the prey from where it started, from an engine
    trajectories table (prey_x, prey_y per recorded sample), in trial order."""
    far = []
    for _, g in trajectories.sort_values(["trial", "t_s"]).groupby("trial"):
        x, y = g["prey_x"].to_numpy(), g["prey_y"].to_numpy()
        far.append(np.hypot(x - x[0], y - y[0]).max())
    return np.array(far)


def trial_displacements(n: int, mass: float, trials: int, seed: int):
    """Whole engine trials of n robots and the prey (the default controller): each trial's
    largest distance (m) of the prey from its start, its path length (m), and the trials
    table (sorted by trial)."""
    tr, tj = H.whole_trials([f"n_robots={n}", f"prey_mass={mass:g}"], trials, seed)
    tr = tr.sort_values("trial")
    return max_displacement(tj), tr["path_length_m"].to_numpy(), tr
