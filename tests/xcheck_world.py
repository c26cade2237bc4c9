"""An engine-neutral description of a small physics world and of its trajectory, shared by
swarmvec's adapter (xcheck_harness.py) and the pymunk reference (pymunk_ref.py), so the
cross-check (test_crosscheck.py, experiments/crosscheck.py) runs the very same world in both.

Conventions (both engines report in these):
  * positions after step k are x_k = x_{k-1} + v_k dt (the velocity of step k moves the
    body), index 0 the initial state;
  * a robot's `vel` is the velocity vector it moved with in that step (a contact may have
    given it a sideways part; the wheels' grip removes that before the next motor update),
    its `speed` the forward speed along its heading after the step (what its motors see);
  * the prey's `vel` is its velocity after the step.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Robot:
    """A robot's initial pose and drive. volt: (u_l, u_r) in V, held for the whole run;
    push: a constant external force along the heading (N), for a robot whose motor
    constants are zeroed (a motorless pusher)."""

    x: float
    y: float
    phi: float = 0.0
    speed: float = 0.0
    volt: tuple[float, float] = (0.0, 0.0)
    push: float = 0.0


@dataclass(frozen=True)
class World:
    """cfg: a composed config (swarmvec.config.compose_one); robots; the prey's initial
    (x, y, vx, vy); a constant external force on the prey (N); the number of steps.

    A polygon prey (cfg's prey.shape) also has an initial (angle, angular velocity)
    `prey_spin` (rad, rad/s), a constant external torque (N m), and `force_at`: the point
    of the prey, in its body frame, that prey_force acts on (a world-fixed direction; its
    torque follows the point as the prey turns); None: the centroid."""

    cfg: dict = field(repr=False)
    robots: tuple[Robot, ...]
    prey: tuple[float, float, float, float]
    steps: int
    prey_force: tuple[float, float] = (0.0, 0.0)
    prey_spin: tuple[float, float] = (0.0, 0.0)
    prey_torque: float = 0.0
    force_at: tuple[float, float] | None = None

    def torque_at(self, angle: float) -> float:
        """The external torque (N m) on the prey at orientation `angle`."""
        if self.force_at is None:
            return self.prey_torque
        c, s = np.cos(angle), np.sin(angle)
        bx, by = self.force_at
        rx, ry = c * bx - s * by, s * bx + c * by
        return self.prey_torque + rx * self.prey_force[1] - ry * self.prey_force[0]

    @property
    def dt(self) -> float:
        return float(self.cfg["sim"]["dt_s"])

    @property
    def n(self) -> int:
        return len(self.robots)


@dataclass
class Trajectory:
    """T = steps + 1 samples, n robots.

    prey_pos, prey_vel: (T, 2) m, m/s; rob_pos, rob_vel: (T, n, 2); rob_speed, rob_phi: (T, n);
    prey_angle, prey_omega: (T,) rad, rad/s (a disc's stay 0)."""

    dt: float
    prey_pos: np.ndarray
    prey_vel: np.ndarray
    rob_pos: np.ndarray
    rob_vel: np.ndarray
    rob_speed: np.ndarray
    rob_phi: np.ndarray
    prey_angle: np.ndarray = None
    prey_omega: np.ndarray = None

    @classmethod
    def empty(cls, world: World) -> Trajectory:
        t, n = world.steps + 1, world.n
        return cls(
            world.dt,
            np.zeros((t, 2)),
            np.zeros((t, 2)),
            np.zeros((t, n, 2)),
            np.zeros((t, n, 2)),
            np.zeros((t, n)),
            np.zeros((t, n)),
            np.zeros(t),
            np.zeros(t),
        )

    @property
    def time(self) -> np.ndarray:
        return np.arange(self.prey_pos.shape[0]) * self.dt


def _bodies(world: World, traj: Trajectory):
    rr = float(world.cfg["robot"]["radius_m"])
    pos = np.concatenate([traj.rob_pos, traj.prey_pos[:, None, :]], axis=1)  # (T, n+1, 2)
    return pos, np.array([rr] * world.n + [float(world.cfg["prey"]["radius_m"])])


def pair_overlap(world: World, traj: Trajectory) -> np.ndarray:
    """(T,) the deepest interpenetration (m, 0 if none) over every robot-robot and
    robot-prey pair at each sample."""
    pos, rad = _bodies(world, traj)
    d = np.linalg.norm(pos[:, :, None, :] - pos[:, None, :, :], axis=-1)
    depth = rad[None, :, None] + rad[None, None, :] - d
    iu = np.triu_indices(world.n + 1, 1)
    return np.maximum(depth[:, iu[0], iu[1]].max(axis=1, initial=0.0), 0.0)


def wall_penetration(world: World, traj: Trajectory, prey_only: bool = False) -> np.ndarray:
    """(T,) how deep (m, 0 if not at all) the deepest body (or the prey) is in a wall."""
    pos, rad = _bodies(world, traj)
    if prey_only:
        pos, rad = pos[:, -1:], rad[-1:]
    w, h = float(world.cfg["arena"]["width_m"]), float(world.cfg["arena"]["height_m"])
    depth = np.stack([rad - pos[..., 0], pos[..., 0] + rad - w, rad - pos[..., 1], pos[..., 1] + rad - h])
    return np.maximum(depth.max(axis=(0, 2)), 0.0)


def jitter(traj: Trajectory, since: int = 0) -> float:
    """The largest over the bodies (robots and prey) of the RMS step-to-step change of its
    velocity (m/s) from sample `since` on: ~0 for a steady push, of the order of F dt / m
    (0.05-0.1 m/s at a robot's drive) when contacts chatter."""
    vel = np.concatenate([traj.rob_vel, traj.prey_vel[:, None, :]], axis=1)[since:]
    dv = np.diff(vel, axis=0)
    return float(np.sqrt(np.mean(np.sum(dv * dv, axis=-1), axis=0)).max()) if len(dv) else 0.0
