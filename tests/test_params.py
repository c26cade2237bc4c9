"""Parameters a simulation cannot run with raise params.ParamError naming the parameter,
before anything is simulated; good ones become the numbers the engine reads."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from conftest import compose

from swarmvec import batch, config
from swarmvec import params as P

NAN, INF = float("nan"), float("inf")
BAD = [
    # (parameter, a value that cannot be simulated)
    ("robot.mass_kg", 0.0),
    ("robot.mass_kg", -3.0),
    ("prey_mass", 0.0),
    ("prey_mass", -4.5),
    ("robot.radius_m", 0.0),
    ("robot.radius_m", -0.2),
    ("prey.radius_m", 0.0),
    ("prey.radius_m", -1.0),
    ("sim.dt_s", 0.0),
    ("sim.dt_s", -0.01),
    ("prey_mass", NAN),
    ("robot.mass_kg", NAN),
    ("sim.dt_s", NAN),
    ("robot.motor.gear_ratio", NAN),
    ("sensors.ir.noise_sigma", NAN),
    ("robot.inertia_kgm2", INF),
    ("robot.radius_m", -INF),
    ("prey.friction_coeff", -0.1),
    ("robot.restitution", 1.5),
    ("n_robots", 0),
    ("sim.max_steps", 0),
    ("robot.mass_kg", "heavy"),
    ("robot.mass_kg", True),
]


def set_path(cfg: dict, path: str, value) -> dict:
    node = cfg
    *parents, leaf = path.split(".")
    for part in parents:
        node = node[part]
    node[leaf] = value
    return cfg


def with_value(path: str, value) -> dict:
    """The default config with one value replaced after composition (as a caller of the
    engine may hand it any dict)."""
    return set_path(compose(), path, value)


def override_text(path: str, value) -> str:
    v = str(value).lower() if isinstance(value, bool) else value
    if isinstance(v, float) and math.isnan(v):
        v = "nan"
    elif isinstance(v, float) and math.isinf(v):
        v = "inf" if v > 0 else "-inf"
    return f"{path}={v}"


def key_pattern(path: str) -> str:
    return r"(^|\W)" + re.escape(path) + r"\b"


@pytest.fixture
def no_simulation(monkeypatch):
    """Fail the test if the engine is ever called."""
    calls = []
    monkeypatch.setattr(batch, "advance", lambda *a, **k: calls.append(a))
    yield calls
    assert calls == [], "the engine ran with bad parameters"


def make_and_run(cfgs, trials=2):
    b = batch.make_batch(cfgs, trials, 0)
    return batch.run(b)


@pytest.mark.parametrize("path,value", BAD)
def test_bad_parameter_raises_param_error_naming_it(path, value, no_simulation):
    cfg = with_value(path, value)
    with pytest.raises(P.ParamError, match=key_pattern(path)):
        P.build_point(cfg)
    with pytest.raises(P.ParamError, match=key_pattern(path)):
        make_and_run([cfg])


@pytest.mark.parametrize("path,value", BAD)
def test_bad_parameter_on_the_command_line_is_rejected_at_composition(path, value):
    """From the overrides a user types: composition (or at the latest the batch) rejects
    the value with a ValueError that names the key."""
    from swarmvec.config import compose_one

    with pytest.raises(ValueError, match=re.escape(path)):
        batch.make_batch([compose_one([override_text(path, value)])], 1, 0)


@pytest.mark.parametrize("path,value", [("robot.mass_kg", 0.0), ("prey_mass", NAN)])
def test_one_bad_grid_point_stops_the_whole_batch(path, value, no_simulation):
    with pytest.raises(P.ParamError, match=key_pattern(path)):
        make_and_run([compose(), with_value(path, value)])


def test_missing_parameter_is_named(no_simulation):
    cfg = compose()
    del cfg["robot"]["mass_kg"]
    with pytest.raises(P.ParamError, match=key_pattern("robot.mass_kg")):
        make_and_run([cfg])


@pytest.mark.parametrize(
    "changes",
    [
        {"n_robots": 500},  # the default 6 x 4 m box
        {"n_robots": 5, "arena.start_x_m": [1.0, 1.5], "arena.start_y_m": [1.0, 1.5]},  # 4 fit at most
    ],
)
def test_more_robots_than_fit_in_the_start_box(changes, no_simulation):
    cfg = compose()
    for path, value in changes.items():
        set_path(cfg, path, value)
    with pytest.raises(P.ParamError, match="n_robots"):
        make_and_run([cfg])


def test_start_box_outside_the_arena_is_rejected(no_simulation):
    with pytest.raises(P.ParamError, match="start_x_m"):
        make_and_run([with_value("arena.start_x_m", [1.0, 20.0])])


def test_prey_outside_the_arena_is_rejected(no_simulation):
    with pytest.raises(P.ParamError, match="prey"):
        make_and_run([with_value("prey.x_m", 13.5)])  # radius 1 m: its disc crosses the east wall


def test_param_error_is_a_value_error():
    assert issubclass(P.ParamError, ValueError)


# ---------------------------------------------------------------------------- good parameters


def test_default_config_becomes_the_thesis_numbers(cfg, phys):
    assert phys.dtype == P.POINT
    assert all(np.isfinite(P.column(phys, f.record)) for f in P.describe())
    assert phys.sim.dt_s == 0.01 and phys.sim.max_steps == 50_000
    assert (phys.arena.width_m, phys.arena.height_m) == (14.0, 10.0)
    assert (phys.arena.nest_x_m, phys.arena.nest_y_m, phys.arena.nest_radius_m) == (1.2, 1.2, 0.2)
    assert (phys.prey.x_m, phys.prey.y_m, phys.prey.radius_m) == (11.5, 7.5, 1.0)
    assert (phys.prey.friction_coeff, phys.prey.restitution) == (1.2, 0.5)
    assert (phys.robot.radius_m, phys.robot.mass_kg, phys.robot.restitution) == (0.2, 3.0, 0.5)
    assert phys.sensors.ir.offset_rad == pytest.approx(math.pi / 4)
    assert phys.sensors.ir.opening_rad == pytest.approx(math.pi / 3)
    assert phys.sensors.ir.range_m == 0.8 and phys.sensors.camera.range_m == 1.0
    assert phys.sensors.bumper.span_rad == pytest.approx(math.pi / 3)
    assert phys.sensors.bumper.size_m == 0.05
    assert phys.arena.start_heading_rad == pytest.approx(3 * math.pi / 4)
    a = phys.arena
    assert (a.start_x_lo_m, a.start_x_hi_m, a.start_y_lo_m, a.start_y_hi_m) == (1, 7, 1, 5)
    assert phys.sim.contact_iterations == 5 and phys.sim.success_dist_m == 0.8
    assert phys.sim.time_limit_s == pytest.approx(300.0)
    assert phys.sim.record_every == 10
    # whole numbers stay integers
    for name in ("max_steps", "contact_iterations", "grid_min_robots", "record_every"):
        assert P.POINT["sim"][name] == np.int64, name


def test_time_limit_scales_with_prey_mass():
    assert P.build_point(compose("prey_mass=4.5")).sim.time_limit_s == pytest.approx(450.0)


@pytest.mark.parametrize(
    "override",
    [
        "robot.restitution=0",
        "robot.restitution=1",
        "prey.friction_coeff=0",
        "sensors.ir.noise_sigma=0",
        "n_robots=1",
        "n_robots=12",
    ],
)
def test_boundary_values_are_accepted(override):
    P.build_point(compose(override))
    batch.make_batch([compose(override)], 1, 0)


def test_a_record_interval_of_no_whole_number_of_steps_is_refused_not_rounded(no_simulation):
    """record_every_s=0.015 at sim.dt_s=0.01 was sampled every 0.02 s, silently; the samples
    are at t = k * record_every_s (docs/outputs.md) only for a whole number of steps."""
    with pytest.raises(
        P.ParamError,
        match=r"^record_every_s=0.015: must be a whole number of steps of sim.dt_s=0.01, e.g. 0.01 or 0.02$",
    ):
        P.build_point(with_value("record_every_s", 0.015))
    from swarmvec.config import compose_one

    with pytest.raises(ValueError, match="^record_every_s=0.015: must be a whole number of steps"):
        compose_one(["record_every_s=0.015"])  # refused as typed, before any batch
    for ok in ("record_every_s=0.1", "record_every_s=0.3", "record_every_s=0.07"):  # 0.3 / 0.01 = 29.999...
        assert P.build_point(compose(ok)).sim.record_every == round(float(ok.split("=")[1]) / 0.01)
    assert P.build_point(compose("record_every_s=0.015", "sim.dt_s=0.005")).sim.record_every == 3


def test_start_poses_are_in_the_box_without_overlap():
    cfg = compose("n_robots=12")
    st = batch.make_batch([cfg], 20, 3).state
    assert np.all((st.x >= 1) & (st.x <= 7) & (st.y >= 1) & (st.y <= 5))
    assert np.all(np.abs(st.phi) <= 3 * math.pi / 4)
    for t in range(20):
        d = np.hypot(st.x[t, :, None] - st.x[t, None, :], st.y[t, :, None] - st.y[t, None, :])
        assert d[~np.eye(12, dtype=bool)].min() >= 0.4
    assert np.all(st.speed == 0) and np.all(st.prey_vx == 0)  # at rest (Table 4.1)
    assert np.array_equal(st.x_est, st.x) and np.array_equal(st.phi_est, st.phi)


def test_start_poses_never_overlap_the_prey():
    """A prey placed over the start box: the robots are placed in the box clear of it
    (state.py), never inside the prey."""
    cfg = compose("prey.x_m=4.0", "prey.y_m=3.0")
    st = batch.make_batch([cfg], 20, 0).state
    gap = np.hypot(st.x - 4.0, st.y - 3.0) - (cfg["prey"]["radius_m"] + cfg["robot"]["radius_m"])
    assert gap.min() >= 0.0, f"{(gap < 0).sum()} robots start overlapping the prey"
    a = cfg["arena"]
    assert np.all((a["start_x_m"][0] <= st.x) & (st.x <= a["start_x_m"][1]))
    assert np.all((a["start_y_m"][0] <= st.y) & (st.y <= a["start_y_m"][1]))


@pytest.mark.parametrize("value,recruit", [("on", True), ("off", False), ("true", True), ("false", False)])
def test_recruit_switch_selects_the_strategy_table(value, recruit):
    """recruit accepts on/off/true/false, and the config holds it as a bool."""
    cfg = compose(f"recruit={value}")
    assert cfg["recruit"] is recruit
    prm = batch.build_params([cfg])
    want = config.load_strategy("thesis", recruit)
    assert np.array_equal(prm.tables.trans_event[0], want.trans_event), f"recruit={value}: wrong table"
    assert np.array_equal(prm.tables.trans_next[0], want.trans_next), f"recruit={value}: wrong table"


def test_a_broken_strategy_is_rejected_by_the_batch_too():
    cfg = compose()
    cfg["strategy"]["states"]["walk"]["action"] = "telepathy"
    with pytest.raises(P.ParamError, match="state walk: action='telepathy': unknown; actions: walk"):
        batch.make_batch([cfg], 1, 0)


def test_every_number_of_the_schema_has_a_unit_and_a_range():
    import dataclasses
    import typing

    from swarmvec import schema

    missing = []

    def walk(cls, prefix):
        hints = typing.get_type_hints(cls)
        for f in dataclasses.fields(cls):
            tp = hints[f.name]
            if dataclasses.is_dataclass(tp):
                walk(tp, prefix + f.name + ".")
            elif tp in (int, float) and prefix + f.name not in ("trials", "seed"):
                if not isinstance(f.metadata.get("range"), schema.Range) or not f.metadata.get("unit"):
                    missing.append(prefix + f.name)

    walk(schema.Config, "")
    assert missing == []


def test_point_fields_are_the_config_in_kernel_units(cfg, phys):
    """Each field of the record is its config value, degrees in radians, intervals split,
    whole numbers as int64; derived fields are said how."""
    for f in P.describe():
        got = P.column(phys, f.record)
        if not f.config:
            assert f.how and f.range is None
            continue
        v = P.get(cfg, f.config)
        want = v[f.part] if f.part >= 0 else v
        if f.config.endswith("_deg"):
            assert f.record.endswith("_rad") and got == pytest.approx(math.radians(want), rel=1e-15)
        else:
            assert got == want, f.record
        dt = P.POINT
        for part in f.record.split("."):
            dt = dt[part]
        assert (dt == np.int64) == isinstance(want, int), f.record
