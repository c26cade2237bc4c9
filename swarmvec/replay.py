"""An animated replay of one trial from robots.parquet (a sweep run with record=robots).

    python -m swarmvec.replay OUT --trial K [--point P] [--fps 20] [--max-frames 300] [--gif PATH]

writes OUT/replay-point{P}-trial{K}.gif (matplotlib's PillowWriter).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from matplotlib.animation import FuncAnimation, PillowWriter

from .analysis import load, load_manifest, load_robots
from .io import ResultsError, table_path
from .plots import draw_arena, draw_prey, draw_robots, figure

PROG = "python -m swarmvec.replay"


def replay(out: str | Path, trial: int, point: int = 0, fps: int = 20, max_frames: int = 300,
           gif: str | Path | None = None) -> Path:
    """Write the GIF of trial `trial` of grid point `point`; returns its path."""
    out = Path(out)
    if not table_path(out, "robots").exists():
        manifest = load_manifest(out) if (out / "manifest.json").exists() else {}
        hint = manifest.get("rerun", "python -m swarmvec.sweep ...")
        raise ResultsError(f"{out}: no robots.parquet (the run did not record robots); re-run it "
                           f"with record=robots, e.g.: {hint} record=robots")
    rob = load_robots(out)
    _, traj = load(out)
    manifest = load_manifest(out)
    n_points = len(manifest["points"])
    if not 0 <= point < n_points:
        raise ResultsError(f"--point {point}: the run has grid points 0..{n_points - 1}")
    rob = rob[(rob["point"] == point) & (rob["trial"] == trial)]
    if rob.empty:
        raise ResultsError(f"--trial {trial}: no such trial at point {point}; the run has "
                           f"trials 0..{manifest['trials_per_point'] - 1}")
    prey = traj[(traj["point"] == point) & (traj["trial"] == trial)].set_index("t_s")
    cfg = manifest["points"][point]["config"]
    times = np.sort(rob["t_s"].unique())
    stride = max(1, int(np.ceil(len(times) / max_frames)))
    frames = times[::stride]
    if frames[-1] != times[-1]:
        frames = np.r_[frames, times[-1]]     # always show how it ended
    by_t = {t: g for t, g in rob.groupby("t_s")}

    fig = figure(figsize=(7, 5.2))
    ax = fig.subplots()
    draw_arena(ax, cfg)
    trail, = ax.plot([], [], color="goldenrod", lw=1)
    title = ax.set_title("")
    dynamic: list = []

    def draw(t):
        for a in dynamic:
            a.remove()
        dynamic.clear()
        px, py = prey.at[t, "prey_x"], prey.at[t, "prey_y"]
        seen = prey.loc[:t]
        trail.set_data(seen["prey_x"], seen["prey_y"])
        dynamic.append(draw_prey(ax, cfg, px, py))
        dynamic.extend(draw_robots(ax, cfg, by_t[t]))
        counts = by_t[t]["state"].value_counts()
        title.set_text(f"point {point}, trial {trial}: t = {t:6.1f} s   " +
                       " ".join(f"{s}:{n}" for s, n in counts.items()))
        return [trail, title, *dynamic]

    dest = Path(gif) if gif is not None else out / f"replay-point{point}-trial{trial}.gif"
    tmp = dest.with_name(f".{dest.name}.tmp.gif")
    anim = FuncAnimation(fig, draw, frames=frames, blit=False)
    try:
        anim.save(tmp, writer=PillowWriter(fps=fps), dpi=80)
        tmp.replace(dest)
    finally:
        tmp.unlink(missing_ok=True)
    return dest


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog=PROG, description="Animated GIF of one trial "
                                 "(needs a sweep run with record=robots).")
    ap.add_argument("out", help="results directory of a sweep")
    ap.add_argument("--trial", type=int, required=True, help="trial index within its grid point")
    ap.add_argument("--point", type=int, default=0, help="grid point (default 0)")
    ap.add_argument("--fps", type=int, default=20)
    ap.add_argument("--max-frames", type=int, default=300,
                    help="subsample the recorded samples to at most this many frames")
    ap.add_argument("--gif", help="output file (default OUT/replay-point{P}-trial{K}.gif)")
    args = ap.parse_args(argv)
    try:
        path = replay(args.out, args.trial, args.point, args.fps, args.max_frames, args.gif)
    except (ResultsError, OSError) as e:
        print(f"swarmvec.replay: error: {e}", file=sys.stderr)
        return 2
    print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
