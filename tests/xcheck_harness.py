"""swarmvec's side of the cross-check: a World (xcheck_world.py) run through the engine's
own physics step, `swarmvec.physics.step`, the function the engine calls once per step.

Every call into swarmvec's internals made by the cross-check is in this file, so that a
change of the solver's internals means adapting this adapter only:
  * params.build_point(cfg)                      the POINT record of the world's config
  * neighbours.full(n, nb, nb_cnt)               every robot's neighbour list (all robots)
  * contacts.scratch(n)                          the contact solver's scratch arrays
  * physics.step(x, y, phi, speed, lat, yaw, u_l, u_r, n, prey, bx, by, bvx, bvy, hx, hy,
                 brad, binv, brest, nb, nb_cnt, cs, p, obst)   one step of every body
  * motors.output_torque(...)                    eq. 2.2: a robot's drive force F(v), for
                                                 the closed forms of pushing teams
  * dynamics.steady_speed(...)                   its free-running speed (checks F(v))
  * swarmvec.run(overrides, trials, seed)        whole trials through the engine
External forces are applied as impulses F dt on the velocities before each step (the
prey's (vx, vy) and, for a polygon, its angular velocity; a robot's forward speed), as a
force acts in the engine's motor update.
"""

from __future__ import annotations

import numpy as np
from xcheck_world import Trajectory, World

import swarmvec
from swarmvec import contacts, dynamics, motors, neighbours, physics
from swarmvec import params as P


def phys(world: World) -> np.record:
    return P.build_point(world.cfg)


def run(world: World) -> Trajectory:
    """The world stepped `world.steps` times by physics.step; robots hold their voltages."""
    p = phys(world)
    n, dt = world.n, p.sim.dt_s
    rob = world.robots
    x = np.array([r.x for r in rob], float)
    y = np.array([r.y for r in rob], float)
    phi = np.array([r.phi for r in rob], float)
    speed = np.array([r.speed for r in rob], float)
    lat = np.zeros(n)  # sideways speed (a slide the wheels' grip has not stopped)
    hx, hy = np.empty(n), np.empty(n)
    yaw = np.zeros(n)
    u_l = np.array([r.volt[0] for r in rob], float)
    u_r = np.array([r.volt[1] for r in rob], float)
    push_dv = np.array([r.push for r in rob], float) / p.robot.mass_kg * dt
    prey = np.array([*world.prey, *world.prey_spin], float)  # x, y, vx, vy, angle, omega
    prey_dv = np.array(world.prey_force, float) / p.prey.mass_kg * dt
    inertia = p.prey_shape.inertia_kgm2
    bx, by, bvx, bvy = (np.empty(n + 1) for _ in range(4))
    # body tables as the engine builds them (engine._work): robots, then the prey
    brad = np.full(n + 1, p.robot.radius_m)
    binv = np.full(n + 1, 1.0 / p.robot.mass_kg)
    brest = np.full(n + 1, p.robot.restitution)
    brad[n], binv[n], brest[n] = p.prey.radius_m, 1.0 / p.prey.mass_kg, p.prey.restitution
    nb = np.zeros((n, max(n - 1, 1)), np.int64)
    nb_cnt = np.zeros(n, np.int64)
    neighbours.full(n, nb, nb_cnt)
    cs = contacts.scratch(n, int(p.scenario.n_seg + p.scenario.n_disc), int(p.prey_shape.n))

    tr = Trajectory.empty(world)

    def record(k, vel):
        tr.prey_pos[k] = prey[:2]
        tr.prey_vel[k] = prey[2:4]
        tr.prey_angle[k], tr.prey_omega[k] = prey[4], prey[5]
        tr.rob_pos[k, :, 0] = x
        tr.rob_pos[k, :, 1] = y
        tr.rob_vel[k] = vel
        tr.rob_speed[k] = speed
        tr.rob_phi[k] = phi

    record(0, speed[:, None] * np.stack([np.cos(phi), np.sin(phi)], axis=1))
    for k in range(1, world.steps + 1):
        prey[5] += world.torque_at(prey[4]) / inertia * dt  # (before the force moves it)
        prey[2:4] += prey_dv
        speed += push_dv
        before = np.stack([x, y], axis=1)
        physics.step(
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
            p.scenario,
        )
        record(k, (np.stack([x, y], axis=1) - before) / dt)
    return tr


def drive_force(cfg: dict, v: float, volt: float) -> float:
    """A robot's net forward force (N) at forward speed v (m/s), both wheels at `volt`, no
    turning: eq. 2.2 at each wheel (shaft speed G v / r_w) and eq. 2.5a's numerator, the
    wheel torques over the wheel radius less the linear damping."""
    r, m = cfg["robot"], cfg["robot"]["motor"]
    g, rw = m["gear_ratio"], r["wheel_radius_m"]
    tau = motors.output_torque(
        volt,
        g * v / rw,
        m["torque_const_nmpa"],
        m["emf_const_vspr"],
        m["resistance_ohm"],
        m["coulomb_nm"],
        m["viscous_nmspr"],
        g,
    )
    return 2.0 * tau / rw - r["lin_damping_nspm"] * v


def whole_trials(overrides: list[str], trials: int, seed: int):
    """(trials, trajectories) DataFrames of whole engine trials (swarmvec.run)."""
    return swarmvec.run(list(overrides), trials=trials, seed=seed)


def steady_voltage(cfg: dict, v: float) -> float:
    """The voltage (both wheels) at which a robot cruises at forward speed v: the drive
    force is affine in the voltage (eq. 2.2a), so two evaluations give its root."""
    f0, f1 = drive_force(cfg, v, 0.0), drive_force(cfg, v, 1.0)
    return -f0 / (f1 - f0)


def free_speed(cfg: dict) -> float:
    """A robot's free-running speed at full voltage, dynamics.steady_speed (eq. 2.2 + 2.5a)."""
    r, m = cfg["robot"], cfg["robot"]["motor"]
    return dynamics.steady_speed(
        m["voltage_max_v"],
        r["mass_kg"],
        r["lin_damping_nspm"],
        r["wheel_radius_m"],
        m["torque_const_nmpa"],
        m["emf_const_vspr"],
        m["resistance_ohm"],
        m["coulomb_nm"],
        m["viscous_nmspr"],
        m["gear_ratio"],
    )
