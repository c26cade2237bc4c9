"""Study: calibrate the behaviour constants to the thesis's Tables 4.3/4.4 (objective=fit).

    python experiments/study_calibrate.py                    # full size, into results/study_calibrate
    python experiments/study_calibrate.py --size reduced     # a few minutes: checks the pipeline
    python experiments/study_calibrate.py --size timing      # one full-size generation

CMA-ES (swarmvec.optimize, objective=fit) searches the behaviour constants the thesis does
not give (the walk's persistence, the alpha windows of Fig. 3.3, the free-spot test, the
slide towards alpha = 0, the recruitment wait), and the motor's winding resistance, which
sets a robot's stall push, over the thesis grid prey_mass=3,4.5 x recruit=on,off,
minimising the discrepancy D from the thesis's mean and sd of transport time and path
length and its success counts (swarmvec.objectives: a sum of squared standardised
differences, the thesis's sd/sqrt(n) and binomial sd as the scales), from START (the
previous fit's constants). No straightness bound (see `targets`). The body and the other
motor constants are physical choices, not fitted; the resistance is searched only where one
robot cannot move either prey and the 4.5 kg prey needs three (conf/robot): nothing else
pins it, and it sets how much the heavy prey slows the team. The start, the recommendation
(CMA-ES's mean) and the best candidate sampled are then compared on held-out seeds, and each
is checked against the acceptance bands of experiments/calibrate.py.

This is how the simulator is re-calibrated after a change to its physics: run this, check
the bands and the validation, then write the chosen values into conf/ with a comment
naming this study, and confirm with `python experiments/fidelity.py`. The rule: of the
three validated (start, recommendation, best sample), those holding every band on the
held-out trials, the one with the lowest held-out discrepancy. conf/controller/thesis.yaml
holds the committed run's (experiments/studies/calibrate) recommendation by that rule.

Writes OUT/ (a swarmvec.optimize directory: generations.parquet, best.yaml (the
recommendation), validation.csv/.txt, validation_trials.parquet, convergence.png,
optimize.json: its "result" holds the recommendation, the best sample and the start) and
OUT/summary.txt (the validation, the band checks, the recommended overrides). Interrupted,
the same command resumes where it stopped.

Full size: popsize 10, 50 trials per candidate and point (twice the thesis's 25 per
strategy: at 25 the standard error of a point's mean path, about 0.28 m, exceeds the
thesis's own, 0.14-0.31 m, by which the discrepancy scales it), 16 generations from a
step of 0.12 of each key's range, 100 held-out trials per point: 11 candidates x 4 points
x 50 = 2,200 trials per generation. The committed run took 17 min on the 2-core
development machine (median 64 s per generation, 2026-12-16).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from swarmvec import objectives as O

sys.path.insert(0, str(Path(__file__).resolve().parent))
import calibrate  # noqa: E402  (experiments/calibrate.py: the acceptance bands)
import studies  # noqa: E402

GRID = ["prey_mass=3,4.5", "recruit=on,off"]
SEARCH = {
    "controller.walk.turn_rate_hz": [0.05, 0.8],  # search persistence
    "controller.walk.turn_sigma_deg": [20, 90],
    "controller.prepare.alpha_behind_deg": [15, 70],  # behind the prey (Fig. 3.3a)
    "controller.prepare.free_dist_m": [0.4, 0.9],  # a free spot (Fig. 3.3b)
    "controller.prepare.free_angle_deg": [20, 70],
    "controller.transport.alpha_realign_deg": [40, 120],  # give up pushing
    "controller.transport.slide_gain": [0.0, 0.6],  # slide round the rim towards alpha = 0
    "controller.recruitment.wait_timeout_s": [5, 40],  # a lone robot waits this long
    # the motor winding sets the stall push (23.5 N at 24.5 ohm, inversely): 23.5-30 ohm is
    # 24.5-19.2 N, inside the (17.7, 26.5) N that keeps thesis 3.3.3's facts (one robot moves
    # neither prey, the 4.5 kg prey needs three); nothing but the heavy-to-light time ratio
    # of Table 4.4 pins it (n F(v) = mu m g: the weaker the push, the more the mass slows)
    "robot.motor.resistance_ohm": [23.5, 30.0],
}


# the search starts from the previous fit (conf/ before this one: the best sample of a run of
# 8 candidates x 25 trials x 12 generations, whose held-out 4.5 kg paths, 12.55-12.60 m, were
# 4-5 of the thesis's standard errors short of Table 4.3; experiments/fidelity_report.txt)
START = [
    "controller.walk.turn_rate_hz=0.136",
    "controller.walk.turn_sigma_deg=36.3",
    "controller.prepare.alpha_behind_deg=51.4",
    "controller.prepare.free_dist_m=0.525",
    "controller.prepare.free_angle_deg=38.5",
    "controller.transport.alpha_realign_deg=86.6",
    "controller.transport.slide_gain=0.0004",
    "controller.recruitment.wait_timeout_s=36.9",
    "robot.motor.resistance_ohm=25.8",
]


def targets(trials: int) -> list[dict]:
    """The thesis's Tables 4.3 and 4.4 (path length and transport time, mean and sd) and its
    success counts, per point. No straightness bound: the thesis's 13.1-13.4 m paths are
    1.5 m longer than the straight line, and in this physics, as in the thesis's own (the
    engine before issue 9's contact solver, with the thesis's creep), every controller that
    makes them does so by a bow that brings the prey to a wall in most trials; a bound of
    10 % on that (a previous fit) forced 11.4-11.6 m paths, four to nine standard errors
    from Table 4.3. experiments/fidelity.py reports the straightness all the same."""
    return O.thesis_targets()


SIZES = {
    "full": dict(popsize=10, trials=50, generations=16, validation_trials=100, sigma0=0.12),
    "reduced": dict(popsize=4, trials=3, generations=2, validation_trials=6),
    # one full-size generation, to time it
    "timing": dict(popsize=10, trials=25, generations=1, validation_trials=2),
}


def bands(res) -> list[str]:
    """experiments/calibrate.py's band check of each candidate's held-out trials."""
    vt = res.validation_trials
    labels = {
        j: dict(kv.split("=") for kv in p["label"].split()) for j, p in enumerate(res.manifest["points"])
    }
    lines = []
    for cand, t in vt.groupby("candidate", sort=False):
        t = t.copy()
        t["prey_mass"] = [float(labels[j]["prey_mass"]) for j in t["grid_point"]]
        t["recruit"] = [labels[j]["recruit"] == "true" for j in t["grid_point"]]
        bad = calibrate.check(t)
        lines.append(f"  {cand:<12} bands: {'all hold' if not bad else 'FAIL: ' + '; '.join(bad)}")
    return lines


def run(out: Path, size: str, seed: int, quiet: bool) -> str:
    t0 = time.perf_counter()
    res = studies.optimize_or_load(  # a rerun after an interruption: keeps what is done
        GRID + START,
        out,
        search=SEARCH,
        objective="fit",
        seed=seed,
        quiet=quiet,
        targets=targets(SIZES[size]["trials"]),
        **SIZES[size],
    )
    wall = res.manifest["generation_wall_s"]
    lines = [
        f"study_calibrate: size={size} seed={seed} ({SIZES[size]})",
        f"{len(wall)} generations, median {sorted(wall)[len(wall) // 2]:.1f} s per generation, "
        f"{time.perf_counter() - t0:.0f} s in this call",
        "",
        O.format_compare(res.validation, "fit"),
        "",
        "Acceptance bands (experiments/calibrate.py) on the held-out trials:",
        *bands(res),
        "",
        "recommended: " + " ".join(res.best_overrides),
        f"  python experiments/calibrate.py --seeds 0 1 2 $(sed 's/: /=/' {out}/best.yaml)",
    ]
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(studies.main("study_calibrate", __doc__, SIZES, run))
