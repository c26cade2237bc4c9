"""Config composition against the schema, grid expansion with Hydra's override grammar,
and one-line ConfigErrors naming the key (no engine runs here)."""

from __future__ import annotations

import typing
from dataclasses import fields, is_dataclass

import pytest

from swarmvec import config as C
from swarmvec import params as P
from swarmvec import schema


def schema_paths(cls=schema.Config, prefix="") -> set[str]:
    out = set()
    hints = typing.get_type_hints(cls)
    for f in fields(cls):
        if is_dataclass(hints[f.name]):
            out |= schema_paths(hints[f.name], prefix + f.name + ".")
        else:
            out.add(prefix + f.name)
    return out


def leaf_paths(d: dict, prefix="") -> set[str]:
    out = set()
    for k, v in d.items():
        out |= leaf_paths(v, prefix + k + ".") if isinstance(v, dict) else {prefix + k}
    return out


# ------------------------------------------------------------------ schema <-> conf <-> params


def test_schema_and_conf_declare_the_same_keys():
    """A key added to conf/ needs a field in schema.py (and the reverse); the strategy file
    is data the strategy compiler checks (tests/test_strategies.py)."""
    cfg = C.compose_one()
    assert isinstance(cfg.pop("strategy"), dict)
    assert leaf_paths(cfg) | {"strategy"} == schema_paths()


def test_every_engine_parameter_has_a_schema_field():
    paths = schema_paths()
    missing = [f.config for f in P.describe() if f.config and f.config not in paths]
    assert missing == []


def test_schema_is_first_in_the_defaults_list():
    text = (C.conf_dir() / "config.yaml").read_text()
    defaults = text.split("defaults:")[1].split("\n\n")[0]
    items = [ln.split("#")[0].strip() for ln in defaults.splitlines() if ln.strip().startswith("-")]
    assert items[0] == "- schema"


def test_composed_values_have_the_schema_types():
    cfg = C.compose_one(["recruit=off", "prey_mass=3", "n_robots=4"])
    assert cfg["recruit"] is False
    assert isinstance(cfg["prey_mass"], float) and cfg["prey_mass"] == 3.0
    assert cfg["n_robots"] == 4 and isinstance(cfg["n_robots"], int)
    assert list(cfg["strategy"]["states"])[0] == "walk" and cfg["record"] == "prey"


@pytest.mark.parametrize(
    "word,value",
    [("on", True), ("off", False), ("true", True), ("false", False), ("True", True), ("OFF", False)],
)
def test_recruit_accepts_on_off_true_false(word, value):
    assert C.compose_one([f"recruit={word}"])["recruit"] is value


# ------------------------------------------------------------------ grid expansion


def test_the_users_grid_has_four_points_in_sweeper_order():
    plan = C.expand(["prey_mass=3,4.5", "recruit=on,off"])
    assert [(p.grid["prey_mass"], p.grid["recruit"]) for p in plan.points] == [
        (3.0, True),
        (3.0, False),
        (4.5, True),
        (4.5, False),
    ]
    assert plan.grid_keys == ["prey_mass", "recruit"]
    assert [p.config["prey_mass"] for p in plan.points] == [3.0, 3.0, 4.5, 4.5]
    assert [p.config["recruit"] for p in plan.points] == [True, False, True, False]
    assert plan.points[1].overrides == ["prey_mass=3", "recruit=off"]


def test_single_values_apply_to_every_point_and_are_not_grid_keys():
    plan = C.expand(["prey_mass=3,4.5", "robot.motor.gear_ratio=25", "trials=7"])
    assert len(plan.points) == 2 and plan.grid_keys == ["prey_mass"]
    assert all(p.config["robot"]["motor"]["gear_ratio"] == 25.0 for p in plan.points)
    assert plan.run["trials"] == 7 and plan.given == {"trials"}
    assert plan.columns == ["prey_mass", "recruit", "n_robots"]


def test_range_choice_and_nested_keys_sweep():
    plan = C.expand(["n_robots=range(3,6)", "sensors.ir.noise_sigma=choice(0,0.1)"])
    assert [(p.grid["n_robots"], p.grid["sensors.ir.noise_sigma"]) for p in plan.points] == [
        (3, 0.0),
        (3, 0.1),
        (4, 0.0),
        (4, 0.1),
        (5, 0.0),
        (5, 0.1),
    ]
    assert plan.columns == ["prey_mass", "recruit", "n_robots", "sensors.ir.noise_sigma"]


def test_config_group_choices_sweep_with_glob():
    plan = C.expand(["arena=glob(*)", "controller=thesis"])
    assert [p.grid["arena"] for p in plan.points] == ["thesis"]
    assert plan.points[0].config["arena"]["width_m"] == 14.0


def test_no_overrides_is_one_point():
    plan = C.expand([])
    assert len(plan.points) == 1 and plan.grid_keys == []
    assert plan.run == {
        "trials": 50,
        "seed": 0,
        "out": None,
        "quiet": False,
        "record": "prey",
        "cluster": None,
        "workers": None,
        "shard_trials": None,
    }


# ------------------------------------------------------------------ mistakes

BAD = [
    # (overrides, a fragment the one-line message must hold)
    (["prey_mas=3"], "prey_mas: unknown key; did you mean prey_mass?"),
    # a shell-split list (prey_mass=3, 4.5) and glob() of a key: Hydra's token list, "empty"
    (["prey_mass=3,"], "prey_mass=3,: ends in a comma; a list's values are one word, key=a,b"),
    (["prey_mass=glob(*)"], "prey_mass=glob(*): glob() sweeps the options of a config group"),
    (["scenario=glob(nope*)"], "scenario=glob(nope*): the sweep of scenario is empty"),
    # one value spelled two ways: two points of one config and the same trial seeds (they ran)
    (["prey_mass=3,3.0"], "prey_mass=3 and prey_mass=3.0: the same value of prey_mass (3) twice"),
    (["n_robots=5,05"], "n_robots=5 and n_robots=05: the same value of n_robots (5) twice"),
    (["prey_mass=3,4.5", "recruit=on,true"], "the same value of recruit (true) twice"),
    (["robot.motor.gear=20"], "robot.motor.gear: unknown key; did you mean robot.motor.gear_ratio?"),
    (["+foo=1"], "foo: unknown key"),
    (["prey_mass=heavy"], "prey_mass=heavy: must be a number"),
    (["n_robots=2.5"], "n_robots=2.5: must be a whole number"),
    (["recruit=maybe"], "recruit=maybe: must be true/false"),
    (["recruit=2"], "recruit=2: must be true/false"),
    (["record=all"], "record=all: must be one of prey, robots"),
    (["strategy=ants"], "strategy=ants: no such option; available: "),
    (["arena.start_x_m=3"], "arena.start_x_m=3: must be a list"),
    (["arena=big"], "arena=big: no such option; available: thesis"),
    (["prey_mass=-1"], "prey_mass=-1.0: must be > 0"),
    (["controller.walk.speed=1.5"], "controller.walk.speed=1.5: must be in [0, 1]"),
    (["controller.prepare.alpha_behind_deg=270"], "controller.prepare.alpha_behind_deg=270.0"),
    (["controller.prepare.alpha_from=gps"], "controller.prepare.alpha_from=gps: must be one of robot, prey"),
    (["controller.walk.turn_rate_hz=500"], "controller.walk.turn_rate_hz=500.0"),
    (["prey_mass=range(1,1)"], "prey_mass=range(1,1): the sweep of prey_mass is empty"),
    (["seed=1,2"], "seed=1,2: seed is a setting of the whole run"),
    (["trials=0"], "trials=0: must be a whole number >= 1"),
    (["seed=-1"], "seed=-1: must be a whole number"),
    (["prey_mass=interval(1,5)"], "prey_mass=interval(1,5): interval sweeps need a sweeper"),
    (["hydra.run.dir=x"], "hydra.run.dir=x: Hydra settings apply only with -m"),
    (["~prey_mass"], "prey_mass"),
    # a config group given a number, bool or null: Hydra's ValueError, with no override named
    (["strategy=5"], "strategy=5: no such option; available: decide_recruit, "),
    (["robot=5"], "robot=5: no such option; available: thesis"),
    (["strategy=true"], "strategy=true: no such option"),
    (["strategy=null"], "strategy=null: no such option"),
    (["strategy=[thesis,5]"], "strategy=5: no such option"),
    (["scenario=1,2"], "scenario=1: no such option; available: large, "),
    (["scenario=thesis,5"], "scenario=5: no such option"),
    (["strategy=range(1,3)"], "strategy=1: no such option"),
    # Python's ValueError (ints) or Hydra's "Invalid range values" (floats)
    (["n_robots=range(3,8,0)"], "n_robots=range(3,8,0): the step of range() must not be 0"),
    (["prey_mass=range(1.5,3,0)"], "prey_mass=range(1.5,3,0): the step of range() must not be 0"),
    # non-ASCII, which Hydra's lexer takes only quoted: it was "cannot parse this override"
    (
        ["out=/tmp/fb/ünï"],
        "out=/tmp/fb/ünï: a value with non-ASCII characters (ü) must be quoted: \"out='/tmp/fb/ünï'\"",
    ),
    (
        ["strategy=thésis,thesis"],
        "strategy=thésis,thesis: a value with non-ASCII characters (é) must be quoted, as in strategy='...'",
    ),
    (["prëy_mass=3"], "prëy_mass: unknown key; did you mean prey_mass?"),
    (["sim.mäx_steps=5"], "sim.mäx_steps: unknown key; did you mean sim.max_steps?"),
    (["out=/tmp/ü,,"], "out=/tmp/ü,,: ends in a comma"),  # a fault of its own besides
]


@pytest.mark.parametrize("overrides,fragment", BAD)
def test_mistakes_are_one_line_config_errors_naming_the_key(overrides, fragment):
    with pytest.raises(C.ConfigError) as e:
        C.expand(overrides)
    msg = str(e.value)
    assert fragment in msg and "\n" not in msg


def test_a_group_given_a_number_names_only_that_override():
    """The message begins with the override itself, not every override of the command."""
    for bad, head in (("strategy=5", "strategy=5: "), ("n_robots=range(3,8,0)", "n_robots=range(3,8,0): ")):
        with pytest.raises(C.ConfigError) as e:
            C.expand(["prey_mass=3,4.5", bad, "sim.max_steps=50"])
        assert str(e.value).startswith(head) and "max_steps" not in str(e.value), e.value


def test_a_group_given_an_option_by_name_or_a_list_of_names_still_composes():
    plan = C.expand(["scenario=thesis,large", "strategy=[thesis]", "robot=thesis"])
    assert len(plan.points) == 2


@pytest.mark.parametrize("value", ["/tmp/fb/ünï", "/tmp/ü\\", "a\\b/ü", "/tmp/$HOME/ü", "/tmp/ü\\\\x", "€"])
def test_the_quoting_a_non_ascii_value_is_told_gives_that_value(value):
    """The quoted form the message shows, read by a shell (bash) and then Hydra, is the
    value as typed: backslashes doubled only before the closing quote, $ and \\ escaped for
    the shell's double quotes."""
    import subprocess

    with pytest.raises(C.ConfigError) as e:
        C.expand([f"out={value}"])
    typed = str(e.value).rpartition(" must be quoted: ")[2]
    override = subprocess.run(["bash", "-c", f"printf %s {typed}"], capture_output=True, text=True).stdout
    assert C.expand([override]).points[0].config["out"] == value, typed


def test_a_mistake_in_one_grid_point_stops_the_plan():
    with pytest.raises(C.ConfigError, match="prey_mass=-3.0"):
        C.expand(["prey_mass=3,-3"])


def test_multirun_check_allows_what_hydra_handles():
    plan = C.expand(["seed=1,2", "prey_mass=interval(1,5)", "hydra/launcher=basic"], multirun=True)
    assert [p.config["seed"] for p in plan.points] == [1, 2]


def test_keys_help_lists_every_key_with_its_type():
    keys = dict(C.keys_help())
    assert set(keys) == schema_paths()
    assert keys["recruit"].startswith("true/false") and keys["record"] == "one of prey, robots"


@pytest.mark.parametrize(
    "overrides,thesis",
    [
        (["prey_mass=4.5", "recruit=off", "trials=3", "seed=7", "record=robots", "sim.max_steps=300"], True),
        (["strategy=thesis", "scenario=thesis", "n_robots=5", "robot.motor.gear_ratio=20"], True),
        (["record_every_s=0.5", "sim.grid_min_robots=3", "out=/tmp/x", "quiet=true"], True),
        (["strategy=random_walk"], False),
        (["scenario=obstacles"], False),
        (["robot.motor.gear_ratio=40"], False),
        (["arena.width_m=20"], False),
        (["prey.radius_m=0.8"], False),
        (["arena.start_x_m=[2.0,7.0]"], False),
        (["controller.walk.turn_rate_hz=0.1"], False),
        (["sim.time_limit_s_per_kg=50"], False),
    ],
)
def test_the_thesis_set_up_is_the_default_config_but_for_mass_recruit_and_run_settings(overrides, thesis):
    """What the summary's thesis reference asks of a point (analysis.thesis_setup), from the
    config the run composed and records (manifest.differs_from_default)."""
    from swarmvec import analysis, manifest

    plan = C.expand(overrides)
    keys = manifest.differs_from_default(plan.points[0].config, plan.default)
    assert analysis.thesis_setup({"differs_from_default": keys}) is thesis
    assert not {"trials", "seed", "record", "out", "quiet"} & set(keys)


@pytest.mark.parametrize("value", ["a\\b", "it's", "end\\", "a\\\\'b", "/tmp/x y", "ü", "${x}", "a,b"])
def test_a_quoted_value_reads_back_as_itself(value):
    """config.quote (the sweep's -m paths and grid keys, the non-ASCII hint): Hydra reads the
    quoted text back as the value. The sweep's quoting doubled every backslash, so a path
    with one (a\\b) was read back with two."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    from swarmvec import sweep

    parser = OverridesParser.create()
    for text in (C.quote(value), sweep._quoted(value, always=True)):
        assert parser.parse_overrides([f"k={text}"])[0].value() == value, text
