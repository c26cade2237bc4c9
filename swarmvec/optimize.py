"""Search the config for the best controller, or calibrate the simulator to targets, with
CMA-ES (pycma, the `cma` package: `pip install 'swarmvec[opt]'`).

    python -m swarmvec.optimize prey_mass=4.5 recruit=on objective=time \\
        search='{controller.prepare.alpha_behind_deg:[20,60],
                 controller.recruitment.wait_timeout_s:[5,60]}' \\
        popsize=16 trials=20 generations=30 out=results/fastest

    import swarmvec
    res = swarmvec.optimize(["prey_mass=4.5", "recruit=on"], search={...}, objective="time")

The overrides are the sweep's (Hydra's grammar, the same config tree); a swept key
(`prey_mass=3,4.5`) makes the objective average over those grid points. The search space,
the objectives and the fit's targets are described in swarmvec.search and
swarmvec.objectives.

How a generation runs. pycma proposes `popsize` candidates; every candidate is set on a
copy of each grid point's config (composed once, with Hydra, at the start) and checked
with params.validate; all candidates x points x trials, plus the current distribution mean
(evaluated for the convergence record, not told to pycma), run as ONE engine batch. Common
random numbers: trial k has the same seed for every candidate and every point of a
generation (batch.make_batch derives it from the generation's master seed and k), so the
candidates are ranked on the same start poses and noise draws; each generation has a fresh
master seed. pycma sees only ranks, so paired evaluation is what makes a generation's
ranking precise.

Infeasible candidates. The corners of the box are checked before the run (swarmvec.search),
but a candidate strictly inside can still break a parameter rule that no corner does (a
rule not convex in the searched keys: with scenario=obstacles and prey.x_m:[6,12], the
prey's start disc overlaps a pillar for 6.06 < prey.x_m < 7.94). Such a candidate is not
run: it is drawn again from the same distribution (pycma's practice, as in its
ask_and_eval), until one the simulator accepts takes its place, so pycma is told a full
population of candidates that ran. Each rejected draw is a row of generations.parquet
(role infeasible, its rule), optimize.json counts them by rule, and a generation with any
prints one line. A distribution mean that breaks a rule is recorded the same way and not
run. A generation in which MAX_RESAMPLES (100) draws in a row all break a rule stops the
run with a one-line error naming the rule (exit code 2): narrow the bounds. The
generations before it stay as saved; the failing one writes nothing.

Seeds. All derive from the user's `seed` by rng.derive_trial_seed in separate streams:
generation g's master seed is derive(derive(seed, 0), g), the validation's is
derive(derive(seed, 1), 0), pycma's sampler is a NumPy PCG64 generator seeded with
derive(derive(seed, 2), 0) (never NumPy's global generator). Disjointness of the held-out
validation seeds from every trial seed used in the search is not left to the hash: the
validation's trial seeds are checked against the set of all search trial seeds, and the
next validation master seed of stream 1 is taken should one ever collide.

pycma's settings. The search runs in the keys' own units with pycma's box bounds
(`bounds`, handled by its default BoundTransform, so every candidate lies in the box) and
per-key scaling `CMA_stds = high - low`: the initial distribution has standard deviation
sigma0 (default 0.25) times each key's range around x0 = the config's current values, and
pycma keeps every standard deviation to at most a third of its key's range (`maxstd`), except
in a one-key search: pycma cannot apply that cap in 1-D (pycma issue 302), so there is none.
Integer keys keep integer coordinates (pycma's `integer_variables`: a minimal standard
deviation and integer centring) and are rounded when set; in a one-key integer search the
minimal standard deviation (0.2) is applied here, through sigma, as pycma cannot there.
pycma's termination criteria on flat or stagnating f-values are switched off (a noisy
objective trips them without meaning anything); its other criteria (e.g. a vanished step
size) stop the run early, and the reason is recorded.

Noise. The recommendation (best.yaml) is the final distribution mean, not the best
sample: under noise the best-scored sample is the luckiest one (pycma's own advice for
noisy functions); should the final mean break a rule, the latest evaluated mean that ran
(optimize.json's result.recommended_from says which). The mean is evaluated every
generation on that generation's seeds (the convergence curve) and, at the end, validated
against the start and against the best-scored sample on held-out seeds. pycma's
uncertainty handling (cma.NoiseHandler, UH-CMA-ES of Hansen et al. 2009) is available
with noise=true: the first r = int(2 + popsize/20) candidates are re-evaluated, in the
same batch, on a second block of trial seeds of the generation (trial indices
trials..2*trials-1); NoiseHandler's rank-change measure decides whether noise dominates
the ranking and, when it does, multiplies sigma by its alpha (so the population spreads
until differences exceed the noise). It is off by default: it costs r/popsize more
trials, and with common random numbers the ranking is paired while the re-evaluation is
not, so the measure also counts the shift between the two seed blocks as noise and widens
the search more than needed.

Outputs in out/ (each written atomically: temp file, fsync, rename):
  generations.parquet  every candidate evaluated: generation, role (sample | mean |
                       reeval | infeasible: a draw rejected and resampled), index (the
                       sample's, or the one a rejected draw was for; -1: the mean), every
                       searched key's value (rounded for ints) and its raw pycma coordinate
                       (raw.KEY), score (NaN for a candidate not run), rule (the parameter
                       rule it broke, params.validate's message; "" if it ran), per-point
                       metrics
                       (pJ.METRIC, J = the grid point, names in optimize.json), master_seed,
                       trial_first, trial_count (trial k's seed is
                       rng.derive_trial_seed(master_seed, k)), sigma (pycma's step size
                       when the generation was proposed, in sigma0's unit, a fraction of
                       each key's range, whatever the ranges), noise_measure (NoiseHandler's
                       noiseS after it, > 0: noise dominates; NaN with noise=false).
  best.yaml            the recommended values as `key: value` lines, no comments:
                           python -m swarmvec.sweep $(sed 's/: /=/' OUT/best.yaml) prey_mass=4.5
                       runs them (with the other overrides of the optimisation).
  validation.csv       start, recommended and best sample on held-out seeds, per point and
                       over all points: success (Wilson 95 % CI), times and efficiencies (t
                       95 % CI), the objective's score, and its difference from the start
                       paired by seed (t 95 % CI; for objective=fit a paired bootstrap over
                       the seeds); validation.txt the same as text, validation_trials.parquet
                       the trials behind it.
  convergence.png      scores per generation (samples, best, median, the mean) and the mean's
                       path through the box.
  optimize.json        settings, points, space, seeds, status, per-generation wall time,
                       the infeasible candidates (counts by rule), the result. status:
                       running (or killed), done, failed (error: the one-line reason the
                       run ended with), interrupted (signal: SIGINT or SIGTERM); only
                       status and its reason change when a run ends early.
Progress: one line per generation on stderr, as its rows of generations.parquet read (the
samples' best and median, the mean's score and values, sigma); quiet=true: none.

Resume. After each generation generations.parquet and then optimize.json are replaced.
The same command with the same out resumes an interrupted, failed or killed run (one that
gave up on infeasible draws gives up again, with the same error): pycma is rebuilt
from the settings (the same seeded sampler) and the saved generations are replayed into it
(ask, check that it proposes the saved candidates and rejected draws bit for bit, tell the
saved scores), so
it continues exactly as an uninterrupted run would; nothing is pickled. A finished run is
continued the same way with a larger `generations` (then validated anew): the result is
that of a run given the larger number from the start. A different setting there is a
one-line error; so is a pycma that does not replay identically (a changed cma or NumPy
version).
"""

from __future__ import annotations

import importlib.util
import json
import math
import re
import sys
import time
import types
import warnings
from collections import Counter
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Callable

import numpy as np
import pandas as pd

from . import __version__, io, outdir
from . import fingerprint as F
from . import objectives as O
from . import search as S
from .errors import ConfigError, OutInUse, ResultsError, command_name, error_line
from .schema import RUN_KEYS

PROG = "python -m swarmvec.optimize"
NAME = command_name(PROG)  # its lines on stderr begin "swarmvec.optimize:", as the sweep's
FORMAT = f"{outdir.OPTIMIZATION_FORMAT}1"  # "swarmvec-optimize/1"
STATE = outdir.OPTIMIZATION  # "optimize.json"
GENERATIONS = "generations.parquet"
BEST = "best.yaml"
FIGURE = "convergence.png"
VALIDATION, VALIDATION_TEXT = "validation.csv", "validation.txt"
VALIDATION_TRIALS = "validation_trials.parquet"
_STREAM_SEARCH, _STREAM_VALIDATION, _STREAM_CMA = 0, 1, 2
_SIGNALS = {2: "SIGINT", 15: "SIGTERM"}  # optimize.json's name of what interrupted a run
_BOOTSTRAP = 2000
# draws in a row that all break a rule before a generation gives up (a share of feasible
# candidates this small means the distribution sits where the simulator refuses to run)
MAX_RESAMPLES = 100
# pycma's warning (with integer keys) of solutions ask gave and tell was not given
_UNTOLD = r"\s*tell: \d+ solution\(s\) of round int archive have not been consumed"
# pycma's least standard deviation of an integer key (integer_std_lower_bound: the least of
# 0.2, mueff / N >= 1 and a normal-quantile term) is 0.2 in a one-key search, where pycma
# computes -inf instead: the quantile at p = 1/2 is +0.0, and 1/3 / -0.0 (numpy: a "divide by
# zero" RuntimeWarning at the constructor). The floor is then applied here (_int_floor).
_DIV0 = "divide by zero encountered in (scalar )?divide"

# runner(cfgs, trial_ids, master_seed) -> trials: the engine by default (engine_runner);
# trial_ids[:, 0] indexes cfgs, trial_ids[:, 1] is the trial index k (seed derived from
# master_seed and k); the frame has objectives.TRIAL_COLUMNS, `point` = the cfg index
Runner = Callable[[list, np.ndarray, int], pd.DataFrame]


class Finished(ConfigError):
    """out holds this very optimisation (the same settings, configs and code), finished:
    more generations would continue it, load(out) reads it."""


@dataclass
class OptimizeResult:
    best: dict  # the recommended values (the final distribution mean)
    best_overrides: list[str]  # the same as overrides the sweep takes
    generations: pd.DataFrame  # generations.parquet
    validation: pd.DataFrame  # validation.csv
    out: Path | None
    manifest: dict  # optimize.json
    validation_trials: pd.DataFrame = field(repr=False, default=None)


def optimize(
    overrides: list[str] | None = None,
    search=None,
    objective: str = "time",
    *,
    popsize: int | None = None,
    trials: int = 20,
    generations: int = 20,
    seed: int = 0,
    out: str | Path | None = None,
    sigma0: float = 0.25,
    validation_trials: int = 100,
    targets=None,
    noise: bool = False,
    quiet: bool = True,
    runner: Runner | None = None,
    unique_out: bool = False,
    on_generation: Callable[[int], None] | None = None,
    argv: list[str] | None = None,
) -> OptimizeResult:
    """Minimise `objective` over the `search` box with CMA-ES (module docstring).

    overrides: the sweep's overrides (a swept key: the objective's grid points);
    search: {key: [low, high]} as a dict, dict text or a YAML file's path;
    objective: time | success | efficiency | fit (swarmvec.objectives); popsize: candidates
    per generation (default pycma's 4 + 3 ln d); trials: per candidate and grid point;
    generations: how many; seed: the user's seed (every seed derives from it); out: results
    directory (None: write nothing; an out holding an interrupted run of the same settings
    resumes it); sigma0: initial step size in units of each key's range; validation_trials:
    held-out trials per point for the final comparison; targets: the fit's target table
    (None: the thesis's; a list or a YAML file); noise: pycma's NoiseHandler; runner: what
    evaluates a batch (default: the engine; tests inject a synthetic one).
    Raises ConfigError (one line) for any bad input before anything is written."""
    if importlib.util.find_spec("cma") is None:  # pycma itself (2-6 s) once the input is checked
        require_cma()
    settings = _check_settings(
        dict(
            objective=objective,
            popsize=popsize,
            trials=trials,
            generations=generations,
            seed=seed,
            sigma0=sigma0,
            validation_trials=validation_trials,
            noise=noise,
        )
    )
    problem = _problem(list(overrides or []), search, settings, targets)
    run = _Run(problem, settings, runner or engine_runner, quiet, on_generation)
    return run.execute(out, unique_out, argv)


# ---- the problem: points, space, targets, settings --------------------------------------


@dataclass
class _Problem:
    overrides: list[str]
    bases: list[dict]  # each grid point's composed config
    labels: list[str]  # "prey_mass=3.0 recruit=true": the swept values
    space: S.Space
    targets: list[dict] | None  # per point (objective=fit)


def _plain(v):
    """A NumPy scalar as the Python bool, int or float it holds (anything else as it is):
    the settings are checked, and written to optimize.json, as plain numbers."""
    if isinstance(v, np.bool_):
        return bool(v)
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, np.floating):
        return float(v)
    return v


def _check_settings(s: dict) -> dict:
    s = {k: _plain(v) for k, v in s.items()}
    if s["objective"] not in O.OBJECTIVES:
        raise ConfigError(f"objective={s['objective']}: unknown; one of {', '.join(O.OBJECTIVES)}")
    for key, low in (("trials", 1), ("generations", 1), ("validation_trials", 2)):
        v = s[key]
        if isinstance(v, bool) or not isinstance(v, int) or v < low:
            raise ConfigError(f"{key}={v}: must be a whole number >= {low}")
    p = s["popsize"]
    if p is not None and (isinstance(p, bool) or not isinstance(p, int) or p < 2):
        raise ConfigError(f"popsize={p}: must be a whole number >= 2 (CMA-ES ranks candidates)")
    sd = s["seed"]
    if isinstance(sd, bool) or not isinstance(sd, int) or not 0 <= sd < 2**63:
        raise ConfigError(f"seed={sd}: must be a whole number in [0, 2**63)")
    sg = s["sigma0"]
    if isinstance(sg, bool) or not isinstance(sg, (int, float)) or not 0 < sg <= 1:
        raise ConfigError(f"sigma0={sg}: must be a number in (0, 1] (a fraction of each key's range)")
    s["sigma0"] = float(sg)
    if not isinstance(s["noise"], bool):
        raise ConfigError(f"noise={s['noise']}: must be true or false")
    return s


def _problem(overrides: list[str], search, settings: dict, targets) -> _Problem:
    for o in overrides:
        k = o.partition("=")[0].lstrip("+~")
        if k in RUN_KEYS:
            raise ConfigError(
                f"{o}: {k} is a setting of the optimiser, not a config override; "
                f"give it as the {k} argument"
                + ("" if k != "record" else " (the optimiser records no samples)")
            )
    from .plans import plan_of  # not the engine's imports: the input is checked first

    plan = plan_of(overrides)
    bases = [p.config for p in plan.points]
    # a point is named by its swept values, a lone point by its prey mass and strategy
    labels = [
        " ".join(f"{k}={_text(v)}" for k, v in p.grid.items())
        or f"prey_mass={_text(p.config['prey_mass'])} recruit={_text(p.config['recruit'])}"
        for p in plan.points
    ]
    space = S.parse(search, bases, tuple(plan.grid_keys))
    per_point = None
    if settings["objective"] == "fit":
        table = O.load_targets(targets)
        per_point = O.match_targets(table, bases, labels)
    elif targets is not None:
        raise ConfigError(f"targets: used only with objective=fit (not {settings['objective']})")
    if settings["popsize"] is None:
        settings["popsize"] = 4 + int(3 * math.log(space.dim))  # pycma's default
    return _Problem(overrides, bases, labels, space, per_point)


def load(out: str | Path) -> OptimizeResult:
    """The result of a finished optimisation from its directory (ResultsError otherwise)."""
    out = Path(out)
    state = io.read_json(out / STATE)
    if state.get("format") != FORMAT or state.get("status") != "done":
        raise ResultsError(f"{out}: not a finished swarmvec optimisation")
    gens = io.read_table(out / GENERATIONS, "generations")
    vt = io.read_table(out / VALIDATION_TRIALS, "validation_trials")
    best = state["result"]["recommended"]
    return OptimizeResult(
        best,
        [f"{k}={_text(v)}" for k, v in best.items()],
        gens,
        pd.read_csv(out / VALIDATION),
        out,
        state,
        vt,
    )


def finished(out: str | Path) -> bool:
    """Whether `out` holds a finished optimisation."""
    try:
        return io.read_json(Path(out) / STATE).get("status") == "done"
    except ResultsError:
        return False


# ---- seeds ------------------------------------------------------------------------------


def stream_seed(seed: int, stream: int, index: int) -> int:
    """Master seed `index` of `stream` under the user's seed (module docstring)."""
    from .rng import derive_trial_seed  # Numba's: once the input is checked

    return derive_trial_seed(derive_trial_seed(seed, stream), index)


def generation_seed(seed: int, generation: int) -> int:
    return stream_seed(seed, _STREAM_SEARCH, generation)


def trial_seeds(master_seed: int, first: int, count: int) -> list[int]:
    from .rng import derive_trial_seed

    return [derive_trial_seed(master_seed, k) for k in range(first, first + count)]


def validation_seed(seed: int, used: set[int], trials: int) -> int:
    """The first master seed of the validation stream none of whose trial seeds is in `used`."""
    for attempt in range(1000):
        m = stream_seed(seed, _STREAM_VALIDATION, attempt)
        if not used.intersection(trial_seeds(m, 0, trials)):
            return m
    raise RuntimeError("no validation seed disjoint from the search's (cannot happen)")


# ---- the engine -------------------------------------------------------------------------


def engine_runner(
    cfgs: list[dict], trial_ids: np.ndarray, master_seed: int, chunk_steps: int = 2500
) -> pd.DataFrame:
    """Run the trials `trial_ids` of `cfgs` as one engine batch: their per-trial metrics.
    No trajectory samples are kept (record_every_s = the step cap; recording never
    changes a trial's course)."""
    from . import batch as B
    from . import tables

    light = [{**c, "record_every_s": c["sim"]["max_steps"] * c["sim"]["dt_s"]} for c in cfgs]
    b = B.make_batch(light, 1, master_seed, trial_ids=np.asarray(trial_ids, dtype=np.int64))
    B.run(b, chunk_steps=chunk_steps)
    df = tables.trials(b, tables.grid_frame([{} for _ in light]))
    return df[list(O.TRIAL_COLUMNS)]


# ---- a run ------------------------------------------------------------------------------


class _Run:
    def __init__(self, problem: _Problem, settings: dict, runner: Runner, quiet: bool, on_generation):
        self.p, self.s, self.runner, self.quiet = problem, settings, runner, quiet
        self.on_generation = on_generation
        sp = problem.space
        self.n_reeval = (
            min(settings["popsize"], int(2 + settings["popsize"] / 20)) if settings["noise"] else 0
        )
        # pycma's least std of an integer key in a one-key integer search (_DIV0), else 0
        one_int = sp.dim == 1 and bool(sp.integer[0])
        floor = require_cma().options_parameters.integer_std_lower_bound_limit
        self.int_floor = float(floor) if one_int else 0.0
        self.fingerprint = json.loads(
            json.dumps(
                {
                    "swarmvec": __version__,
                    "overrides": problem.overrides,
                    "space": sp.describe(),
                    # not the number of generations: a finished run can be continued with more
                    **{
                        k: settings[k]
                        for k in (
                            "objective",
                            "popsize",
                            "trials",
                            "seed",
                            "sigma0",
                            "validation_trials",
                            "noise",
                        )
                    },
                    "targets": problem.targets,
                    # a one-key integer search drew otherwise before its floor (_int_floor)
                    **({"int_floor": self.int_floor} if self.int_floor else {}),
                    # what the candidates run on: each point's composed config (conf/ edited
                    # between a kill and its resume is another simulator) and the code that
                    # makes the numbers (engine source, numeric libraries), as a sweep's
                    "configs": [F.config_id(c) for c in problem.bases],
                    "code": F.code(),
                },
                default=str,
            )
        )
        self.rows: list[dict] = []
        self.wall: list[float] = []
        self.stop_reason: dict = {}

    # -- pycma ---------------------------------------------------------------------------
    def _es(self):
        cma = require_cma()
        sp, s = self.p.space, self.s
        gen = np.random.Generator(np.random.PCG64(stream_seed(s["seed"], _STREAM_CMA, 0)))
        opts = {
            "bounds": [sp.lo.tolist(), sp.hi.tolist()],
            "CMA_stds": (sp.hi - sp.lo).tolist(),
            "popsize": s["popsize"],
            "integer_variables": np.flatnonzero(sp.integer).tolist(),
            "randn": lambda *shape: gen.standard_normal(shape),
            "verbose": -9,
            "verb_disp": 0,
            "verb_log": 0,
            "maxiter": 10**9,
            "tolfun": 0,
            "tolfunhist": 0,
            "tolfunrel": 0,
            "tolflatfitness": 10**9,
            "tolstagnation": 10**9,
        }
        if sp.dim == 1:
            # pycma cannot cap a standard deviation in 1-D (CMA-ES/pycma#302, still so in cma
            # 4.6.0): the first time one passes maxstd (a third of the range unless given),
            # tell raises in _stds_into_limits. So no cap in 1-D: a maxstd no std reaches,
            # finite, not inf, so that pycma still moves a CMA_stds above 1e3 into sigma there,
            # as every 1-D run that worked did (the same runs, bit for bit).
            opts["maxstd"] = 1e300
        with warnings.catch_warnings():
            if self.int_floor:  # the -inf bound, replaced by _int_floor
                warnings.filterwarnings("ignore", _DIV0, RuntimeWarning, r"cma\.options_parameters")
            es = cma.CMAEvolutionStrategy(sp.x0.tolist(), s["sigma0"], opts)
        self._int_floor(es)
        nh = cma.NoiseHandler(sp.dim, maxevals=[1, 1, 1], reevals=self.n_reeval) if self.n_reeval else None
        return es, nh

    def _int_floor(self, es) -> None:
        """A one-key integer search: its standard deviation raised to pycma's least one for
        an integer key, which pycma cannot apply in 1-D (its bound is -inf there, and
        applying one raises, pycma#302); without it the search collapses onto one value and
        every later candidate is the same."""
        std = float(es.stds[0]) if self.int_floor else 0.0
        if 0.0 < std < self.int_floor:
            es.sigma *= self.int_floor / std

    def _propose(self, es, g: int) -> tuple[list[np.ndarray], np.ndarray, float, list[tuple]]:
        """The generation's samples (each one the simulator accepts), the distribution mean
        (in the box; it may break a rule), sigma, and the draws rejected on the way as
        (sample index, x, rule), in draw order."""
        sigma = _sigma(es)
        # A candidate that breaks a rule (one inside a box whose corners passed) is drawn
        # again from the same distribution, es.ask(1), as pycma's ask_and_eval does for an
        # infeasible solution. Resampling rather than a fitness worse than every feasible
        # one: the rule is known before anything runs (a config check), so a rejected draw
        # costs no simulation, and pycma ranks only candidates that ran, no made-up score
        # among them. The draws come from pycma's seeded sampler: the same on every run
        # and on a resume's replay.
        X = es.ask()
        rejected = []
        for i in range(len(X)):
            rule = self.p.space.broken_rule(self.p.bases, X[i])
            tries = 0
            while rule:
                rejected.append((i, np.asarray(X[i], dtype=np.float64), rule))
                tries += 1
                if tries == MAX_RESAMPLES:
                    raise ConfigError(self._hopeless(g, rejected[-tries:]))
                X[i] = es.ask(1)[0]
                rule = self.p.space.broken_rule(self.p.bases, X[i])
        return X, np.asarray(es.result.xfavorite, dtype=np.float64), sigma, rejected

    def _hopeless(self, g: int, rejected: list[tuple]) -> str:
        """The one-line error of a generation whose every draw, MAX_RESAMPLES in a row, broke a rule."""
        (key, n), *_ = Counter(rule_key(r) for _, _, r in rejected).most_common(1)
        rule = next(r for _, _, r in reversed(rejected) if rule_key(r) == key)
        return (
            f"search: generation {g + 1}: {len(rejected)} candidates in a row broke a rule of the "
            f"simulator (the rule on {key}: {n} of them; the last: {rule}); the search distribution "
            f"sits where the simulator refuses to run; narrow the search box {self.p.space.box()} "
            f"to values it accepts"
        )

    def _learn(self, es, nh, X, fit, refit, resampled: bool) -> dict:
        with warnings.catch_warnings():
            if resampled:  # pycma warns of the rejected draws (asked, never told), then drops them
                warnings.filterwarnings("ignore", _UNTOLD, UserWarning)
            es.tell(X, list(fit))
        if nh is not None:
            nh.fit, nh.fitre = list(fit), list(fit)
            for j, f in enumerate(refit):
                nh.fitre[j] = f
            nh.idx = np.arange(len(refit))
            nh.update_measure()
            es.sigma *= nh.treat()
        self._int_floor(es)
        stop = {k: v for k, v in es.stop().items() if k != "maxiter"}
        return stop

    # -- one generation --------------------------------------------------------------------
    def _evaluate(self, g: int, X, mean, rejected) -> list[dict]:
        """The generation's rows: its samples, the mean, the re-evaluations (all run in one
        batch), then the rejected draws (role infeasible, not run). A mean that breaks a
        rule is recorded, with its rule, and not run either."""
        s, sp, P = self.s, self.p.space, len(self.p.bases)
        T = s["trials"]
        master = generation_seed(s["seed"], g)
        cands = [("sample", i, x, 0, "") for i, x in enumerate(X)]
        cands += [("mean", -1, mean, 0, sp.broken_rule(self.p.bases, mean))]
        cands += [("reeval", i, X[i], T, "") for i in range(self.n_reeval)]
        run = [c for c in cands if not c[4]]
        cfgs, ids = [], []
        for c, (_, _, x, first, _) in enumerate(run):
            for p in range(P):
                cfgs.append(sp.configure(self.p.bases[p], x))
                ids.extend((c * P + p, k) for k in range(first, first + T))
        trials = self.runner(cfgs, np.array(ids, dtype=np.int64), master)
        groups = dict(tuple(trials.groupby("point", sort=True)))

        def row(role, i, x, score, metrics, first, count, rule):
            r = {
                "generation": g,
                "role": role,
                "index": i,
                **sp.values(x),
                **{f"raw.{k}": float(v) for k, v in zip(sp.keys, x)},
                "score": score,
                "rule": rule,
            }
            for p, m in enumerate(metrics):
                r.update({f"p{p}.{name}": v for name, v in m.items()})
            r.update({"master_seed": int(master), "trial_first": first, "trial_count": count})
            return r

        unrun = [dict.fromkeys(O.POINT_METRICS, math.nan) | {"n_trials": 0, "n_success": 0}] * P
        rows, c = [], 0
        for role, i, x, first, rule in cands:
            if rule:
                rows.append(row(role, i, x, math.nan, unrun, 0, 0, rule))
                continue
            per_point = [groups[c * P + p] for p in range(P)]
            c += 1
            score = O.score(s["objective"], per_point, self.p.targets)
            rows.append(row(role, i, x, score, [O.point_metrics(t) for t in per_point], first, T, ""))
        rows += [row("infeasible", i, x, math.nan, unrun, 0, 0, rule) for i, x, rule in rejected]
        return rows

    def _scores(self, rows: list[dict]) -> tuple[list[float], list[float]]:
        fit = [r["score"] for r in rows if r["role"] == "sample"]
        refit = [r["score"] for r in rows if r["role"] == "reeval"]
        return fit, refit

    # -- the whole run -----------------------------------------------------------------------
    def execute(self, out, unique_out: bool, argv) -> OptimizeResult:
        self.started = datetime.now(timezone.utc)
        self.argv = argv
        es, nh = self._es()
        target = lock = None
        done = 0
        # the out whose optimize.json is this run's (None until then: an interrupt or error
        # leaves a directory that holds another run, or none, as it was)
        self.out = None
        self.saved = 0  # generations on disk
        replaying = False
        try:
            if out is not None:
                out = Path(out)
                if not unique_out and (out / STATE).is_file():
                    outdir.refuse_nested(out)  # as claim: never resumed inside another's
                    lock = outdir.hold(out)  # one run per out, for the whole run
                    replaying = True
                    done = self._resume(out, es, nh)
                    replaying = False
                else:
                    target = lock = outdir.claim(out, unique=unique_out)
                    self.out = target.path
            for g in range(done, self.s["generations"]):
                if self.stop_reason:
                    break
                t0 = time.perf_counter()
                X, mean, sigma, rejected = self._propose(es, g)
                rows = self._evaluate(g, X, mean, rejected)
                fit, refit = self._scores(rows)
                self.stop_reason = self._learn(es, nh, X, fit, refit, bool(rejected))
                for r in rows:
                    r["sigma"] = sigma
                    r["noise_measure"] = float(nh.noiseS) if nh is not None else math.nan
                self.rows.extend(rows)
                self.wall.append(time.perf_counter() - t0)
                if self.out is not None:
                    self._save(status="running")
                    target = None  # a generation is saved: the directory is kept
                self._report_infeasible(g, rows)
                self._progress(g, rows)
                if self.on_generation is not None:
                    self.on_generation(g)
            recommended = np.asarray(es.result.xfavorite, dtype=np.float64)
            return self._finish(recommended)
        except KeyboardInterrupt as e:
            if target is not None:
                target.discard()
            from .api import Interrupted

            signum = getattr(e, "signum", 2)
            # saved generations (this run's or, cut short in their replay, the resumed ones)
            kept = self.out if self.out is not None and target is None else None
            if kept is not None:
                self._mark("interrupted", signal=_SIGNALS.get(signum, f"signal {signum}"))
            raise Interrupted(signum, self.saved if kept else 0, self.s["generations"], kept) from None
        except Exception as e:
            if target is not None:
                target.discard()
            elif self.out is not None and not replaying:  # a resume that cannot replay keeps the file
                why = str(e) if isinstance(e, ConfigError) else f"{type(e).__name__}: {e}"
                self._mark("failed", error=" ".join(why.split()))
            raise
        except BaseException:
            if target is not None:
                target.discard()
            raise
        finally:
            if lock is not None:
                lock.release()

    def _resume(self, out: Path, es, nh) -> int:
        try:
            state = io.read_json(out / STATE)
        except ResultsError as e:
            raise ConfigError(f"out={out}: holds an unreadable {STATE} ({e}); give a new directory") from None
        if state.get("format") != FORMAT:
            raise ConfigError(f"out={out}: {STATE} is not a swarmvec optimisation; give a new directory")
        if state.get("fingerprint") != self.fingerprint:
            prev = state.get("fingerprint") or {}
            diff = [k for k in self.fingerprint if prev.get(k) != self.fingerprint[k]]
            raise ConfigError(
                f"out={out}: holds an optimisation with other settings (it differs in "
                f"{', '.join(diff) or 'its format'}); resume it with the same "
                f"settings or give a new directory"
            )
        for tmp in out.glob(".*.tmp-*"):  # writes a kill cut short
            tmp.unlink(missing_ok=True)
        done = int(state.get("generations_done", 0))
        G = self.s["generations"]
        if done > G:
            raise ConfigError(
                f"out={out}: holds {done} generations already; give generations >= "
                f"{done} to continue it, or a new directory"
            )
        if state.get("status") == "done" and state.get("stop"):
            raise Finished(
                f"out={out}: already holds a finished optimisation (pycma stopped it: "
                f"{', '.join(state['stop'])}; more generations would not continue it); give a new directory"
            )
        if state.get("status") == "done" and done == G:
            raise Finished(
                f"out={out}: already holds a finished optimisation; give more generations to "
                f"continue it, or a new directory"
            )
        # out holds this run: from here an interrupt marks it (execute)
        self.out, self.saved = out, done
        if done == 0:
            return 0
        try:
            gens = io.read_table(out / GENERATIONS, "generations")
        except ResultsError as e:
            raise ConfigError(f"out={out}: cannot read {GENERATIONS} ({e}); give a new directory") from None
        gens = gens[gens["generation"] < done]
        if gens["generation"].nunique() != done:
            raise ConfigError(
                f"out={out}: {GENERATIONS} holds fewer generations than {STATE} "
                f"says ({done}); give a new directory"
            )
        if "rule" not in gens:  # written before infeasible candidates were resampled
            gens.insert(gens.columns.get_loc("score") + 1, "rule", "")
        raw = [f"raw.{k}" for k in self.p.space.keys]
        for g in range(done):
            rows = gens[gens["generation"] == g]
            X, mean, _, rejected = self._propose(es, g)
            saved = rows.loc[rows["role"] == "sample", raw].to_numpy(dtype=np.float64)
            saved_mean = rows.loc[rows["role"] == "mean", raw].to_numpy(dtype=np.float64)
            drawn = np.array([x for _, x, _ in rejected], dtype=np.float64).reshape(-1, len(raw))
            saved_drawn = rows.loc[rows["role"] == "infeasible", raw].to_numpy(dtype=np.float64)
            if not (
                np.array_equal(np.asarray(X), saved)
                and np.array_equal(mean[None], saved_mean)
                and np.array_equal(drawn, saved_drawn)
            ):
                raise ConfigError(
                    f"out={out}: pycma does not replay generation {g} as saved "
                    f"(another cma or NumPy version?); give a new directory"
                )
            recs = rows.to_dict("records")
            fit, refit = self._scores(recs)
            self.stop_reason = self._learn(es, nh, X, fit, refit, bool(rejected))
        self.rows = gens.to_dict("records")
        self.wall = list(state.get("generation_wall_s", []))[:done]
        self.started = datetime.fromisoformat(state["started_utc"])
        return done

    # -- outputs -------------------------------------------------------------------------
    def generations_frame(self) -> pd.DataFrame:
        df = pd.DataFrame(self.rows)
        for k, is_int in zip(self.p.space.keys, self.p.space.integer):
            if is_int:
                df[k] = df[k].astype(np.int64)
        for c in ("generation", "index", "master_seed", "trial_first", "trial_count"):
            df[c] = df[c].astype(np.int64)
        return df

    def _state(self, status: str, extra: dict | None = None) -> dict:
        s = self.s
        from .about import git_commit

        cma = require_cma()
        return {
            "format": FORMAT,
            "status": status,
            "fingerprint": self.fingerprint,
            "generations": s["generations"],
            "command": self.argv,
            "started_utc": self.started.isoformat(timespec="seconds"),
            "versions": {"swarmvec": __version__, "cma": cma.__version__, "numpy": np.__version__},
            "git": git_commit(),
            "generations_done": len({r["generation"] for r in self.rows}),
            "stop": self.stop_reason or None,
            "points": [{"point": j, "label": lab} for j, lab in enumerate(self.p.labels)],
            "space": self.p.space.describe(),
            "objective": s["objective"],
            "targets": self.p.targets,
            "seeds": {
                "user_seed": s["seed"],
                "generation_master_seeds": sorted({int(r["master_seed"]) for r in self.rows}),
                "rule": "trial k of generation g: rng.derive_trial_seed(generation_seed(seed, g), k)",
            },
            "generation_wall_s": [round(w, 3) for w in self.wall],
            # candidates that broke a parameter rule (rows with a rule in generations.parquet)
            "infeasible": {
                "resampled": sum(r["role"] == "infeasible" for r in self.rows),
                "means_not_run": sum(r["role"] == "mean" and bool(r["rule"]) for r in self.rows),
                # how many broke the rule on each key (the messages, with values, are the rows')
                "rules": dict(Counter(rule_key(r["rule"]) for r in self.rows if r["rule"]).most_common()),
            },
            **(extra or {}),
        }

    def _save(self, status: str, extra: dict | None = None) -> None:
        df = self.generations_frame()
        io.write_table(df, self.out / GENERATIONS, "generations")
        io.write_json(self._state(status, extra), self.out / STATE)
        self.saved = df["generation"].nunique()

    def _mark(self, status: str, **why) -> None:
        """optimize.json as saved, with the run's end: a live run's "running" would
        otherwise stay on a run that failed or was stopped. Only its status and why change
        (no timestamp: a resume that fails the same way writes the same file): the file
        keeps describing the generations on disk, generations.parquet is not rewritten, and
        a resume treats these statuses as "running". A "done" file stays: what is on disk is
        a finished run (a continuation that saved nothing, or a stop after the last write).
        Best effort: a failure to write keeps the error that ended the run."""
        try:
            state = io.read_json(self.out / STATE)
            if state.get("status") == "done":
                return
            state = {k: v for k, v in state.items() if k not in ("error", "signal")}
            io.write_json({**state, "status": status, **why}, self.out / STATE)
        except (OSError, ResultsError):
            pass

    def _progress(self, g: int, rows: list[dict]) -> None:
        """The generation's line: its samples' best and median, its mean (values and score)
        and the sigma it was proposed with, as its rows of generations.parquet hold them."""
        if self.quiet:
            return
        samples = [r["score"] for r in rows if r["role"] == "sample"]
        mean_row = next(r for r in rows if r["role"] == "mean")
        vals = " ".join(f"{k.rsplit('.', 1)[-1]}={mean_row[k]:.4g}" for k in self.p.space.keys)
        left = (self.s["generations"] - g - 1) * float(np.median(self.wall))
        at_mean = "infeasible" if mean_row["rule"] else f"{mean_row['score']:.4g}"
        _say(
            f"generation {g + 1}/{self.s['generations']}  best {min(samples):.4g}  "
            f"median {float(np.median(samples)):.4g}  mean-point {at_mean}  "
            f"sigma {mean_row['sigma']:.3g}  [{vals}]  {self.wall[-1]:.1f} s, "
            f"ETA {left / 60:.1f} min"
        )

    def _report_infeasible(self, g: int, rows: list[dict]) -> None:
        """One line for a generation with a candidate that broke a rule (none otherwise)."""
        bad = [r for r in rows if r["rule"]]
        if self.quiet or not bad:
            return
        drawn = sum(r["role"] == "infeasible" for r in bad)
        what = [f"{drawn} candidate{'s' * (drawn != 1)} resampled"] if drawn else []
        what += ["the mean not run"] if any(r["role"] == "mean" for r in bad) else []
        _say(f"generation {g + 1}: {' and '.join(what)}, breaking a rule: {_rules(bad)}")

    def _finish(self, recommended: np.ndarray) -> OptimizeResult:
        sp, s = self.p.space, self.s
        gens = self.generations_frame()
        # the final mean can break a rule (the mean of feasible samples around a hole
        # is not always feasible): then the latest evaluated mean that ran is recommended
        source, final_rule = "final mean", sp.broken_rule(self.p.bases, recommended)
        if final_rule:
            means = gens[(gens["role"] == "mean") & (gens["rule"] == "")]
            if len(means):
                last = means.loc[means["generation"].idxmax()]
                recommended = last[[f"raw.{k}" for k in sp.keys]].to_numpy(dtype=np.float64)
                source = f"mean of generation {int(last['generation']) + 1}"
            else:
                recommended, source = sp.x0, "start"
            source += f" (the final mean broke: {final_rule})"
            if not self.quiet:
                _say(f"recommending the {source}")
        samples = gens[gens["role"] == "sample"]
        best_row = samples.loc[samples["score"].idxmin()]
        cands = {
            "start": sp.x0,
            "recommended": recommended,
            "best_sample": best_row[[f"raw.{k}" for k in sp.keys]].to_numpy(dtype=np.float64),
        }
        used = set()
        for m in gens["master_seed"].unique():
            used.update(trial_seeds(int(m), 0, 2 * s["trials"]))
        vseed = validation_seed(s["seed"], used, s["validation_trials"])
        if not self.quiet:
            _say(
                f"validating start, recommended and best sample on "
                f"{s['validation_trials']} held-out trials per point"
            )
        vtrials = self._validate(cands, vseed)
        table = O.compare(
            vtrials,
            list(cands),
            self.p.labels,
            s["objective"],
            self.p.targets,
            bootstrap=_BOOTSTRAP,
            rng_seed=stream_seed(s["seed"], _STREAM_VALIDATION, 999),
        )
        best = sp.values(recommended)
        best_overrides = [f"{k}={_text(v)}" for k, v in best.items()]
        extra = {
            "result": {
                "recommended": best,
                "recommended_from": source,
                "best_sample": sp.values(cands["best_sample"]),
                "best_sample_generation": int(best_row["generation"]),
                "start": sp.values(sp.x0),
                "validation_master_seed": int(vseed),
                "validation_trials": s["validation_trials"],
            },
            "wall_time_s": round(sum(self.wall), 3),
        }
        manifest = self._state("done", extra)
        if self.out is not None:
            io.write_table(vtrials, self.out / VALIDATION_TRIALS, "validation_trials")
            io.atomic(self.out / VALIDATION, lambda tmp: table.to_csv(tmp, index=False))
            io.write_text(O.format_compare(table, s["objective"]) + "\n", self.out / VALIDATION_TEXT)
            io.write_text("".join(f"{k}: {_text(v)}\n" for k, v in best.items()), self.out / BEST)
            convergence_figure(gens, sp, self.out / FIGURE, s["objective"])
            self._save("done", extra)
        return OptimizeResult(best, best_overrides, gens, table, self.out, manifest, vtrials)

    def _validate(self, cands: dict, master: int) -> pd.DataFrame:
        """Every candidate at every point on the same held-out trial seeds: one batch."""
        P, V = len(self.p.bases), self.s["validation_trials"]
        cfgs, ids = [], []
        for c, x in enumerate(cands.values()):
            for p in range(P):
                cfgs.append(self.p.space.configure(self.p.bases[p], x))
                ids.extend((c * P + p, k) for k in range(V))
        t = self.runner(cfgs, np.array(ids, dtype=np.int64), master).copy()
        names = list(cands)
        t.insert(0, "candidate", [names[i // P] for i in t["point"]])
        t.insert(1, "grid_point", (t["point"] % P).astype(np.int64))
        return t.drop(columns="point")


def _say(msg: str) -> None:
    """One of the optimiser's progress or info lines on stderr, begun as the command's."""
    print(f"{NAME}: {msg}", file=sys.stderr, flush=True)


def _sigma(es) -> float:
    """pycma's step size in sigma0's unit (fractions of each key's range): es.sigma less the
    scales pycma moves into it and out (it records them in _sigma_rescaled_by, as its own
    tolupsigma reads it): every range over 1000 puts min(range) into sigma, so es.sigma read
    500 where a like search over ranges below 1000 read 0.25."""
    return float(es.sigma / es._sigma_rescaled_by)


def require_cma():
    """pycma, or an ImportError that says how to install it."""
    try:
        import cma
    except ImportError:
        raise ImportError(
            "swarmvec.optimize needs pycma: pip install 'swarmvec[opt]' (or pip install cma)"
        ) from None
    return cma


# ---- files and figure -------------------------------------------------------------------


def convergence_figure(gens: pd.DataFrame, space: S.Space, path: Path, objective: str) -> None:
    """convergence_fig written to `path` (PNG)."""
    import matplotlib.pyplot as plt

    fig = convergence_fig(gens, space, objective)
    io.atomic(path, lambda tmp: fig.savefig(tmp, format="png", dpi=110))
    plt.close(fig)


def convergence_fig(gens: pd.DataFrame, space: S.Space, objective: str):
    """Top: every sample's score per generation, the best and median, and the mean's.
    Bottom: the mean's value of each key, as a fraction of its range. Each panel's legend
    is outside it (above the figure, below it): a run's lines can reach any part of a panel."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    fig, (a, b) = plt.subplots(2, 1, figsize=(7, 6.5), sharex=True, layout="constrained")
    b.xaxis.set_major_locator(MaxNLocator(integer=True))  # generations are whole (shared with a)
    smp = gens[gens["role"] == "sample"]
    a.scatter(smp["generation"] + 1, smp["score"], s=8, color="0.7", label="samples")
    per = smp.groupby("generation")["score"]
    a.plot(per.min().index + 1, per.min().to_numpy(), "-", color="C0", label="best sample")
    a.plot(per.median().index + 1, per.median().to_numpy(), "--", color="C0", label="median")
    mean = gens[gens["role"] == "mean"].sort_values("generation")
    a.plot(mean["generation"] + 1, mean["score"], "o-", color="C3", ms=3, label="distribution mean")
    a.set_ylabel(f"score ({objective}, lower is better)")
    a.set_title("each generation on its own seeds (common to its candidates)", fontsize=9)
    for j, k in enumerate(space.keys):
        frac = (mean[k].to_numpy(dtype=np.float64) - space.lo[j]) / (space.hi[j] - space.lo[j])
        b.plot(mean["generation"] + 1, frac, "o-", ms=3, label=k)
    b.set_ylim(-0.02, 1.02)
    b.set_xlabel("generation")
    b.set_ylabel("mean, fraction of [low, high]")
    fig.legend(*a.get_legend_handles_labels(), loc="outside upper center", ncol=4, fontsize=8)
    # the keys in as many columns as fit the figure's width, the figure taller by their rows
    # (so that the panels keep their height)
    handles, labels = b.get_legend_handles_labels()
    renderer = fig.canvas.get_renderer()
    for ncol in range(len(labels), 0, -1):
        leg = fig.legend(handles, labels, loc="outside lower center", ncol=ncol, fontsize=7)
        if ncol == 1 or leg.get_window_extent(renderer).width < 0.97 * fig.bbox.width:
            break
        leg.remove()
    rows = -(-len(labels) // ncol)
    fig.set_figheight(6.5 + 0.15 * rows)
    return fig


def rule_key(rule: str) -> str:
    """The key(s) a rule's message names, its values left out ("sim.success_dist_m" of
    "sim.success_dist_m=0.8: must be less than ... (0.78 m), ..."), with the grid point
    when there are several: what messages of one rule share."""
    point, sep, rest = rule.partition(": ") if rule.startswith("grid point ") else ("", "", rule)
    return point + sep + re.match(r"[^=:]*", rest).group().strip()


def _rules(rows: list[dict]) -> str:
    """The rules `rows` broke, the most frequent first, each by its first message:
    "RULE (x3); RULE"."""
    first, counts = {}, Counter()
    for r in rows:
        first.setdefault(rule_key(r["rule"]), r["rule"])
        counts[rule_key(r["rule"])] += 1
    return "; ".join(f"{first[k]}{f' (x{n})' if n > 1 else ''}" for k, n in counts.most_common())


def _text(v) -> str:
    """A best.yaml value that PyYAML (YAML 1.1) and OmegaConf both read back as it is:
    repr's 3e-05 is a string to PyYAML, 3.0e-05 a float; inf is .inf."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (float, np.floating)):
        f = float(v)
        if not math.isfinite(f):
            return ".nan" if math.isnan(f) else (".inf" if f > 0 else "-.inf")
        t = repr(f)
        mantissa, e, exponent = t.partition("e")
        return f"{mantissa}.0e{exponent}" if e and "." not in mantissa else t
    return str(v)


# ---- the command ------------------------------------------------------------------------

_INT_KEYS = ("popsize", "trials", "generations", "seed", "validation_trials")
_OPT_KEYS = set(_INT_KEYS) | {"search", "objective", "out", "quiet", "sigma0", "targets", "noise"}


def help_text() -> str:
    return "\n".join(
        [
            f"usage: {PROG} search='{{KEY:[LOW,HIGH], ...}}' [objective=time] [OVERRIDE ...] [SETTING ...]",
            f"       {PROG} --version",
            "",
            "CMA-ES (pycma) over numeric config keys: one engine batch per generation (every",
            "candidate x grid point x trial, the same trial seeds for every candidate), fresh seeds",
            "each generation, then the recommended point, the start and the best sample on held-out",
            "seeds. Writes generations.parquet, best.yaml, validation.csv/.txt, convergence.png and",
            "optimize.json to out/; the same command with the same out resumes an interrupted run",
            "(and a larger generations= continues a finished one). A candidate inside the box that",
            "breaks a parameter rule its corners keep is not run but drawn again (recorded as role",
            "infeasible with its rule in generations.parquet, one line per generation);",
            f"{MAX_RESAMPLES} such draws in a row stop the run with an error: narrow the bounds.",
            "",
            "settings (KEY=default):",
            "  search=...           {key:[low,high], ...} (Hydra dict syntax) or a YAML file of it;",
            "                       int keys are searched on the integers; the start is the config's value",
            "  objective=time       time: mean transport time, a failure counted as its time limit;",
            "                       success: failure rate; efficiency: path efficiency (failure: 2.0);",
            "                       fit: discrepancy from targets (thesis Tables 4.3/4.4 by default)",
            "  targets=null         objective=fit: a YAML table of target means/sds/rates per point",
            "  popsize=null         candidates per generation (null: pycma's 4 + 3 ln d)",
            "  trials=20            trials per candidate and grid point",
            "  generations=20       generations",
            "  seed=0               every seed derives from it",
            "  sigma0=0.25          initial step size, a fraction of each key's range",
            "  validation_trials=100  held-out trials per point for the final comparison",
            "  noise=false          pycma's NoiseHandler (re-evaluations on a second seed block)",
            "  out=null             output directory (null: a new one under results/)",
            "  quiet=false          no progress lines",
            "",
            "Every other KEY=VALUE is a config override as for the sweep; a swept key (prey_mass=3,4.5)",
            "makes the objective average over those grid points.",
            "",
            "example:",
            f"  {PROG} prey_mass=4.5 recruit=on objective=time popsize=16 trials=20 generations=30 \\",
            "      search='{controller.prepare.alpha_behind_deg:[20,60], "
            "controller.recruitment.wait_timeout_s:[5,60]}'",
            "then: python -m swarmvec.sweep $(sed 's/: /=/' OUT/best.yaml) prey_mass=4.5 recruit=on",
        ]
    )


def parse_args(argv: list[str]) -> tuple[list[str], dict]:
    """(config overrides, optimiser settings) of the command line; ConfigError for mistakes."""
    overrides, given = [], {}
    for a in argv:
        if a.startswith("-"):
            raise ConfigError(
                f"{a}: unknown option; the options are -h/--help and --version (settings are KEY=VALUE, "
                "e.g. popsize=16)"
            )
        key, eq, value = a.partition("=")
        if key in _OPT_KEYS:
            if not eq:
                raise ConfigError(f"{a}: give {key}=VALUE")
            given[key] = _setting(key, value)
        elif key.lstrip("+~") in RUN_KEYS:
            raise ConfigError(
                f"{a}: {key} is not a setting of the optimiser (its settings: {', '.join(sorted(_OPT_KEYS))})"
            )
        else:
            overrides.append(a)
    return overrides, given


def _setting(key: str, v: str):
    w = v.strip()
    if key in _INT_KEYS:
        if w.lower() == "null" and key == "popsize":
            return None
        try:
            return int(w)
        except ValueError:
            raise ConfigError(f"{key}={v}: must be a whole number") from None
    if key == "sigma0":
        try:
            return float(w)
        except ValueError:
            raise ConfigError(f"{key}={v}: must be a number in (0, 1]") from None
    if key in ("quiet", "noise"):
        words = {
            "true": True,
            "on": True,
            "yes": True,
            "1": True,
            "false": False,
            "off": False,
            "no": False,
            "0": False,
        }
        if w.lower() not in words:
            raise ConfigError(f"{key}={v}: must be true or false")
        return words[w.lower()]
    if key in ("out", "targets"):
        if not w:  # an unset shell variable, say: not the default, which null asks for
            what = "a directory, or out=null for a new one under results/"
            if key == "targets":
                what = "a YAML file, or targets=null for the thesis's tables"
            raise ConfigError(f"{key}={v}: empty; give {what}")
        return None if w.lower() in ("null", "none") else w
    return w


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if "-h" in argv or "--help" in argv:
        print(help_text())
        return 0
    if "--version" in argv:
        from .about import show

        return show()
    from .sweep import EXIT_BUSY, _signals, default_out

    try:
        overrides, given = parse_args(argv)
        unique = given.get("out") is None
        out = given.pop("out", None) or str(default_out()).replace("sweep-", "optimize-")
        quiet = given.pop("quiet", False)
        with _signals():
            res = optimize(overrides, quiet=quiet, out=out, unique_out=unique, argv=[PROG, *argv], **given)
    except ConfigError as e:
        print(error_line(PROG, e), file=sys.stderr)
        return 2
    except OutInUse as e:  # another run holds out, or the directory it lies in
        print(error_line(PROG, e), file=sys.stderr)
        return EXIT_BUSY
    except ImportError as e:
        print(error_line(PROG, e), file=sys.stderr)
        return 1
    except KeyboardInterrupt as e:
        signum = int(getattr(e, "signum", 2))
        name = "SIGTERM" if signum == 15 else "interrupted"
        where = getattr(e, "out", None)
        if where is None:
            msg = f"{name}; nothing written"
        else:
            again = "the same command" if not unique else f"the same command with out={where}"
            msg = f"{name}; {e.done} of {e.total} generations are saved in {where}; run {again} to resume"
        _say(msg)
        return 128 + signum
    print(O.format_compare(res.validation, res.manifest["objective"]))
    print(f"\nrecommended: {' '.join(res.best_overrides)}\nresults in {res.out}")
    return 0


class _CallableModule(types.ModuleType):
    """`swarmvec.optimize(...)` calls optimize() whether the name is bound to this module
    (after `import swarmvec.optimize`) or looked up lazily from the package."""

    def __call__(self, *args, **kwargs) -> OptimizeResult:
        return optimize(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule

if __name__ == "__main__":
    sys.exit(main())
