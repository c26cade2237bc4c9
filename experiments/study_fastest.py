"""Study: the fastest thesis controller for the 4.5 kg prey, with and without recruitment.

    python experiments/study_fastest.py                      # full size, into results/study_fastest
    python experiments/study_fastest.py --size medium --out experiments/studies/fastest
                                                             # the committed study (~1 h here)
    python experiments/study_fastest.py --size reduced       # a few minutes: checks the pipeline
    python experiments/study_fastest.py --size timing        # one full-size generation each

For each of recruit=on and recruit=off, CMA-ES (swarmvec.optimize, objective=time: the mean
transport time with a failure counted as its 450 s time limit) searches the controller's
behaviour constants below, starting from the thesis defaults in conf/, and then compares
the recommended controller with the defaults (and with the best-scored sample) on held-out
seeds never used in the search, with 95 % confidence intervals and the difference paired
by seed.

Writes OUT/recruit-on/ and OUT/recruit-off/ (each a swarmvec.optimize directory:
generations.parquet, best.yaml, validation.csv/.txt, validation_trials.parquet,
convergence.png, optimize.json) and OUT/summary.txt (both validations, the recommended
overrides, wall times). Interrupted, the same command resumes where it stopped.

Full size: popsize 12, 20 trials per candidate, 25 generations, 200 held-out trials:
13 candidates (12 + the mean) x 20 = 260 trials of the 4.5 kg prey per generation. One
full-size generation measured on the 2-core development machine (physics of commit
3003117, recruit=on): 182 s of wall time with a load average of 8-9 from other jobs, 64 s
of CPU time; so ~35 s per generation on an idle 2-core machine (CPU time / 2), ~15 min per
strategy and ~35 min for the study with the validations; ~2.5 h at the load measured.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import studies

from swarmvec import objectives as O

# behaviour constants of the thesis controller (chapter 3) that set how fast a team forms
# and pushes; bounds: physically sensible ranges around conf/'s values
SEARCH = {
    "controller.walk.turn_rate_hz": [0.05, 1.0],  # search persistence: mean run 1-20 s
    "controller.walk.turn_sigma_deg": [10, 90],
    "controller.prepare.circle_speed": [0.3, 1.0],  # circling the prey
    "controller.prepare.alpha_behind_deg": [15, 80],  # |alpha| under this: behind the prey
    "controller.prepare.free_dist_m": [0.45, 0.9],  # a spot is free (Fig. 3.3b)
    "controller.transport.alpha_realign_deg": [60, 120],
}
RECRUIT_ONLY = {
    "controller.recruitment.wait_timeout_s": [5, 60],
    "controller.recruitment.out_timeout_s": [5, 60],
}
SIZES = {
    "full": dict(popsize=12, trials=20, generations=25, validation_trials=200),
    # what experiments/studies/fastest/ holds: a third of the full study's evaluations
    "medium": dict(popsize=8, trials=16, generations=10, validation_trials=100),
    "reduced": dict(popsize=6, trials=5, generations=2, validation_trials=10),
    # one full-size generation, to time it
    "timing": dict(popsize=12, trials=20, generations=1, validation_trials=2),
}


def run(out: Path, size: str, seed: int, quiet: bool) -> str:
    out.mkdir(parents=True, exist_ok=True)
    lines = [f"study_fastest: size={size} seed={seed} ({SIZES[size]})", ""]
    for recruit in ("on", "off"):
        space = {**SEARCH, **(RECRUIT_ONLY if recruit == "on" else {})}
        t0 = time.perf_counter()
        where = out / f"recruit-{recruit}"
        res = studies.optimize_or_load(  # a rerun after an interruption: keeps what is done
            ["prey_mass=4.5", f"recruit={recruit}"],
            where,
            search=space,
            objective="time",
            seed=seed,
            quiet=quiet,
            **SIZES[size],
        )
        wall = res.manifest["generation_wall_s"]
        median = sorted(wall)[len(wall) // 2]
        lines += [
            f"== recruit={recruit}: {len(wall)} generations, median {median:.1f} s per "
            f"generation, {time.perf_counter() - t0:.0f} s in this call",
            O.format_compare(res.validation, "time"),
            "recommended: " + " ".join(res.best_overrides),
            f"  python -m swarmvec.sweep $(sed 's/: /=/' {out}/recruit-{recruit}/best.yaml) "
            f"prey_mass=4.5 recruit={recruit}",
            "",
        ]
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(studies.main("study_fastest", __doc__, SIZES, run))
