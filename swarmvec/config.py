"""Config composition: conf/ (shipped inside the package as swarmvec/conf when
installed) composed with Hydra's compose API against the typed schema (schema.py).

This is the one place that builds configs:
  compose_one(overrides)  one config, as a plain dict;
  expand(overrides)       a grid: Hydra's override grammar (`a=1,2`, `range()`,
                          `choice()`, `glob()` for config groups), one composed
                          config per grid point, in the order Hydra's basic sweeper
                          would run them.
Every user mistake surfaces as a one-line ConfigError naming the key.

A grid is composed the way Hydra's own compose() works, in two steps, with the first step
shared: Hydra builds the config from the defaults list (conf/ and the config-group
choices), then applies the value overrides (`key=value`, `+key`, `~key`) to it in order.
`expand` composes that first config once per distinct set of group choices (usually once
for the whole grid) and applies each point's value overrides to a copy with Hydra's own
override code (ConfigLoaderImpl._apply_overrides_to_config), so a point costs a copy and
its overrides instead of a full composition (~100 ms). The copy is the base, pickled once
and unpickled per point (4 ms; copy.deepcopy walks OmegaConf's nodes in Python, 19 ms of a
30 ms point): bytes this process wrote from its own object a moment before, never a file or
anything from outside. A point whose fast path raises is composed the full way, so its error
is the one Hydra's compose gives.

Hydra's compose API keeps its state in a process-wide singleton (GlobalHydra): every use
here goes through `_hydra()`, which serialises it across threads and sets aside (then
restores) a GlobalHydra the calling application initialised for itself.
"""

from __future__ import annotations

import difflib
import functools
import itertools
import math
import pickle
import re
import threading
import typing
from contextlib import contextmanager
from dataclasses import dataclass, field, fields, is_dataclass
from enum import Enum
from pathlib import Path

from hydra import compose, initialize_config_dir
from hydra import version as hydra_version
from hydra._internal.config_loader_impl import ConfigLoaderImpl
from hydra.core.global_hydra import GlobalHydra
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.core.override_parser.types import ValueType
from hydra.core.singleton import Singleton
from hydra.errors import HydraException, MissingConfigException, OverrideParseException
from hydra.types import RunMode
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import (
    ConfigAttributeError,
    ConfigKeyError,
    MissingMandatoryValue,
    OmegaConfBaseException,
    ValidationError,
)

from . import params as P
from . import schema, strategies
from .errors import ConfigError, number
from .interrupts import held
from .schema import RUN_KEYS

schema.register()

# config keys a strategy's state may name as its timeout: every number in seconds
TIMEOUT_KEYS = frozenset(f.config for f in P.FIELDS if f.unit == "s" and f.config)
GRAMMAR_URL = "https://hydra.cc/docs/advanced/override_grammar/basic/"
# Hydra's list of extra config directories (a user's own scenarios, docs/scenarios.md);
# `--config-dir DIR` on the command line is turned into it (sweep.py)
SEARCHPATH = "hydra.searchpath"
# always grid columns, in this order, whether swept or not (docs/outputs.md)
ALWAYS_COLUMNS = ("prey_mass", "recruit", "n_robots")


def conf_dir() -> Path:
    here = Path(__file__).resolve().parent
    for cand in (here / "conf", here.parent / "conf"):
        if (cand / "config.yaml").is_file():
            return cand
    raise FileNotFoundError("swarmvec: conf/config.yaml not found beside the package")


@dataclass
class Point:
    """One grid point: its own overrides, the swept values and the composed config."""

    index: int
    overrides: list[str]
    grid: dict[str, object]
    config: dict


@dataclass
class Plan:
    points: list[Point]
    grid_keys: list[str]  # swept keys, in the user's order
    run: dict  # trials, seed, out, quiet, record
    given: set[str] = field(default_factory=set)  # run keys set in the overrides
    overrides: list[str] = field(default_factory=list)  # as the user gave them
    config_dirs: list[str] = field(default_factory=list)  # the users' own, composed with
    # the config of no overrides (the thesis set-up), composed by this code: what each point's
    # config is compared with (manifest.differs_from_default); None: not known
    default: dict | None = None

    @property
    def columns(self) -> list[str]:
        """Grid columns of the result tables: the always-present ones, then the swept keys."""
        return list(ALWAYS_COLUMNS) + [k for k in self.grid_keys if k not in ALWAYS_COLUMNS]


_config_dirs: list[Path] = []  # users' own config directories, searched before conf/


@contextmanager
def config_dirs(dirs):
    """Compose with the users' config directories `dirs` on Hydra's search path (before
    the package's conf/): their own options of any config group, e.g. DIR/strategy/mine.yaml
    for strategy=mine (Hydra's --config-dir). Raises ConfigError for a missing directory."""
    given, dirs = list(dirs), [Path(d).expanduser().resolve() for d in dirs]
    for text, d in zip(given, dirs, strict=True):
        if not d.is_dir():
            what = "a file, not a directory" if d.exists() else "no such directory"
            if not d.exists() and "=" in str(text):  # --config-dir trials=1: its DIR left out
                what += "; it reads as a KEY=VALUE setting: give the directory after --config-dir"
            raise ConfigError(f"--config-dir {d}: {what}")
    with _HYDRA_LOCK:
        saved = list(_config_dirs)
        _config_dirs[:] = dirs + saved
        try:
            yield
        finally:
            _config_dirs[:] = saved


def _searchpath() -> list[str]:
    if not _config_dirs:
        return []
    return ["hydra.searchpath=[" + ",".join(f"'file://{d}'" for d in _config_dirs) + "]"]


_HYDRA_LOCK = threading.RLock()
_inside = threading.local()


@contextmanager
def _hydra():
    """Hydra's compose API initialised on conf/, for this thread alone (see the module
    docstring). Re-entrant."""
    with _HYDRA_LOCK:
        if getattr(_inside, "depth", 0):
            _inside.depth += 1
            try:
                yield
            finally:
                _inside.depth -= 1
            return
        theirs = Singleton._instances.pop(GlobalHydra, None)
        base = hydra_version.VersionBase.instance().version_base
        _inside.depth = 1
        init = None
        try:
            # Hydra's set-up (on a process's first composition it scans and imports its
            # plugins) and its tear-down, each whole or not at all (interrupts.py)
            with held():
                init = initialize_config_dir(config_dir=str(conf_dir()), version_base=None)
                init.__enter__()
            yield
        finally:
            if init is not None:  # set up, even if a held signal came at its end
                with held():
                    init.__exit__(None, None, None)
            _inside.depth = 0
            Singleton._instances.pop(GlobalHydra, None)
            if theirs is not None:
                Singleton._instances[GlobalHydra] = theirs
            hydra_version.VersionBase.instance().version_base = base


def load_strategy(name: str, recruit: bool = True, dirs=()) -> strategies.Strategy:
    """The strategy file NAME.yaml from the `strategy` folder of each of `dirs`, then of
    conf/, checked and compiled for `recruit` (for tests and scripts; a run composes it)."""
    for d in [*map(Path, dirs), conf_dir()]:
        path = d / "strategy" / f"{name}.yaml"
        if path.is_file():
            with held():
                spec = OmegaConf.to_container(OmegaConf.load(path))
            try:
                strategies.check(spec, TIMEOUT_KEYS)
            except strategies.StrategyError as e:
                raise ConfigError(f"{path}: {e}") from None
            return strategies.compile_strategy(spec, recruit)
    raise ConfigError(f"strategy={name}: no such file strategy/{name}.yaml")


def compose_one(overrides: list[str] | None = None) -> dict:
    """One composed, schema-checked config as a plain dict (raises ConfigError)."""
    with _hydra():
        return _compose(list(overrides or []))


def expand(overrides: list[str] | None = None, multirun: bool = False, progress=None) -> Plan:
    """The grid of `overrides`: every grid point's overrides and composed config.

    A comma list, `range()`, `choice()` or `glob()` sweeps its key; single values apply to
    every point. The run settings (trials, seed, out, quiet, record) cannot be swept: one
    batch is one run. Raises ConfigError naming the key for any mistake, before anything runs.
    multirun=True checks a grid for Hydra's -m instead: each point is a run of its own, so
    run settings may be swept, and a continuous sweep (interval()) is left to the sweeper.
    """
    overrides = list(overrides or [])
    with _hydra():
        loader = GlobalHydra.instance().hydra.config_loader
        parser = OverridesParser.create(config_loader=loader)
        axes, grid_keys = _axes(parser, overrides, multirun)
        n = math.prod(len(v) for v in axes.values())
        composer = _GridComposer(loader, parser)
        points = []
        for i, combo in enumerate(itertools.product(*axes.values())):
            cfg = composer(list(combo))
            grid = {k: _grid_value(cfg, k, combo) for k in grid_keys}
            points.append(Point(i, list(combo), grid, cfg))
            if progress is not None:
                progress(i + 1, n)
        default = composer([])  # a copy of a base the grid composed already, unless it set groups
    _refuse_twice(points, grid_keys)
    run = {k: points[0].config[k] for k in RUN_KEYS}
    given = {_parse_key(t) for t in overrides} & set(RUN_KEYS)
    for p in points:
        check_run({k: p.config[k] for k in RUN_KEYS})
    return Plan(points, grid_keys, run, given, overrides, [str(d) for d in _config_dirs], default)


def _axes(parser, overrides: list[str], multirun: bool) -> tuple[dict[str, list[str]], list[str]]:
    """The grid's axes (key -> ["key=value", ...], in the order of Hydra's BasicSweeper)
    and the swept keys in the user's order."""
    axes: dict[str, list[str]] = {}
    grid_keys: list[str] = []
    for text in overrides:
        ov = _parse(parser, text)
        key = ov.get_key_element()
        name = ov.key_or_group
        if name == SEARCHPATH:  # user config directories: every point composes with them
            if ov.is_sweep_override():
                raise ConfigError(f"{text}: {SEARCHPATH} takes one list of directories")
            axes[key] = [text]
            continue
        if ov.is_hydra_override() or name.startswith("hydra/"):
            if multirun:  # Hydra's own settings (launcher, sweep dir): Hydra checks them
                continue
            raise ConfigError(f"{text}: Hydra settings apply only with -m/--multirun")
        if multirun and ov.is_sweep_override() and not ov.is_discrete_sweep():
            continue
        if ov.is_sweep_override():
            if name in RUN_KEYS and not multirun:
                raise ConfigError(
                    f"{text}: {name} is a setting of the whole run and takes one "
                    f"value (sweepable are the simulation's keys)"
                )
            if not ov.is_discrete_sweep():
                kind = ov.value_type.name.lower().replace("_sweep", "")
                raise ConfigError(
                    f"{text}: {kind} sweeps need a sweeper plugin with -m; here use a list a,b,c or range()"
                )
            # range(3,8,0): else Python's words (ints) or Hydra's "Invalid range values" (floats)
            if getattr(ov.value(), "step", None) == 0:
                raise ConfigError(
                    f"{text}: the step of range() must not be 0; the form is range(START,STOP,STEP)"
                )
            try:
                values = list(ov.sweep_string_iterator())
            except (HydraException, OmegaConfBaseException, ValueError) as e:
                raise ConfigError(f"{text}: {_first_line(e)}") from None
            if (
                not values
                and ov.value_type == ValueType.GLOB_CHOICE_SWEEP
                and not GlobalHydra.instance().hydra.config_loader.repository.group_exists(name)
            ):  # of a plain key: Hydra globs no options there, and says nothing
                raise ConfigError(
                    f"{text}: glob() sweeps the options of a config group (strategy, scenario, ...); "
                    f"{name} is a key: give its values, {name}=a,b or range()"
                )
            if not values:
                raise ConfigError(f"{text}: the sweep of {name} is empty; give at least one value")
            twice = next((v for i, v in enumerate(values) if v in values[:i]), None)
            if twice is not None:  # two points with the same config and the same trial seeds
                raise ConfigError(f"{text}: {name} lists {twice} twice; give each value once")
            axes[key] = [f"{key}={v}" for v in values]
            if name not in grid_keys:
                grid_keys.append(name)
        else:
            axes[key] = [f"{key}={ov.get_value_element_as_str()}"]
            if name in grid_keys:  # a later single value replaces an earlier sweep
                grid_keys.remove(name)
                for k in axes:  # spelled otherwise (++key=3,4 key=5): its sweep is one point now
                    if k != key and _parse_key(f"{k}=") == name:
                        axes[k] = axes[k][:1]
        if not ov.is_delete():  # a single value as typed; a sweep's, each point's
            _check_group_values(parser, name, axes[key] if ov.is_sweep_override() else [text])
    return axes, grid_keys


def _check_group_values(parser, name: str, items: list[str]) -> None:
    """ConfigError unless every value of the config group `name` in `items` (key=value, one
    per grid point) is an option's name: Hydra refuses a number, bool or null there with a
    ValueError that names no override (strategy=5, scenario=1,2)."""
    loader = GlobalHydra.instance().hydra.config_loader
    if not loader.repository.group_exists(name):
        return
    for item in items:
        v = parser.parse_overrides([item])[0].value()
        if isinstance(v, dict):  # keys set inside the group's config: checked as keys
            continue
        bad = [x for x in (v if isinstance(v, list) else [v]) if not isinstance(x, str)]
        if bad:
            shown = item.partition("=")[2] if not isinstance(v, list) else _typed(bad[0])
            opts = ", ".join(loader.get_group_options(name))
            raise ConfigError(f"{name}={shown}: no such option; available: {opts}")


def _typed(v) -> str:
    """A parsed override value as it is typed (True: true, None: null)."""
    return "null" if v is None else str(v).lower() if isinstance(v, bool) else str(v)


class _GridComposer:
    """Hydra's compose() for the many override lists of a grid, sharing the defaults-list
    step (see the module docstring). Call inside `_hydra()`."""

    def __init__(self, loader, parser):
        self.repo = loader.repository
        self.parser = parser
        self.bases: dict[tuple[str, ...], bytes] = {}  # group choices -> the base, pickled
        self.parsed: dict[str, object] = {}

    def _override(self, text: str):
        ov = self.parsed.get(text)
        if ov is None:
            ov = self.parsed[text] = self.parser.parse_overrides([text])[0]
        return ov

    def _is_group(self, ov) -> bool:
        # as hydra._internal.defaults_list.Overrides decides what the defaults list takes;
        # the search path too belongs to the defaults-list step (it says where groups are)
        if ov.key_or_group == SEARCHPATH:
            return True
        return self.repo.group_exists(ov.key_or_group) and not isinstance(ov.value(), dict)

    def __call__(self, combo: list[str]) -> dict:
        # a Ctrl-C half-way through would turn into an OmegaConf error that the fallback
        # below swallows: it waits for the point's end (interrupts.py)
        with held():
            try:
                ovs = [self._override(t) for t in combo]
                groups = tuple(o.input_line for o in ovs if self._is_group(o))
                base = self.bases.get(groups)
                if base is None:  # its copy's source: see the module docstring
                    base = self.bases[groups] = pickle.dumps(
                        compose(config_name="config", overrides=list(groups) + _searchpath()),
                        protocol=pickle.HIGHEST_PROTOCOL,
                    )
                cfg = pickle.loads(base)
                ConfigLoaderImpl._apply_overrides_to_config([o for o in ovs if not self._is_group(o)], cfg)
                return _checked(cfg, combo)
            except Exception:
                # any error: the full composition of this point, whose error is Hydra's own
                return _compose(combo)


SWEEPER_PARAMS = "hydra.sweeper.params."


def multirun_grid_keys(overrides: list[str], params: list[str] = ()) -> list[str]:
    """The grid keys of a -m sweep's jobs: the simulation keys that vary (a,b, range(),
    choice(), glob(), a sweeper's interval()) in the order each job gets them - `params`, the
    sweeper's params as it hands them to every job ("KEY=VALUES", sweeper_params), then the
    overrides - as a plain sweep's grid keys are its swept keys. A key given one value is part
    of every job's shared config (the config_id swarmvec.merge compares), not a grid column,
    whether given on the command line or as a param; run settings and Hydra's own keys never
    are."""
    with _hydra():
        loader = GlobalHydra.instance().hydra.config_loader
        return _swept_keys(OverridesParser.create(config_loader=loader), [*params, *overrides])


def _swept_keys(parser, overrides: list[str]) -> list[str]:
    """multirun_grid_keys with an override parser."""
    keys: list[str] = []
    for text in overrides:
        ov = _parse(parser, text)
        name = ov.key_or_group
        # hydra.sweeper.params.KEY=... too: its values reach the jobs as params (sweeper_params)
        if name == SEARCHPATH or ov.is_hydra_override() or name.startswith("hydra/") or name in RUN_KEYS:
            continue
        swept = ov.is_sweep_override()
        if swept and name not in keys:
            keys.append(name)
        elif not swept and name in keys:  # a later single value replaces an earlier sweep
            keys.remove(name)
    return keys


def sweeper_params(overrides: list[str]) -> list[tuple[str, str]]:
    """The params the -m sweep's sweeper will hand its jobs, in its order: its config's
    (hydra/sweeper=NAME, e.g. a user's DIR/hydra/sweeper/NAME.yaml) with the command line's
    hydra.sweeper.params overrides applied, each as (where it came from: the override, or the
    param and its file; "KEY=VALUES", as the basic sweeper writes it; the caller checks that
    as a sweep of KEY). Each form Hydra cannot take is a one-line ConfigError here, before
    Hydra starts: otherwise a traceback (the basic sweeper's params are null: OmegaConf cannot
    set a key in them), a multi-line Hydra error (an unquoted sweep, a param not there), or a
    bad value found only after Hydra wrote its records into out."""
    if not any(_parse_key(t).startswith(("hydra.sweeper", "hydra/sweeper")) for t in overrides):
        return []  # Hydra's basic sweeper (conf/ chooses no other), whose params are null
    with _hydra():
        loader = GlobalHydra.instance().hydra.config_loader
        parser = OverridesParser.create(config_loader=loader)
        parsed = [(t, _parse(parser, t)) for t in overrides]
        # the sweeper's own config: Hydra's choices (hydra/sweeper=...) and config directories
        where = [t for t, o in parsed if o.key_or_group.startswith("hydra/") or o.key_or_group == SEARCHPATH]
        try:
            with held():
                cfg = loader.load_configuration("config", where + _searchpath(), RunMode.MULTIRUN)
        except Exception as e:  # noqa: BLE001  (Hydra's errors are of many types)
            raise ConfigError(f"{' '.join(where) or 'hydra/sweeper=basic'}: {_first_line(e)}") from None
        name = cfg.hydra.runtime.choices.get("hydra/sweeper") or "basic"
        sweeper = f"the {name} sweeper"
        touched: dict[str, str] = {}  # param -> the command line's override that set it last
        for text, ov in parsed:
            if not _is_sweeper_param(text):
                continue
            key = ov.key_or_group[len(SWEEPER_PARAMS) :]
            bad = _sweeper_param_error(text, ov, key, cfg.hydra.sweeper.get("params"), sweeper)
            if bad:
                raise ConfigError(f"{text}: {bad}")
            try:
                with held():
                    ConfigLoaderImpl._apply_overrides_to_config([ov], cfg)
            except Exception as e:  # noqa: BLE001  (what Hydra would say, in one line)
                raise ConfigError(f"{text}: {' '.join(str(e).split())[:300]}") from None
            if ov.is_delete():
                touched.pop(key, None)
                continue
            v = cfg.hydra.sweeper.params.get(key)
            if v is None or not str(v).strip():
                raise ConfigError(f"{text}: no values; give them quoted: {text.partition('=')[0]}='A,B'")
            touched[key] = text
        params = cfg.hydra.sweeper.get("params") or {}
        source = f"in {_sweeper_file(cfg, name)}, {sweeper}'s config"
        out = []
        for key in params:
            text = touched.get(str(key))
            try:  # an interpolation resolves here as in the sweeper
                v = params[key]
            except Exception as e:  # noqa: BLE001
                raise ConfigError(f"{SWEEPER_PARAMS}{key} ({source}): {_first_line(e)}") from None
            if text is None:  # the file's: named by its param, its value and the file
                shown = "null" if v is None else str(v) if str(v).strip() else repr(str(v))
                text = f"{SWEEPER_PARAMS}{key}: {shown} ({source})"
                if v is None or not str(v).strip():
                    raise ConfigError(f"{text}: no values; give them quoted, e.g. {key}: 'A,B'")
                if isinstance(v, DictConfig):  # the sweeper would write its repr: no override
                    raise ConfigError(
                        f"{text}: a group of keys; give each its own param by its path, "
                        f"e.g. {key}.{next(iter(v), 'KEY')}: 'A,B'"
                    )
            out.append((text, f"{key}={v}"))  # as the basic sweeper writes its params
    return out


def _sweeper_file(cfg, name: str) -> str:
    """The file hydra/sweeper=NAME was read from: the first file source of the search path
    that has it (a plugin's config is in no file: the choice, then)."""
    for src in cfg.hydra.runtime.config_sources:
        path = Path(src.path) / "hydra" / "sweeper" / f"{name}.yaml"
        if src.schema == "file" and path.is_file():
            return str(path)
    return f"hydra/sweeper={name}"


def _is_sweeper_param(text: str) -> bool:
    k = _parse_key(text)
    return k == SWEEPER_PARAMS[:-1] or k.startswith(SWEEPER_PARAMS)


def _sweeper_param_error(text: str, ov, key: str, params, sweeper: str) -> str | None:
    """What is wrong with the sweeper param override `ov` (of `key`) given the sweeper's
    params (None: it has none), or None."""
    head, _, value = text.partition("=")
    if params is None:
        return (
            f"{sweeper} has no params to set (hydra.sweeper.params is null; a sweeper config of "
            f"its own has them: hydra/sweeper=NAME); sweep the key itself: {key or 'KEY'}=A,B"
        )
    have = ", ".join(params) or "none"
    if not key:
        return "name the param: hydra.sweeper.params.KEY='A,B' (KEY a config key)"
    if "." in key:  # Hydra nests it (params.sim: {max_steps: ...}), which no sweeper sweeps
        return (
            f"{key} is a nested key, which Hydra sets as a group of params, not one; sweep it "
            f"on the command line ({key}=A,B) or in the sweeper's config file"
        )
    if ov.is_sweep_override():  # Hydra: "Sweeping over Hydra's configuration is not supported"
        return f"a param's values are one string: quote them, {head}='{value}'"
    if ov.is_delete():
        return None if key in params else f"{sweeper} has no param {key} (its params: {have})"
    if not ov.is_add() and key not in params:
        return f"{key} is not a param of {sweeper} (its params: {have}); add it: +{text}"
    if ov.is_add() and not ov.is_force_add() and key in params:
        return f"{key} is a param of {sweeper} already: set it without +"
    return None


def plan_of_job(
    cfg, overrides: list[str], swept: list[str] | None = None, config_dirs: list[str] = ()
) -> Plan:
    """The one-point Plan of a Hydra job (-m), from the config Hydra composed for it and
    the job's overrides. Its grid columns are the overridden simulation keys the sweep
    varies, `swept` (multirun_grid_keys of the sweep's overrides); the keys it gives one
    value are the job's config, like any default. swept=None: every overridden simulation
    key (a job whose sweep is unknown). `config_dirs`: the users' config directories Hydra
    composed it with (for its re-run command)."""
    d = _checked(cfg, overrides)
    keys = []
    for item in overrides:
        k = _parse_key(item)
        if k not in RUN_KEYS and not k.startswith("hydra") and k not in keys:
            keys.append(k)
    if swept is not None:  # in the sweep's order, as a plain sweep's
        keys = [k for k in dict.fromkeys(swept) if k in keys]
    point = Point(0, list(overrides), {k: _grid_value(d, k, overrides) for k in keys}, d)
    run = {k: d[k] for k in RUN_KEYS}
    check_run(run)
    given = {_parse_key(t) for t in overrides} & set(RUN_KEYS)
    return Plan(
        [point], keys, run, given, list(overrides), [str(c) for c in config_dirs], default=_job_default()
    )


_JOB_DEFAULT: list[dict] = []


def _job_default() -> dict | None:
    """The config of no overrides in a Hydra job, composed once by the job's own Hydra (the
    app's, on conf/): initialising the compose API there would reset the logging of the jobs
    after it (sweeper_grid_keys). None outside a Hydra app."""
    if not _JOB_DEFAULT:
        if not GlobalHydra.instance().is_initialized():
            return None
        with held():
            cfg = compose(config_name="config", overrides=[])
        _JOB_DEFAULT.append(_checked(cfg, []))
    return _JOB_DEFAULT[0]


def check_run(run: dict) -> None:
    """Ranges of the run settings (their types are the schema's)."""
    t, s = run["trials"], run["seed"]
    if isinstance(t, bool) or not isinstance(t, int) or t < 1:
        raise ConfigError(f"trials={t!r}: must be a whole number >= 1")
    # < 2**63: the master seed is an int64 column of merged results (swarmvec.merge), as
    # swarmvec.optimize's seed
    if isinstance(s, bool) or not isinstance(s, int) or not 0 <= s < 2**63:
        raise ConfigError(f"seed={s!r}: must be a whole number in [0, 2**63)")
    if run["record"] not in ("prey", "robots"):
        raise ConfigError(f"record={run['record']!r}: must be one of prey, robots")
    if not isinstance(run["quiet"], bool):
        raise ConfigError(f"quiet={run['quiet']!r}: must be true or false")
    if run["out"] is not None and not isinstance(run["out"], (str, Path)):
        raise ConfigError(f"out={run['out']!r}: must be a directory path")
    if isinstance(run["out"], str) and not run["out"].strip():
        # not the current directory: the run's files would land among whatever is there
        raise ConfigError("out=: empty; give a directory, or leave out unset for a new one under results/")
    check_placement(run)


CLUSTER_KINDS = ("local", "slurm", "pbs")


def _host_port(text: str) -> bool:
    """Whether `text` is HOST:PORT ([IPv6]:PORT), PORT in 1..65535, as Dask reads it."""
    if text.startswith("["):
        host, sep, tail = text[1:].partition("]")
        port = tail[1:] if sep and tail.startswith(":") else ""
    else:
        host, _, port = text.rpartition(":")
        host = "" if ":" in host else host  # IPv6 without brackets
    return bool(host) and port.isascii() and port.isdigit() and 1 <= int(port) <= 65535


def check_placement(run: dict) -> None:
    """cluster, workers and shard_trials (swarmvec.sharded): one-line ConfigErrors. `cluster`
    may also be a dask.distributed Client (from Python)."""
    c = run.get("cluster")
    if isinstance(c, str) and c.startswith("tcp://") and not _host_port(c[6:]):
        # Dask's own parse of it is a ValueError (or a 30 s connect to port 99999) after out is claimed
        raise ConfigError(f"cluster={c}: give tcp://HOST:PORT with PORT in 1..65535")
    if c is not None and isinstance(c, str):
        if (
            c not in CLUSTER_KINDS
            and not (c.startswith("tcp://") and len(c) > 6)
            and not c.startswith(("tls://", "ucx://"))
        ):
            raise ConfigError(
                f"cluster={c}: must be local, tcp://HOST:PORT (a running Dask "
                f"scheduler), slurm or pbs (dask-jobqueue), or null for one process"
            )
    elif c is not None and type(c).__name__ != "Client":
        raise ConfigError(
            f"cluster={c!r}: must be a string (local, tcp://HOST:PORT, slurm, pbs) "
            f"or a dask.distributed Client"
        )
    for key in ("workers", "shard_trials"):
        v = run.get(key)
        if v is None:
            continue
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            raise ConfigError(f"{key}={v!r}: must be a whole number >= 1 (or null)")
        if c is None:
            raise ConfigError(
                f"{key}={v}: applies only to a sharded run; give cluster=local (or "
                f"tcp://HOST:PORT, slurm, pbs) too"
            )
    if isinstance(c, str) and c.startswith(("tcp://", "tls://", "ucx://")) and run.get("workers") is not None:
        raise ConfigError(
            f"workers={run['workers']}: a running scheduler ({c}) has the workers "
            f"it has; workers= applies to cluster=local, slurm or pbs"
        )


def keys_help() -> list[tuple[str, str]]:
    """(key, type) of every config key, for --help."""
    out = []

    def walk(cls, prefix):
        hints = _hints(cls)
        for f in fields(cls):
            tp = hints[f.name]
            if is_dataclass(tp):
                walk(tp, prefix + f.name + ".")
            else:
                out.append((prefix + f.name, _type_words(tp)))

    walk(schema.Config, "")
    return out


# ---- internals --------------------------------------------------------------------------


@functools.lru_cache(maxsize=None)
def _hints(cls) -> dict:
    """typing.get_type_hints of a schema dataclass (cached: it re-evaluates annotations
    every call, ~40 us each, and the checks of every grid point ask for them)."""
    return typing.get_type_hints(cls)


def _compose(overrides: list[str]) -> dict:
    """Compose inside an initialized Hydra context; schema, types and ranges checked."""
    try:
        with held():
            cfg = compose(config_name="config", overrides=overrides + _searchpath())
    except MissingConfigException as e:
        raise ConfigError(_missing_option(e, overrides)) from None
    except OverrideParseException as e:
        raise ConfigError(f"{' '.join(overrides)}: {_first_line(e)}; see {GRAMMAR_URL}") from None
    except (HydraException, OmegaConfBaseException) as e:
        raise ConfigError(_explain(e, overrides)) from None
    except OverflowError:  # OmegaConf turning an integer of hundreds of digits into a float
        big = next((o for o in overrides if any(len(w) > 300 for w in o.replace(",", "=").split("="))), None)
        raise ConfigError(
            f"{(big or ' '.join(overrides))[:60]}...: a number too large for a float; give a physical value"
        ) from None
    return _checked(cfg, overrides)


def _checked(cfg, overrides: list[str]) -> dict:
    """A composed DictConfig as a plain dict, checked against the schema and params.validate."""
    try:
        with held():
            cfg = OmegaConf.to_container(cfg, resolve=True, enum_to_str=True, throw_on_missing=True)
    except OmegaConfBaseException as e:
        raise ConfigError(_explain(e, overrides)) from None
    _check_bools(overrides)
    extra = _extra_keys(cfg, schema.Config, "")
    if extra:
        raise ConfigError(_unknown_key(extra[0]))
    try:
        P.validate(cfg)
        strategies.check(cfg["strategy"], TIMEOUT_KEYS)
    except (P.ParamError, strategies.StrategyError) as e:
        raise ConfigError(str(e)) from None
    return cfg


def _parse(parser, text: str):
    try:
        return parser.parse_overrides([text])[0]
    except OverrideParseException as e:
        said = _non_ascii(parser, text)
        if said is None and "=" in text and text.rstrip().endswith(","):  # prey_mass=3, 4.5
            said = (
                f"{text}: ends in a comma; a list's values are one word, key=a,b with no spaces "
                f"(a space after the comma makes its next value a word of its own)"
            )
        raise ConfigError(
            said
            or f"{text}: cannot parse this override ({_first_line(e)}); the form is "
            f"key=value or key=a,b,c; see {GRAMMAR_URL}"
        ) from None


def quote(value: str) -> str:
    """`value` in single quotes, as Hydra's override grammar reads it back: it takes a
    backslash as itself but before a quote or the closing quote (there, escaped)."""
    return "'" + re.sub(r"(\\*)('|$)", lambda m: 2 * m[1] + ("\\'" if m[2] else ""), value) + "'"


def _non_ascii(parser, text: str) -> str | None:
    """What to say of `text`, which Hydra cannot parse, when its non-ASCII characters are
    the cause (Hydra's lexer takes them only quoted): an unknown key for them in the key, how
    to quote its value else; None when the override has another fault too."""
    if text.isascii():
        return None
    try:  # the same override in ASCII parses: the characters were its only fault
        parser.parse_overrides(["".join(c if c.isascii() else "x" for c in text)])
    except OverrideParseException:
        return None
    head, _, value = text.partition("=")
    if not head.isascii():  # no key is spelled so (schema.py); say which are
        return _unknown_key(_parse_key(text))
    odd = next(c for c in value if not c.isascii())
    if any(c in value for c in ",()[]{}"):  # a list or a function: quote each value in it
        return f"{text}: a value with non-ASCII characters ({odd}) must be quoted, as in {head}='...'"
    example = f"{head}={quote(value)}"
    # as typed in a shell: in double quotes, which keep the single ones for Hydra ($ and \
    # are the unquoted value's only characters a shell reads there)
    typed = '"' + re.sub(r'([$`"\\])', r"\\\1", example) + '"'
    return f"{text}: a value with non-ASCII characters ({odd}) must be quoted: {typed}"


def _parse_key(text: str) -> str:
    return text.split("=", 1)[0].lstrip("+~")


def _refuse_twice(points: list, grid_keys: list[str]) -> None:
    """ConfigError if two grid points have the same value of every grid key: a value spelled
    two ways (prey_mass=3,3.0, n_robots=5,05, recruit=on,true) is one value, and its points
    would run the same config under the same trial seeds (_axes refuses the same spelling)."""
    seen: dict = {}
    for p in points:
        key = tuple(repr(p.grid[k]) for k in grid_keys)
        q = seen.setdefault(key, p)
        if q is not p:
            a, b = next((x, y) for x, y in zip(q.overrides, p.overrides, strict=True) if x != y)
            name = _parse_key(a)  # a grid key: a later single value collapses its own sweep
            v = p.grid[name]
            shown = _typed(v) if isinstance(v, bool) or v is None else number(v)
            raise ConfigError(
                f"{a} and {b}: the same value of {name} ({shown}) twice, two "
                f"grid points of the same config and trial seeds; give each value once"
            )


def _grid_value(cfg: dict, key: str, combo) -> object:
    v = P.get(cfg, key)
    if isinstance(v, dict):  # a config-group choice: the option's name
        return _value_of(key, list(combo))
    # a list is kept as text so that the column stays one plain Arrow type
    return str(v) if isinstance(v, list) else v


def _first_line(e: BaseException) -> str:
    lines = [ln.strip() for ln in str(e).splitlines() if ln.strip()]
    return lines[0] if lines else type(e).__name__


def _schema_node(path: str):
    """The schema type at a dotted path, or (None, deepest dataclass, unknown part)."""
    cls = schema.Config
    parts = path.split(".")
    for i, part in enumerate(parts):
        hints = _hints(cls) if is_dataclass(cls) else {}
        if part not in hints:
            return None, cls, ".".join(parts[:i])
        cls = hints[part]
    return cls, None, None


def _type_words(tp) -> str:
    origin = typing.get_origin(tp)
    args = [a for a in typing.get_args(tp) if a is not type(None)]
    if origin is typing.Union and len(args) == 1:
        return _type_words(args[0]) + " or null"
    if origin in (list, typing.List):
        if args and args[0] is typing.Any:  # scenario rows (schema.Scenario)
            return "a list of rows of numbers like [[5.0, 8.0, 0.4]]"
        return "a list of numbers like [1.0, 7.0]"
    if isinstance(tp, type) and issubclass(tp, Enum):
        return "one of " + ", ".join(m.name for m in tp)
    if tp is bool:
        return "true/false (or on/off)"
    if tp is int:
        return "a whole number"
    if tp is float:
        return "a number"
    if tp is str:
        return "a string"
    if is_dataclass(tp):
        return "a group of keys (set one of them, e.g. " + f"{fields(tp)[0].name}=...)"
    return str(tp)


def _unknown_key(path: str) -> str:
    tp, parent, prefix = _schema_node(path)
    if parent is None:
        return f"{path}: unknown key"
    if not is_dataclass(parent):
        return f"{path}: unknown key ({prefix} is a single value, not a group of keys)"
    known = [f.name for f in fields(parent)]
    full = [(prefix + "." if prefix else "") + k for k in known]
    near = difflib.get_close_matches(path, full, n=1, cutoff=0.6)
    hint = f"did you mean {near[0]}? " if near else ""
    where = f"under {prefix}" if prefix else "at the top level"
    return f"{path}: unknown key; {hint}keys {where}: {', '.join(known)}"


def _value_of(path: str, overrides: list[str]) -> str | None:
    for item in reversed(overrides):
        k, _, v = item.partition("=")
        if k.lstrip("+~") == path:
            return v
    return None


def _explain(e: Exception, overrides: list[str]) -> str:
    cause = e.__cause__ if e.__cause__ is not None else e
    key = getattr(cause, "full_key", None)
    if isinstance(cause, (ConfigAttributeError, ConfigKeyError)) and key:
        return _unknown_key(key)
    if isinstance(cause, MissingMandatoryValue) and key:
        return f"{key}: missing; it must be set (it was deleted or has no value in conf/)"
    if isinstance(cause, ValidationError) and key:
        tp, _, _ = _schema_node(key)
        val = _value_of(key, overrides)
        shown = f"{key}={val}" if val is not None else key
        return f"{shown}: must be {_type_words(tp)}" if tp is not None else f"{shown}: {_first_line(cause)}"
    return f"{' '.join(overrides)}: {_first_line(cause)}"


def _missing_option(e: MissingConfigException, overrides: list[str]) -> str:
    group = None
    for line in str(e).splitlines():
        if line.startswith("Available options in '"):
            group = line.split("'")[1]
    if group is None:
        return _first_line(e)
    loader = GlobalHydra.instance().hydra.config_loader
    opts = loader.get_group_options(group)
    val = _value_of(group, overrides)
    return f"{group}={val}: no such option; available: {', '.join(opts)}"


_BOOL_WORDS = {"true", "false", "on", "off", "yes", "no", "1", "0"}


def _check_bools(overrides: list[str]) -> None:
    # OmegaConf turns any int into a bool (recruit=2 -> true); only accept what reads as one
    for item in overrides:
        k, _, v = item.partition("=")
        k = k.lstrip("+~")
        tp, _, _ = _schema_node(k) if k else (None, None, None)
        if tp is bool and v.strip().lower() not in _BOOL_WORDS:
            raise ConfigError(f"{k}={v}: must be {_type_words(bool)}")


def _extra_keys(d: dict, cls, prefix: str) -> list[str]:
    """Keys of the composed dict that the schema does not declare (e.g. from +key=value)."""
    hints = _hints(cls)
    out = []
    for k, v in d.items():
        path = prefix + str(k)
        if k not in hints:
            out.append(path)
        elif is_dataclass(hints[k]) and isinstance(v, dict):
            out.extend(_extra_keys(v, hints[k], path + "."))
    return out
