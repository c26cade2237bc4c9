"""The physics cross-check as one table: every scenario of tests/test_crosscheck.py run in
swarmvec (its physics step) and in pymunk (Chipmunk2D), beside the closed form, with
swarmvec's error and the tolerance the tests hold it to; then whole engine trials of the
teams too weak to move the prey.

    python experiments/crosscheck.py [--trials 50] [--seed 0]

experiments/crosscheck_before.txt is its output on the physics before issue 9's solver.
Lengths are shown in mm. "issue" quotes the figure issue 9 reported for the same scenario.
Exits 0 whatever the verdicts: it measures; the tests judge.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

import pymunk  # noqa: E402
import pymunk_ref  # noqa: E402
import xcheck_harness as H  # noqa: E402
import xcheck_scenarios as S  # noqa: E402

from swarmvec import cli  # noqa: E402

# what issue 9 reported for these checks (on the physics of commit 3003117)
ISSUE = {
    "0.5 mu m g on the prey via the pusher, 3 s: prey displacement": "29 mm",
    "0.8 mu m g on the prey via the pusher, 3 s: prey displacement": "47 mm",
    "0.95 mu m g on the prey via the pusher, 3 s: prey displacement": "55 mm",
    "column of 1 vs 3 kg: prey displacement (n F(0) < mu m g)": "118 mm",
    "column of 2 vs 4.5 kg: prey displacement (n F(0) < mu m g)": "344 mm",
    "column of 2 vs 3 kg: steady prey speed": "0.070 (ref 0.097)",
    "column of 3 vs 3 kg: steady prey speed": "0.184 (ref 0.210)",
    "column of 3 vs 4.5 kg: steady prey speed": "0.066 (ref 0.097)",
}
ISSUE_TRIALS = {(1, 3.0): "4.6 m in 300 s", (2, 4.5): "5.9 m in 450 s"}
SHOWN = {"m": (1e3, "mm")}


def _fmt(v, scale=1.0) -> str:
    return "-" if v is None else f"{v * scale:.6g}"


def check_table() -> list[str]:
    head = (
        f"{'scenario: quantity':<72} {'unit':>6} {'swarmvec':>11} {'pymunk':>11} {'closed':>11} "
        f"{'sv-closed':>11} {'sv-pymunk':>11}  {'tolerance':<26} {'verdict':<15} issue"
    )
    rows = [head, "-" * len(head)]
    for c in S.CHECKS:
        scale, unit = SHOWN.get(c.unit, (1.0, c.unit))
        sv, pm = S.value(c, "swarmvec"), S.value(c, "pymunk")
        bad = []
        if c.closed is not None and not c.meets_closed_form(sv):
            bad.append("closed")
        if not c.is_bound and not c.meets_reference(sv, pm):
            bad.append("ref")
        if c.closed is not None and not c.meets_closed_form(pm):
            bad.append("REF-WRONG")  # the reference itself misses the closed form
        if c.is_bound:
            tol = f"<= {_fmt(c.tol.bound(0.0), scale)}"
        else:
            tol = "; ".join(
                t
                for t in (
                    f"closed {c.tol.text(scale)}" if c.closed is not None else "",
                    f"ref {c.ref_tol.text(scale)}",
                )
                if t
            )
        rows.append(
            f"{c.id:<72} {unit:>6} {_fmt(sv, scale):>11} {_fmt(pm, scale):>11} "
            f"{_fmt(c.closed, scale):>11} "
            f"{_fmt(None if c.closed is None else sv - c.closed, scale):>11} "
            f"{_fmt(None if c.is_bound else sv - pm, scale):>11}  {tol:<26} "
            f"{'FAIL ' + ','.join(bad) if bad else 'ok':<15} {ISSUE.get(c.id, '')}"
        )
    return rows


def convergence() -> str:
    """The largest change of any pymunk figure when rerun with 4x the solver iterations."""
    worst, where = 0.0, ""
    runs = {}
    for c in S.CHECKS:
        w = S.WORLDS[c.scenario]
        if c.scenario not in runs:
            runs[c.scenario] = pymunk_ref.run(w, iterations=4 * pymunk_ref.ITERATIONS)
        d = abs(float(c.measure(w, runs[c.scenario])) - S.value(c, "pymunk"))
        scale, unit = SHOWN.get(c.unit, (1.0, c.unit))
        if d * scale > worst:
            worst, where = d * scale, f"{d * scale:.2g} {unit} ({c.id})"
    return (
        f"pymunk at {4 * pymunk_ref.ITERATIONS} instead of {pymunk_ref.ITERATIONS} iterations: "
        f"largest change {where or '0'}"
    )


def trial_table(trials: int, seed: int) -> list[str]:
    rows = [
        f"whole engine trials, {trials} per row, master seed {seed}: the prey's largest distance "
        f"from its start and its path length (m)",
        f"{'team':<22} {'n F(0)':>7} {'mu m g':>7} {'recruit':>7} {'far mean':>9} {'far max':>8} "
        f"{'path mean':>9} {'path med':>9} {'path max':>9}  issue",
    ]
    for n, mass in S.weak_teams():
        cfg = S.config((f"prey_mass={mass:g}",))
        for rec in ("true", "false"):
            tr, tj = H.whole_trials([f"n_robots={n}", f"prey_mass={mass:g}", f"recruit={rec}"], trials, seed)
            far = S.max_displacement(tj)
            path = tr["path_length_m"].to_numpy()
            rows.append(
                f"{f'{n} robot(s) vs {mass:g} kg':<22} {n * S.stall_push(cfg):7.1f} "
                f"{S.friction_force(cfg):7.1f} {rec:>7} {far.mean():9.3f} {far.max():8.3f} "
                f"{path.mean():9.3f} {np.median(path):9.3f} {path.max():9.3f}  "
                f"{ISSUE_TRIALS.get((n, mass), '') if rec == 'true' else ''}"
            )
    return rows


def main(argv=None) -> int:
    ap = cli.ScriptParser(__file__, description=__doc__.split("\n\n")[0])
    ap.add_argument("--trials", type=cli.whole(1), default=50, help="whole trials per team (default 50)")
    ap.add_argument("--seed", type=cli.SEED, default=0, help="master seed of the whole trials")
    a = ap.parse_args(argv)
    try:
        commit = subprocess.run(
            ["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"],
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        commit = "unknown"
    print(
        f"# python experiments/crosscheck.py --trials {a.trials} --seed {a.seed}   "
        f"(swarmvec at {commit}; pymunk {pymunk.version}, Chipmunk {pymunk.chipmunk_version}; "
        f"{pymunk_ref.ITERATIONS} iterations, slop {pymunk_ref.SLOP_M * 1e3:g} mm)"
    )
    print("\n".join(check_table()))
    print(convergence())
    print()
    print("\n".join(trial_table(a.trials, a.seed)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
