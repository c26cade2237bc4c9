"""Static parameters of a grid point, kept apart from the dynamic State.

`Params` holds, for every grid point of a batch, a flat float64 vector of physical
and behaviour constants (`phys`, indexed by the module-level constants below, which
Numba folds as compile-time ints) and the controller's integer tables (fsm.py).
`build_phys(cfg)` is the one place a composed config becomes numbers.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

# Indices into Params.phys. Order is free; each entry of _PHYS says where its value
# comes from in the config (units are in the config key names).
(DT, GRAV, CONTACT_ITERS, SUCCESS_DIST, TIME_LIMIT, MAX_STEPS, RECORD_EVERY,
 ARENA_W, ARENA_H, WALL_E, NEST_X, NEST_Y, NEST_R,
 START_X0, START_X1, START_Y0, START_Y1, START_HEAD,
 PREY_X0, PREY_Y0, PREY_R, PREY_M, PREY_MU, PREY_E,
 ROBOT_R, ROBOT_M, ROBOT_E, ROBOT_I, LIN_DAMP, ROT_DAMP, WHEEL_R,
 U_MAX, C_T, C_E, R_OHM, C_C, C_V, GEAR,
 IR_OFFSET, IR_OPEN, IR_RANGE, IR_SIGMA, BUMP_SPAN, BUMP_SIZE,
 CAM_RANGE, CAM_DSIGMA, CAM_BSIGMA, ODO_SIGMA,
 WALK_SPEED, WALK_TURN_RATE, WALK_TURN_SIGMA, WALK_GAIN,
 AVOID_THR, AVOID_TIME,
 APPROACH_SPEED, APPROACH_NEAR,
 FOLLOW_SPEED, FOLLOW_MIN, FOLLOW_LOST,
 CIRCLE_SPEED, CIRCLE_GAP, CIRCLE_GAIN, ALPHA_BEHIND, FREE_DIST, FREE_ANGLE,
 PUSH_SPEED, FACE_GAIN, SLIDE_GAIN, SLIDE_MAX, ALPHA_REALIGN, PREY_LOST,
 WAIT_TIMEOUT, PAIR_DIST, PAIR_MIN_WAIT, RECRUIT_SPEED, RECRUIT_TIMEOUT, NEST_REACHED,
 GRID_MIN, CONTACT_SLOP, CONTACT_BIAS, BOUNCE_MIN, GRIP_MU, SIDEWAYS, N_PHYS) = range(84)

_DEG = math.pi / 180.0

# (index, config path, scale): phys[index] = scale * cfg[path]
_PHYS = [
    (DT, "sim.dt_s", 1.0), (GRAV, "sim.gravity_mps2", 1.0),
    (CONTACT_ITERS, "sim.contact_iterations", 1.0), (SUCCESS_DIST, "sim.success_dist_m", 1.0),
    (MAX_STEPS, "sim.max_steps", 1.0), (GRID_MIN, "sim.grid_min_robots", 1.0),
    (CONTACT_SLOP, "sim.contact_slop_m", 1.0), (CONTACT_BIAS, "sim.contact_bias", 1.0),
    (BOUNCE_MIN, "sim.restitution_threshold_mps", 1.0),
    (ARENA_W, "arena.width_m", 1.0), (ARENA_H, "arena.height_m", 1.0),
    (WALL_E, "arena.wall_restitution", 1.0),
    (NEST_X, "arena.nest_x_m", 1.0), (NEST_Y, "arena.nest_y_m", 1.0),
    (NEST_R, "arena.nest_radius_m", 1.0), (START_HEAD, "arena.start_heading_deg", _DEG),
    (PREY_X0, "prey.x_m", 1.0), (PREY_Y0, "prey.y_m", 1.0), (PREY_R, "prey.radius_m", 1.0),
    (PREY_M, "prey_mass", 1.0), (PREY_MU, "prey.friction_coeff", 1.0),
    (PREY_E, "prey.restitution", 1.0),
    (ROBOT_R, "robot.radius_m", 1.0), (ROBOT_M, "robot.mass_kg", 1.0),
    (ROBOT_E, "robot.restitution", 1.0), (ROBOT_I, "robot.inertia_kgm2", 1.0),
    (GRIP_MU, "robot.wheel_grip_coeff", 1.0),
    (LIN_DAMP, "robot.lin_damping_nspm", 1.0), (ROT_DAMP, "robot.rot_damping_nms", 1.0),
    (WHEEL_R, "robot.wheel_radius_m", 1.0),
    (U_MAX, "robot.motor.voltage_max_v", 1.0), (C_T, "robot.motor.torque_const_nmpa", 1.0),
    (C_E, "robot.motor.emf_const_vspr", 1.0), (R_OHM, "robot.motor.resistance_ohm", 1.0),
    (C_C, "robot.motor.coulomb_nm", 1.0), (C_V, "robot.motor.viscous_nmspr", 1.0),
    (GEAR, "robot.motor.gear_ratio", 1.0),
    (IR_OFFSET, "sensors.ir.offset_deg", _DEG), (IR_OPEN, "sensors.ir.opening_deg", _DEG),
    (IR_RANGE, "sensors.ir.range_m", 1.0), (IR_SIGMA, "sensors.ir.noise_sigma", 1.0),
    (BUMP_SPAN, "sensors.bumper.span_deg", _DEG), (BUMP_SIZE, "sensors.bumper.size_m", 1.0),
    (CAM_RANGE, "sensors.camera.range_m", 1.0),
    (CAM_DSIGMA, "sensors.camera.dist_noise_sigma", 1.0),
    (CAM_BSIGMA, "sensors.camera.bearing_noise_rad", 1.0),
    (ODO_SIGMA, "sensors.odometry.wheel_noise_sigma", 1.0),
    (WALK_SPEED, "controller.walk.speed", 1.0),
    (WALK_TURN_RATE, "controller.walk.turn_rate_hz", 1.0),
    (WALK_TURN_SIGMA, "controller.walk.turn_sigma_deg", _DEG),
    (WALK_GAIN, "controller.walk.heading_gain", 1.0),
    (AVOID_THR, "controller.avoid.ir_threshold", 1.0), (AVOID_TIME, "controller.avoid.time_s", 1.0),
    (APPROACH_SPEED, "controller.approach.speed", 1.0),
    (APPROACH_NEAR, "controller.approach.near_m", 1.0),
    (FOLLOW_SPEED, "controller.follow.speed", 1.0), (FOLLOW_MIN, "controller.follow.min_dist_m", 1.0),
    (FOLLOW_LOST, "controller.follow.lost_s", 1.0),
    (CIRCLE_SPEED, "controller.prepare.circle_speed", 1.0),
    (CIRCLE_GAP, "controller.prepare.gap_m", 1.0), (CIRCLE_GAIN, "controller.prepare.gap_gain", 1.0),
    (ALPHA_BEHIND, "controller.prepare.alpha_behind_deg", _DEG),
    (FREE_DIST, "controller.prepare.free_dist_m", 1.0),
    (FREE_ANGLE, "controller.prepare.free_angle_deg", _DEG),
    (PUSH_SPEED, "controller.transport.push_speed", 1.0),
    (FACE_GAIN, "controller.transport.face_gain", 1.0),
    (SLIDE_GAIN, "controller.transport.slide_gain", 1.0),
    (SLIDE_MAX, "controller.transport.slide_max_deg", _DEG),
    (ALPHA_REALIGN, "controller.transport.alpha_realign_deg", _DEG),
    (PREY_LOST, "controller.transport.prey_lost_s", 1.0),
    (WAIT_TIMEOUT, "controller.recruitment.wait_timeout_s", 1.0),
    (PAIR_DIST, "controller.recruitment.pair_dist_m", 1.0),
    (PAIR_MIN_WAIT, "controller.recruitment.pair_min_wait_s", 1.0),
    (RECRUIT_SPEED, "controller.recruitment.speed", 1.0),
    (RECRUIT_TIMEOUT, "controller.recruitment.out_timeout_s", 1.0),
    (NEST_REACHED, "controller.recruitment.nest_reached_m", 1.0),
]

# (key, must be > 0) for the physical quantities a simulation cannot run without
_POSITIVE = ["sim.grid_min_robots", "sim.dt_s", "sim.gravity_mps2", "sim.max_steps", "sim.contact_iterations",
             "arena.width_m", "arena.height_m", "arena.nest_radius_m", "prey.radius_m",
             "prey_mass", "robot.radius_m", "robot.mass_kg", "robot.inertia_kgm2",
             "robot.wheel_radius_m", "robot.motor.resistance_ohm", "robot.motor.gear_ratio",
             "robot.motor.voltage_max_v", "sensors.ir.range_m", "sensors.camera.range_m",
             "sensors.bumper.size_m", "record_every_s", "n_robots"]
_NONNEG = ["sim.contact_slop_m", "sim.restitution_threshold_mps", "robot.wheel_grip_coeff",
           "sim.success_dist_m",
           "sim.time_limit_s_per_kg", "prey.friction_coeff",
           "robot.lin_damping_nspm", "robot.rot_damping_nms", "robot.motor.coulomb_nm",
           "robot.motor.viscous_nmspr", "sensors.ir.noise_sigma", "sensors.camera.dist_noise_sigma",
           "sensors.camera.bearing_noise_rad", "sensors.odometry.wheel_noise_sigma",
           "robot.motor.torque_const_nmpa", "robot.motor.emf_const_vspr"]
_UNIT = ["sim.contact_bias", "arena.wall_restitution", "prey.restitution", "robot.restitution",
         # speeds are fractions of the full motor voltage; the IR threshold is a proximity
         "controller.walk.speed", "controller.approach.speed", "controller.follow.speed",
         "controller.prepare.circle_speed", "controller.transport.push_speed",
         "controller.recruitment.speed", "controller.avoid.ir_threshold"]
# gains, times and distances of the controller: a negative one inverts or breaks a behaviour
_NONNEG += ["controller.walk.turn_rate_hz", "controller.walk.turn_sigma_deg",
            "controller.walk.heading_gain", "controller.avoid.time_s", "controller.approach.near_m",
            "controller.follow.min_dist_m", "controller.follow.lost_s", "controller.prepare.gap_m",
            "controller.prepare.gap_gain", "controller.prepare.free_dist_m",
            "controller.transport.face_gain", "controller.transport.prey_lost_s",
            "controller.transport.slide_gain", "controller.recruitment.pair_min_wait_s",
            "controller.recruitment.wait_timeout_s", "controller.recruitment.pair_dist_m",
            "controller.recruitment.out_timeout_s", "controller.recruitment.nest_reached_m"]
# angles in degrees that are magnitudes or half-openings
_HALF_TURN = ["arena.start_heading_deg", "sensors.ir.offset_deg", "sensors.ir.opening_deg",
              "sensors.bumper.span_deg", "controller.prepare.alpha_behind_deg",
              "controller.prepare.free_angle_deg", "controller.transport.alpha_realign_deg",
              "controller.transport.slide_max_deg"]


# robot.sideways, as the integer the kernels read (physics.py)
SIDEWAYS_MODELS = ("skid", "grip")
SIDEWAYS_SKID, SIDEWAYS_GRIP = 0, 1


class ParamError(ValueError):
    """A parameter value a simulation cannot run with; the message names the key."""


def get(cfg: dict, path: str):
    node = cfg
    for part in path.split("."):
        if not isinstance(node, dict) or part not in node:
            raise ParamError(f"{path}: missing from the config")
        node = node[part]
    return node


def _number(cfg: dict, path: str) -> float:
    v = get(cfg, path)
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ParamError(f"{path}={v!r}: must be a number")
    v = float(v)
    if not math.isfinite(v):
        raise ParamError(f"{path}={v}: must be finite")
    return v


def _choice(cfg: dict, path: str, allowed: tuple) -> str:
    v = get(cfg, path)
    v = getattr(v, "value", v)        # an Enum from the schema
    if v not in allowed:
        raise ParamError(f"{path}={v!r}: must be one of {', '.join(allowed)}")
    return v


def validate(cfg: dict) -> None:
    """Raise ParamError naming the first key whose value cannot be simulated."""
    _choice(cfg, "robot.sideways", SIDEWAYS_MODELS)
    for path in [p for _, p, _ in _PHYS] + ["sim.time_limit_s_per_kg"]:
        _number(cfg, path)
    for path in _POSITIVE:
        if _number(cfg, path) <= 0:
            raise ParamError(f"{path}={get(cfg, path)}: must be > 0")
    for path in _NONNEG:
        if _number(cfg, path) < 0:
            raise ParamError(f"{path}={get(cfg, path)}: must be >= 0")
    for path in _UNIT:
        if not 0.0 <= _number(cfg, path) <= 1.0:
            raise ParamError(f"{path}={get(cfg, path)}: must be in [0, 1]")
    for path in _HALF_TURN:
        if not 0.0 <= _number(cfg, path) <= 180.0:
            raise ParamError(f"{path}={get(cfg, path)}: must be in [0, 180] degrees")
    # the walk changes heading with probability turn_rate * dt per step
    if _number(cfg, "controller.walk.turn_rate_hz") * _number(cfg, "sim.dt_s") > 1.0:
        raise ParamError(f"controller.walk.turn_rate_hz={get(cfg, 'controller.walk.turn_rate_hz')}: "
                         f"must be <= 1/sim.dt_s (a per-step probability)")
    for path in ("sim.max_steps", "sim.contact_iterations", "n_robots"):
        if float(get(cfg, path)) != int(get(cfg, path)):
            raise ParamError(f"{path}={get(cfg, path)}: must be a whole number")
    if get(cfg, "sim.max_steps") > 10_000_000:
        raise ParamError(f"sim.max_steps={get(cfg, 'sim.max_steps')}: must be <= 10000000")
    if int(get(cfg, "n_robots")) > 4096:
        raise ParamError(f"n_robots={get(cfg, 'n_robots')}: must be <= 4096")
    w, h = _number(cfg, "arena.width_m"), _number(cfg, "arena.height_m")
    pr = _number(cfg, "prey.radius_m")
    px, py = _number(cfg, "prey.x_m"), _number(cfg, "prey.y_m")
    if not (pr <= px <= w - pr and pr <= py <= h - pr):
        raise ParamError(f"prey.x_m, prey.y_m=({px}, {py}): the prey must lie inside the "
                         f"{w} x {h} m arena")
    for axis, size in (("x", w), ("y", h)):
        lo, hi = get(cfg, f"arena.start_{axis}_m")
        rr = _number(cfg, "robot.radius_m")
        if not (0 <= lo - rr and hi + rr <= size and lo <= hi):
            raise ParamError(f"arena.start_{axis}_m=[{lo}, {hi}]: must be an interval inside "
                             f"the arena, a robot radius from the walls")
    rec = _number(cfg, "record_every_s") / _number(cfg, "sim.dt_s")
    if rec < 1 - 1e-9:
        raise ParamError(f"record_every_s={get(cfg, 'record_every_s')}: must be >= sim.dt_s")


def build_phys(cfg: dict) -> np.ndarray:
    """The phys vector of one grid point from its composed config (a plain dict)."""
    validate(cfg)
    p = np.full(N_PHYS, np.nan)
    for idx, path, scale in _PHYS:
        p[idx] = scale * _number(cfg, path)
    # a Python float product: inf, not a numpy warning, on overflow (checked below)
    p[TIME_LIMIT] = _number(cfg, "sim.time_limit_s_per_kg") * float(p[PREY_M])
    p[RECORD_EVERY] = max(1, int(round(_number(cfg, "record_every_s") / p[DT])))
    p[SIDEWAYS] = SIDEWAYS_MODELS.index(_choice(cfg, "robot.sideways", SIDEWAYS_MODELS))
    p[START_X0], p[START_X1] = (float(v) for v in get(cfg, "arena.start_x_m"))
    p[START_Y0], p[START_Y1] = (float(v) for v in get(cfg, "arena.start_y_m"))
    if not np.isfinite(p[TIME_LIMIT]):
        raise ParamError(f"prey_mass={get(cfg, 'prey_mass')}: the time limit "
                         f"sim.time_limit_s_per_kg x prey_mass overflows; use a physical mass")
    assert np.all(np.isfinite(p)), "every phys slot is filled"
    return p


class Params(NamedTuple):
    """Static description of the grid points of a batch.

    phys:     (n_points, N_PHYS) float64, indexed by this module's constants
    table:    (n_points, n_states, n_events) int16, next state or -1 (fsm.py)
    action:   (n_points, n_states) int8, motor primitive of each state
    led:      (n_points, n_states, 2) int8, LED colour shown in each state, [:, :, 1]
              for robots with the fsm.F_FLAGGED memory bit
    timeout:  (n_points, n_states) float64, s in a state before EV_TIMEOUT (0 = never)
    enter_flags: (n_points, n_states) int8, memory bits set on entering a state
    pusher:   (n_points, n_states) bool, the state counts as pushing the prey
    """
    phys: np.ndarray
    table: np.ndarray
    action: np.ndarray
    led: np.ndarray
    timeout: np.ndarray
    enter_flags: np.ndarray
    pusher: np.ndarray
