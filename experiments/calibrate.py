"""Calibration check: the thesis grid (prey_mass 3, 4.5 x recruit on, off), 50 trials
per point, for several master seeds, set beside the thesis's Tables 4.3/4.4 and
checked against the acceptance bands of docs/validation.md.

    python experiments/calibrate.py [--seeds 0 1 2] [--trials 50] [override ...]

Exits 1 if any band fails for any seed. The constants in conf/ were tuned with this
(and experiments/quick.py for single looks), once for all seeds, never per seed.
"""

from __future__ import annotations

import sys

import swarmvec
from swarmvec import analysis, cli
from swarmvec.errors import ConfigError

THESIS = analysis.THESIS  # thesis Tables 4.3, 4.4, keyed by (prey mass, recruit)
BANDS = {3.0: dict(success=0.90, time=(150, 210)), 4.5: dict(success=0.80, time=(280, 380))}


def check(trials) -> list[str]:
    """Band failures of one sweep's trials table (empty if all hold)."""
    bad = []
    ok = trials[trials.success]
    means = {}
    for m, band in BANDS.items():
        sel = trials[trials.prey_mass == m]
        rate = sel.success.mean()
        if rate < band["success"]:
            bad.append(f"{m} kg: success {rate:.0%} < {band['success']:.0%}")
        for rec in (True, False):
            t = ok[(ok.prey_mass == m) & (ok.recruit == rec)]
            means[m, rec] = t.transport_time_s.mean()
            lo, hi = band["time"]
            if not lo <= means[m, rec] <= hi:
                bad.append(f"{m} kg recruit={rec}: mean time {means[m, rec]:.1f} s not in [{lo}, {hi}]")
            eff = t.path_efficiency.mean()
            if not 1.10 <= eff <= 1.25:
                bad.append(f"{m} kg recruit={rec}: path efficiency {eff:.3f} not in [1.10, 1.25]")
    for rec in (True, False):
        r = means[4.5, rec] / means[3.0, rec]
        if r < 1.4:
            bad.append(f"recruit={rec}: heavy/light time ratio {r:.2f} < 1.4")
    return bad


def table(trials) -> str:
    rows = []
    for (m, rec), th in THESIS.items():
        sel = trials[(trials.prey_mass == m) & (trials.recruit == rec)]
        ok = sel[sel.success]
        t = ok.transport_time_s
        rows.append(
            f"{m:>4} kg {'with' if rec else 'w/o':>4} recruit | "
            f"{sel.success.sum():>2}/{len(sel)} | "
            f"path {ok.path_length_m.mean():6.2f} ± {ok.path_length_m.std():4.2f} "
            f"(thesis {th['path_length_mean_m']:.2f} ± {th['path_length_sd_m']:.2f}) | "
            f"eff {ok.path_efficiency.mean():.3f} ({th['path_efficiency']:.3f}) | "
            f"time {t.mean():5.1f} ± {t.std():4.1f} [{t.min():5.1f}, {t.max():5.1f}] "
            f"(thesis {th['transport_time_mean_s']:.1f} ± {th['transport_time_sd_s']:.1f} "
            f"[{th['transport_time_min_s']:.1f}, {th['transport_time_max_s']:.1f}])"
        )
    return "\n".join(rows)


def main(argv=None) -> int:
    ap = cli.ScriptParser(__file__, description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=cli.SEED, nargs="+", default=[0, 1, 2])
    ap.add_argument("--trials", type=cli.whole(1), default=50)
    ap.add_argument("overrides", nargs="*")
    a = ap.parse_args(argv)
    failed = False
    for seed in a.seeds:
        try:
            trials, _ = swarmvec.run(
                overrides=["prey_mass=3,4.5", "recruit=on,off"] + a.overrides,
                trials=a.trials,
                seed=seed,
                out=None,
                quiet=True,
            )
        except ConfigError as e:  # an override the simulator refuses, before any trial runs
            return ap.fail(e)
        bad = check(trials)
        print(f"== master seed {seed}: {'all bands hold' if not bad else 'FAILS: ' + '; '.join(bad)}")
        print(table(trials))
        failed |= bool(bad)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
