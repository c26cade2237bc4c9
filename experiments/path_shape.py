"""The shape of the prey's path: one smooth bow, or a straight path made long by wiggle?

    python experiments/path_shape.py [--trials 50] [--seed 2001] [--rev REV ...] [--set KEY=V ...]
                                     [--out FILE]

Runs the default sweep (`python -m swarmvec.sweep prey_mass=3,4.5 recruit=on,off`) as a
command from this checkout and from each git revision REV (extracted with
swarmvec.revision.tree; e.g. 3003117, the engine before issue 9's contact solver, with the
thesis's impulse passes: restitution 0.5, five passes, eq. 2.7 after them), and for each
grid point's successful trials prints (with --set, this checkout once more with those
overrides, e.g. `--set sim.restitution_threshold_mps=0`: robots rebound from the prey at
any approach speed, as the thesis's literal impulse rule):

  path       the prey's path summed every step (trials.parquet: the thesis's measure, which
             saves the centroid "at each time step", thesis 4.3.3)
  0.1 s, 1 s, 5 s   the path through the trajectory's samples taken that far apart
  wiggle     (path - 1 s path) / path: the share of the length made by motion on scales
             under a second (hammering, zig-zag)
  dev        the median of each trial's largest distance from the straight start-nest line
  wall       the share of trials whose prey's rim comes within 1 cm of a wall
  bow        the height a single smooth bow (a parabola) needs for the mean path: the
             parabola over L whose arc length is the path (about L + 8 h^2 / (3 L)), L the
             straight distance less the arrival radius

If the thesis's "almost straight" paths (Fig. 4.1) and its 13 m paths (Table 4.3) were both to
hold, the wiggle would have to make up the difference; the table says whether it does.
The seed is a tuning seed (never one of the fidelity report's 101-110).

A run that fails (its sweep, the extraction of a revision, the reading of its results) is one
line naming the run and what failed, nothing printed or written; the exit code is the sweep's
own (`python -m swarmvec.sweep --help`: 2 its arguments refused, 74 its results not written,
128 + N killed by signal N), else 1; interrupted, 130.
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

ROOT = Path(__file__).resolve().parent.parent
GRID = ["prey_mass=3,4.5", "recruit=on,off"]
WALL_TOUCH_M = 0.01  # as columns.WALL_TOUCH_M


def sweep(root: Path, out: Path, trials: int, seed: int, extra: tuple = ()) -> None:
    """The default sweep (and the overrides `extra`) as a command with `root` (a checkout or a
    revision tree) on the path."""
    import numba

    from swarmvec.bench_job import _command

    args = [*GRID, *extra, f"trials={trials}", f"seed={seed}", "quiet=true"]
    _command(args, out, numba.config.NUMBA_NUM_THREADS, root, "path_shape")


def shape(out: Path) -> pd.DataFrame:
    """One row per trial: whether it succeeded and, if it did, the path at each scale, the line
    deviation and the wall touch (NaN for a trial that did not: it has no path to the nest)."""
    cfg = yaml.safe_load((out / "config.yaml").read_text())
    arena, radius = cfg["arena"], cfg["prey"]["radius_m"]
    nest = np.array([arena["nest_x_m"], arena["nest_y_m"]])
    trials = pd.read_parquet(out / "trials.parquet").set_index(["point", "trial"])
    traj = pd.read_parquet(out / "trajectories.parquet", columns=["point", "trial", "prey_x", "prey_y"])
    rows = []
    for key, g in traj.groupby(["point", "trial"], sort=True):
        t = trials.loc[key]
        point = {"prey_mass": t["prey_mass"], "recruit": bool(t["recruit"]), "success": bool(t["success"])}
        if not point["success"]:
            rows.append(point)
            continue
        xy = g[["prey_x", "prey_y"]].to_numpy()
        line = (nest - xy[0]) / np.linalg.norm(nest - xy[0])
        rel = xy - xy[0]
        gap = np.minimum.reduce(
            [xy[:, 0], arena["width_m"] - xy[:, 0], xy[:, 1], arena["height_m"] - xy[:, 1]]
        )
        rows.append(
            {
                **point,
                "straight_m": np.linalg.norm(nest - xy[0]) - cfg["sim"]["success_dist_m"],
                "path": t["path_length_m"],
                **{
                    f"p{name}": np.linalg.norm(np.diff(xy[::k], axis=0), axis=1).sum()
                    for name, k in (("0.1", 1), ("1", 10), ("5", 50))
                },
                "dev": np.abs(rel[:, 0] * line[1] - rel[:, 1] * line[0]).max(),
                "wall": (gap - radius).min() < WALL_TOUCH_M,
            }
        )
    return pd.DataFrame(rows)


def table(label: str, df: pd.DataFrame) -> str:
    from fidelity import bow_needed_m  # beside this script (it imports swarmvec)

    head = (
        f"{label}\n{'point':<20}{'n':>4}{'path m':>9}{'0.1 s':>8}{'1 s':>8}{'5 s':>8}"
        f"{'wiggle':>8}{'dev m':>7}{'wall':>6}{'bow m':>7}"
    )
    if df.empty or not df["success"].any():
        return f"{label}\n  no trial succeeded at any point: no path to measure"
    lines = [head]
    for (mass, rec), g in df.groupby(["prey_mass", "recruit"]):
        name = f"{mass:g} kg " + ("recruit" if rec else "no recruit")
        g = g[g["success"]]  # the path of a trial that never reached the nest is not a path to it
        if g.empty:
            lines.append(f"{name:<20}{0:>4}  no trial succeeded: no path to measure")
            continue
        L, path = g["straight_m"].mean(), g["path"].mean()
        bow = bow_needed_m(path, L)
        lines.append(
            f"{name:<20}{len(g):>4}{path:>9.2f}"
            f"{g['p0.1'].mean():>8.2f}{g['p1'].mean():>8.2f}{g['p5'].mean():>8.2f}"
            f"{(g['path'] - g['p1']).mean() / path:>8.3f}{g['dev'].median():>7.2f}"
            f"{g['wall'].mean():>6.2f}{bow:>7.2f}"
        )
    return "\n".join(lines)


def main(argv=None) -> int:
    sys.path.insert(0, str(ROOT))
    from swarmvec import api, cli, io, revision
    from swarmvec.errors import ConfigError, command_name

    ap = cli.ScriptParser(__file__, description=__doc__.split("\n\n")[0])
    ap.add_argument("--trials", type=cli.whole(1), default=50)
    ap.add_argument("--seed", type=cli.SEED, default=2001)
    ap.add_argument("--rev", action="append", default=[], help="a git revision to run beside this checkout")
    ap.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=V",
        help="run this checkout once more with these overrides (repeatable: all in one run)",
    )
    ap.add_argument("--out", type=cli.out_file, help="also write the tables to this file")
    a = ap.parse_args(argv)
    try:  # the arguments checked before the first sweep: --set's overrides, the revisions
        api.plan_of([*GRID, *a.set])
        shas = {rev: revision.resolve(rev) for rev in ["HEAD", *a.rev]}
    except ConfigError as e:
        return ap.fail(f"--set {' '.join(a.set)}: {e}")
    except revision.RevisionError as e:
        return ap.fail(f"--rev: {e}")
    here = f"this checkout ({shas['HEAD'][:10]})"
    runs = [(here, None, ())]  # (label, revision or None for this checkout, overrides)
    if a.set:
        runs.append((f"{here} with {' '.join(a.set)}", None, tuple(a.set)))
    runs += [(f"{rev} ({shas[rev][:10]})", rev, ()) for rev in a.rev]
    cmd = f"python experiments/path_shape.py --trials {a.trials} --seed {a.seed}" + "".join(
        [f" --rev {r}" for r in a.rev] + [f" --set {o}" for o in a.set]
    )
    parts = [f"# {cmd}", f"# {' '.join(GRID)}, {a.trials} trials per point, master seed {a.seed}"]
    label = "its temporary directory"
    try:  # a run that fails is one line naming it; nothing is printed or written
        with tempfile.TemporaryDirectory(prefix="swarmvec-path-shape-") as tmp:
            for i, (label, rev, extra) in enumerate(runs):
                out = Path(tmp) / f"run{i}"
                sweep(ROOT if rev is None else revision.tree(rev), out, a.trials, a.seed, extra)
                parts.append(table(label, shape(out)))
    except KeyboardInterrupt:
        print(f"{command_name(ap.prog)}: interrupted; nothing written", file=sys.stderr)
        return 130
    except Exception as e:
        return ap.fail(*failure(label, e))
    text = "\n\n".join(parts) + "\n"
    print(text, end="")
    if a.out:
        try:
            io.write_text(text, a.out)
        except OSError as e:
            return ap.fail(f"--out {a.out}: cannot write it ({e.strerror or e}); the tables are above", 74)
    return 0


def failure(label: str, e: Exception) -> tuple[str, int]:
    """What failed in the run of `label` (this checkout, a revision), said in one line, and
    the script's exit code: the sweep's own (sweep --help: 2 its arguments refused, 74 its
    results not written, 70 a bug, ...; 128 + N killed by signal N), else 1."""
    from swarmvec.bench_job import CommandFailed, ended
    from swarmvec.revision import RevisionError

    if isinstance(e, CommandFailed):
        rc = e.returncode if e.returncode > 0 else 128 - e.returncode
        return f"the sweep of {label} {ended(e.returncode, e.stderr)}", rc
    if isinstance(e, subprocess.TimeoutExpired):
        return f"the sweep of {label} ran longer than {e.timeout:g} s and was stopped", 1
    if isinstance(e, RevisionError):
        return f"the run of {label}: {e}", 1
    if isinstance(e, OSError):
        return f"the run of {label}: {e.strerror or type(e).__name__}: {e.filename or e}", 1
    return f"reading the results of {label}: {type(e).__name__}: {e}", 1


if __name__ == "__main__":
    sys.exit(main())
