"""The config schema: typed dataclasses registered with Hydra's ConfigStore as `schema`
(first in conf/config.yaml's defaults list), so that an unknown key or a value of the
wrong type is rejected at composition with the key named.

Each numeric field carries its unit and allowed range beside it (`num`, `whole`):
params.validate checks every value against them, and params.POINT, the typed record a
grid point's kernels read, is generated from these dataclasses (ints stay integers,
degrees become radians). The values themselves, and the reasons for them, live in conf/
(one place). A key added to conf/ must be added here too; tests/test_config.py checks
that the two agree.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from typing import Any, List, NamedTuple, Optional

from omegaconf import MISSING

INF = float("inf")


class Range(NamedTuple):
    """Allowed values of a numeric field: lo <= v <= hi (lo < v when lo_open)."""

    lo: float = -INF
    hi: float = INF
    lo_open: bool = False


def num(unit: str, lo: float = -INF, hi: float = INF, lo_open: bool = False) -> Any:
    """A float field (MISSING: conf/ gives the value) with its unit and range.

    unit: "m", "s", "kg", "deg" (params turns degrees into radians), "1" for pure numbers,
    or a phrase for normalised quantities ("fraction of full voltage")."""
    return field(default=MISSING, metadata={"unit": unit, "range": Range(lo, hi, lo_open)})


def whole(unit: str, lo: float = -INF, hi: float = INF, lo_open: bool = False) -> Any:
    """An int field (a count or a number of steps) with its unit and range."""
    return num(unit, lo, hi, lo_open)


POSITIVE = {"lo": 0.0, "lo_open": True}
NONNEG = {"lo": 0.0}
UNIT = {"lo": 0.0, "hi": 1.0}
HALF_TURN = {"lo": 0.0, "hi": 180.0}  # angles that are magnitudes or half-openings
SPEED = "fraction of full voltage"
GAIN = "turn command per rad"


class Record(Enum):
    prey = "prey"  # prey samples only (trajectories.parquet)
    robots = "robots"  # plus robot poses, FSM states and LEDs (robots.parquet)


class PreyShape(Enum):
    disc = "disc"  # the thesis's (Table 4.1): prey.radius_m
    polygon = "polygon"  # a convex polygon, prey.vertices_m (shapes.py)


class AlphaFrom(Enum):
    robot = "robot"  # the thesis's (3.3.2): the nest's direction from the robot's own position
    prey = "prey"  # from the prey's position the robot estimates (odometry, camera range, bearing)


class Sideways(Enum):
    skid = "skid"  # the thesis's eq. 2.6d-e: a contact moves a robot any way for a step
    grip = "grip"  # the wheels' sideways Coulomb friction (robot.wheel_grip_coeff)


@dataclass
class Sim:
    dt_s: float = num("s", **POSITIVE)
    max_steps: int = whole("steps", lo=0.0, hi=10_000_000, lo_open=True)
    success_dist_m: float = num("m", **NONNEG)
    time_limit_s_per_kg: float = num("s/kg", **NONNEG)
    contact_iterations: int = whole("passes", **POSITIVE)
    contact_slop_m: float = num("m", **NONNEG)
    contact_bias: float = num("1", **UNIT)
    restitution_threshold_mps: float = num("m/s", **NONNEG)
    gravity_mps2: float = num("m/s^2", **POSITIVE)
    grid_min_robots: int = whole("robots", **POSITIVE)


@dataclass
class Arena:
    width_m: float = num("m", **POSITIVE)
    height_m: float = num("m", **POSITIVE)
    wall_restitution: float = num("1", **UNIT)
    nest_x_m: float = num("m")
    nest_y_m: float = num("m")
    nest_radius_m: float = num("m", **POSITIVE)
    start_x_m: List[float] = num("m")  # [lo, hi]: inside the arena (params.validate)
    start_y_m: List[float] = num("m")
    start_heading_deg: float = num("deg", **HALF_TURN)


@dataclass
class Prey:
    x_m: float = num("m")  # inside the arena (params.validate)
    y_m: float = num("m")
    radius_m: float = num("m", **POSITIVE)
    friction_coeff: float = num("1", **NONNEG)
    restitution: float = num("1", **UNIT)
    shape: PreyShape = MISSING  # params: POINT's prey_shape record (shapes.py)
    # each [x, y] (m), body frame: a polygon's vertices (checked by shapes.vertices)
    vertices_m: List[Any] = field(default_factory=list)


@dataclass
class Motor:
    voltage_max_v: float = num("V", **POSITIVE)
    torque_const_nmpa: float = num("N m/A", **NONNEG)
    emf_const_vspr: float = num("V s/rad", **NONNEG)
    resistance_ohm: float = num("ohm", **POSITIVE)
    coulomb_nm: float = num("N m", **NONNEG)
    viscous_nmspr: float = num("N m s/rad", **NONNEG)
    gear_ratio: float = num("1", **POSITIVE)


@dataclass
class Robot:
    mass_kg: float = num("kg", **POSITIVE)
    radius_m: float = num("m", **POSITIVE)
    restitution: float = num("1", **UNIT)
    inertia_kgm2: float = num("kg m^2", **POSITIVE)
    lin_damping_nspm: float = num("N s/m", **NONNEG)
    rot_damping_nms: float = num("N m s", **NONNEG)
    wheel_radius_m: float = num("m", **POSITIVE)
    sideways: Sideways = MISSING  # params: POINT's robot.sideways, 0 skid, 1 grip
    wheel_grip_coeff: float = num("1", **NONNEG)
    motor: Motor = field(default_factory=Motor)


@dataclass
class IR:
    offset_deg: float = num("deg", **HALF_TURN)
    opening_deg: float = num("deg", **HALF_TURN)
    range_m: float = num("m", **POSITIVE)
    noise_sigma: float = num("1", **NONNEG)


@dataclass
class Bumper:
    span_deg: float = num("deg", **HALF_TURN)
    size_m: float = num("m", **POSITIVE)


@dataclass
class Camera:
    range_m: float = num("m", **POSITIVE)
    dist_noise_sigma: float = num("1", **NONNEG)
    bearing_noise_rad: float = num("rad", **NONNEG)


@dataclass
class Odometry:
    wheel_noise_sigma: float = num("1", **NONNEG)


@dataclass
class Sensors:
    ir: IR = field(default_factory=IR)
    bumper: Bumper = field(default_factory=Bumper)
    camera: Camera = field(default_factory=Camera)
    odometry: Odometry = field(default_factory=Odometry)


# controller: speeds are fractions of the full motor voltage; gains, times and distances
# are >= 0 (a negative one inverts or breaks a behaviour)


@dataclass
class Walk:
    speed: float = num(SPEED, **UNIT)
    turn_rate_hz: float = num("1/s", **NONNEG)  # and <= 1/sim.dt_s (params.validate)
    turn_sigma_deg: float = num("deg", **NONNEG)
    heading_gain: float = num(GAIN, **NONNEG)


@dataclass
class Avoid:
    ir_threshold: float = num("IR proximity", **UNIT)
    time_s: float = num("s", **NONNEG)
    turn: float = num("turn command", **UNIT)
    reverse_proximity: float = num("IR proximity", **UNIT)
    reverse_speed: float = num(SPEED, **UNIT)


@dataclass
class Approach:
    speed: float = num(SPEED, **UNIT)
    near_m: float = num("m", **NONNEG)
    bearing_gain: float = num(GAIN, **NONNEG)


@dataclass
class Follow:
    speed: float = num(SPEED, **UNIT)
    min_dist_m: float = num("m", **NONNEG)
    lost_s: float = num("s", **NONNEG)
    bearing_gain: float = num(GAIN, **NONNEG)


@dataclass
class Prepare:
    circle_speed: float = num(SPEED, **UNIT)
    gap_m: float = num("m", **NONNEG)
    gap_gain: float = num("turn command per m", **NONNEG)
    bearing_gain: float = num(GAIN, **NONNEG)
    alpha_behind_deg: float = num("deg", **HALF_TURN)
    free_dist_m: float = num("m", **NONNEG)
    free_angle_deg: float = num("deg", **HALF_TURN)
    alpha_from: AlphaFrom = MISSING  # params: POINT's controller.prepare.alpha_from, 0 robot, 1 prey


@dataclass
class Transport:
    push_speed: float = num(SPEED, **UNIT)
    face_gain: float = num(GAIN, **NONNEG)
    slide_gain: float = num("1", **NONNEG)
    slide_max_deg: float = num("deg", **HALF_TURN)
    alpha_realign_deg: float = num("deg", **HALF_TURN)
    prey_lost_s: float = num("s", **NONNEG)


@dataclass
class Recruitment:
    wait_timeout_s: float = num("s", **NONNEG)
    wait_face_gain: float = num(GAIN, **NONNEG)
    pair_dist_m: float = num("m", **NONNEG)
    pair_min_wait_s: float = num("s", **NONNEG)
    speed: float = num(SPEED, **UNIT)
    heading_gain: float = num(GAIN, **NONNEG)
    ir_steer_gain: float = num("rad per IR proximity", **NONNEG)
    out_timeout_s: float = num("s", **NONNEG)
    nest_reached_m: float = num("m", **NONNEG)


@dataclass
class Stagnation:  # Kube & Bonabeau 2000 (stalled events)
    stall_s: float = num("s", **POSITIVE)
    progress_m: float = num("m", **POSITIVE)
    realign_s: float = num("s", **POSITIVE)
    reposition_s: float = num("s", **POSITIVE)
    back_off_speed: float = num(SPEED, **UNIT)


@dataclass
class Occlusion:  # Chen et al. 2015 (goal_occluded events)
    margin_deg: float = num("deg", **HALF_TURN)


@dataclass
class Controller:
    walk: Walk = field(default_factory=Walk)
    avoid: Avoid = field(default_factory=Avoid)
    approach: Approach = field(default_factory=Approach)
    follow: Follow = field(default_factory=Follow)
    prepare: Prepare = field(default_factory=Prepare)
    transport: Transport = field(default_factory=Transport)
    recruitment: Recruitment = field(default_factory=Recruitment)
    stagnation: Stagnation = field(default_factory=Stagnation)
    occlusion: Occlusion = field(default_factory=Occlusion)


# scenario: the world's static obstacles (obstacles.py), set by a conf/scenario/ option

# The rows are typed List[Any] (OmegaConf rejects the int 5 in a List[List[float]]);
# obstacles.shapes checks each row's length, numbers and ranges, naming the row.


@dataclass
class Scenario:
    name: str = MISSING  # the option's name, as in the results' columns
    # each [x0, y0, x1, y1] (m): a wall segment
    segments: List[Any] = field(default_factory=list)
    # each [x_lo, y_lo, x_hi, y_hi] (m): an axis-aligned box (four segments)
    boxes: List[Any] = field(default_factory=list)
    # each [x, y, radius] (m): a pillar
    discs: List[Any] = field(default_factory=list)


@dataclass
class Config:
    prey_mass: float = num("kg", **POSITIVE)
    recruit: bool = MISSING
    n_robots: int = whole("robots", lo=0.0, hi=4096, lo_open=True)
    trials: int = MISSING
    seed: int = MISSING
    out: Optional[str] = None
    quiet: bool = MISSING
    record: Record = MISSING
    cluster: Optional[str] = None
    workers: Optional[int] = None
    shard_trials: Optional[int] = None
    record_every_s: float = num("s", **POSITIVE)  # and >= sim.dt_s (params.validate)
    sim: Sim = field(default_factory=Sim)
    arena: Arena = field(default_factory=Arena)
    robot: Robot = field(default_factory=Robot)
    prey: Prey = field(default_factory=Prey)
    sensors: Sensors = field(default_factory=Sensors)
    controller: Controller = field(default_factory=Controller)
    # the strategy file (conf/strategy/, the `strategy` group), checked by strategies.check
    strategy: Any = MISSING
    scenario: Scenario = field(default_factory=Scenario)


# settings of a whole run (never swept, not grid columns) and those of them that only place it
from .columns import PLACEMENT_KEYS, RUN_KEYS  # noqa: E402, F401  (re-exported)


def register() -> None:
    """Store the schema (idempotent: ConfigStore replaces an entry of the same name)."""
    from hydra.core.config_store import ConfigStore

    ConfigStore.instance().store(name="schema", node=Config)
