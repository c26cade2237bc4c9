"""A grid is composed once (per set of config-group choices) and each point's overrides are
applied to a copy: the configs and the one-line errors are exactly those of composing every
point on its own, and a big grid shows its progress."""

from __future__ import annotations

import pytest

from swarmvec import api, config
from swarmvec import sweep as sweep_cli
from swarmvec.config import ConfigError

GRIDS = [
    ["prey_mass=3,4.5", "recruit=on,off"],
    ["n_robots=range(3,8)", "robot.motor.gear_ratio=20,25"],
    ["arena=glob(*)", "prey_mass=3,4"],
    ["controller=thesis", "strategy=thesis,random_walk", "recruit=true"],
    ["prey_mass=${sim.dt_s},2", "sim.dt_s=0.01,0.02"],
    ["prey.x_m=9.0", "prey.y_m=4.0", "sim.max_steps=1000,2000,3000"],
    ["arena.start_x_m=[1.0,6.0],[1.0,7.0]", "sensors.ir.noise_sigma=0,0.05"],
    ["~record_every_s", "+record_every_s=0.2,0.5"],
    ["++prey_mass=3,4", "prey_mass=5"],  # a later single value replaces the sweep
    ["robot.motor.gear_ratio=20,25", "robot.motor.gear_ratio=30"],
    ["sim.time_limit_s_per_kg=${prey_mass}", "prey_mass=3,4.5"],
    ["prey_mass='3',4.5"],
]


def full(overrides):
    """The reference: every point composed on its own by Hydra's compose()."""
    with config._hydra():
        return [config._compose(p.overrides) for p in config.expand(overrides).points]


@pytest.mark.parametrize("grid", GRIDS, ids=[" ".join(g) for g in GRIDS])
def test_the_shared_composition_gives_every_point_the_config_of_its_own(grid):
    plan = config.expand(grid)
    assert [p.config for p in plan.points] == full(grid)


BAD = [
    ["prey_mass=3,heavy"],
    ["prey_mass=3,4", "recruit=maybe"],
    ["prey_mass=3,4", "nope=1"],
    ["prey_mass=3,4", "prey_mas=2"],
    ["n_robots=3,5", "sim.max_steps=-1"],
    ["prey_mass=3,4", "+prey_mass=2"],
    ["prey_mass=3,4", "~nothing"],
    ["prey_mass=3,4", "arena=nowhere"],
    ["arena=thesis,nowhere"],
    ["prey_mass=3,4", "robot.motor=5"],
    ["prey_mass=3,4", "arena.start_x_m=[1.0,a]"],
    ["sim.dt_s=0.01,0", "prey_mass=3"],
]


@pytest.mark.parametrize("grid", BAD, ids=[" ".join(g) for g in BAD])
def test_errors_are_the_ones_composing_each_point_alone_gives(grid):
    with pytest.raises(ConfigError) as fast:
        config.expand(grid)
    # the first point that fails, composed on its own, the old way
    with config._hydra():
        parser = config.OverridesParser.create(
            config_loader=config.GlobalHydra.instance().hydra.config_loader
        )
        axes, _ = config._axes(parser, grid, False)
        import itertools

        for combo in itertools.product(*axes.values()):
            try:
                config._compose(list(combo))
            except ConfigError as e:
                assert str(fast.value) == str(e)
                break
        else:
            pytest.fail(f"{grid}: no point fails alone, but the grid failed: {fast.value}")


def test_a_value_grid_is_composed_once(monkeypatch):
    calls = []
    real = config.compose

    def counting(*a, **kw):
        calls.append(kw.get("overrides"))
        return real(*a, **kw)

    monkeypatch.setattr(config, "compose", counting)
    plan = config.expand(["prey_mass=range(1,31)", "recruit=on,off"])
    assert len(plan.points) == 60 and len(calls) == 1
    calls.clear()
    config.expand(["arena=glob(*)", "prey_mass=range(1,11)"])
    # one base per group option (one here), and the config of no overrides, which each point
    # is compared with for the thesis's reference (manifest.differs_from_default)
    assert sorted(map(tuple, calls)) == [(), ("arena=thesis",)]


def test_progress_is_reported_point_by_point():
    seen = []
    api.plan_of(["prey_mass=range(1,6)"], progress=lambda i, n: seen.append((i, n)))
    assert seen == [(i, 5) for i in range(1, 6)]


def test_a_big_grid_says_it_is_composing(capsys, tmp_path):
    """Not a terminal: plain lines on stderr (a bar on a terminal); quiet=true: nothing."""
    args = ["prey_mass=range(1,121)", "sim.max_steps=1", "trials=1"]
    assert sweep_cli.main([*args, f"out={tmp_path / 'a'}"]) == 0
    err = capsys.readouterr().err
    assert "swarmvec: composing configs: 120/120 grid points" in err
    assert sweep_cli.main([*args, "quiet=true", f"out={tmp_path / 'b'}"]) == 0
    assert "composing" not in capsys.readouterr().err


def test_a_sweep_replaced_by_a_later_value_spelled_otherwise_is_one_point():
    """++prey_mass=3,4 prey_mass=5: the later value replaces the sweep, as prey_mass=3,4
    prey_mass=5 does. It made two points of the same config (prey_mass=5), which would have
    run the same trials twice under the same seeds."""
    plan = config.expand(["++prey_mass=3,4", "prey_mass=5"])
    assert [p.config["prey_mass"] for p in plan.points] == [5.0]
    assert [p.config["prey_mass"] for p in config.expand(["prey_mass=3,4", "prey_mass=5"]).points] == [5.0]
