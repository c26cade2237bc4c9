"""A video of one recorded trial (a sweep run with record=robots), rendered headless:

    python -m swarmvec.replay OUT --trial K [--point P] [--format mp4|gif] [--fps N]
                              [--speedup X | --max-frames N] [--size 1280x720] [--out PATH]
                              [--master-seed S]

writes OUT/replay-point{P}-trial{K}.mp4 (or .gif). Each frame shows the arena with the
robots in their LED colours, the prey and the path it has come so far; beside it a legend
of every colour, a clock, the prey's speed, the robots in each FSM state, the speed-up
(simulated seconds per second of video) and the prey's speed over the whole trial with a
cursor at the frame's time. A progress bar (or plain lines when stderr is not a terminal)
runs on stderr while it renders.

MP4 (H.264, yuv420p: plays in browsers and presentation software) needs the `video` extra,
imageio-ffmpeg, which ships its own ffmpeg. A GIF needs nothing more; it holds every frame
in memory, so it defaults to 800x450 and at most 300 frames.
"""

from __future__ import annotations

import math
import os
import sys
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.lines import Line2D
from matplotlib.patches import Circle

from . import cli, style
from .analysis import (
    load,
    load_manifest,
    load_robots,
    point_label,
    point_shown,
    recruit_label,
    recruitment_note,
    show_seed,
    tell,
)
from .errors import ResultsError, error_line, note_line, number
from .plots import (
    arena_handles,
    check_trial,
    draw_arena,
    draw_prey,
    figure,
    led_handles,
    move_prey,
    prey_angle,
)
from .progress import Frames

PROG = "python -m swarmvec.replay"
FORMATS = ("mp4", "gif")
DEFAULTS = {
    "mp4": {"size": (1280, 720), "max_frames": 900, "fps": 30},
    "gif": {"size": (800, 450), "max_frames": 300, "fps": 20},
}


def gif_fps(fps: float) -> float:
    """The frame rate a GIF really plays at: its delays are whole centiseconds (and
    browsers slow delays under 2 cs down to 10 cs), so 30 fps would play at 33.3."""
    return 100.0 / max(2, round(100.0 / fps))


class VideoError(ValueError):
    """A replay that cannot be written as asked (a missing extra, a bad size)."""


def _trial_data(out: Path, point: int | None, trial: int, master_seed: int | None = None, note=None):
    """(manifest shown, robots, prey, trials row) of the trial; the row's point is the one
    shown (analysis.point_shown: `point`, else 0 or the seed's first, said by `note`)."""
    rob = load_robots(out)
    manifest = load_manifest(out)
    trials, traj = load(out)
    # a merged dataset of several master seeds: one seed's trials (trial k is one trial)
    shown, trials, traj, rob = show_seed(manifest, trials, traj, rob, seed=master_seed)
    point = point_shown(shown, trials, point, "the replay is of", note)
    # --point, and --trial among the shown seed's trials: another seed may have run more
    check_trial(shown, point, trial, trials)
    rob = rob[(rob["point"] == point) & (rob["trial"] == trial)]
    if rob.empty:
        raise ResultsError(f"--trial {trial}: no robot records of it at point {point} in robots.parquet")
    prey = traj[(traj["point"] == point) & (traj["trial"] == trial)].sort_values("t_s")
    row = trials[(trials["point"] == point) & (trials["trial"] == trial)].iloc[0]
    return shown, rob, prey, row


def frame_times(times: np.ndarray, fps: int, max_frames: int, speedup: float | None):
    """(the sample times to show, the speed-up): every `stride`-th recorded sample, the
    last one always; stride the smallest that fits `max_frames`, or for a `speedup`
    (simulated s per video s) the sample nearest each frame's time, so that the video runs
    at that speed-up exactly (not at the nearest whole stride: 10 at 30 fps was x9), at
    least one sample a frame."""
    dt = float(np.median(np.diff(times))) if len(times) > 1 else 1.0 / fps
    step = None if speedup is None else speedup / fps  # simulated s per frame
    if step is not None and step > dt and len(times) > 1:
        want = times[0] + step * np.arange(int((times[-1] - times[0]) / step + 1e-9) + 1)
        j = np.clip(np.searchsorted(times, want), 1, len(times) - 1)
        j -= (want - times[j - 1]) < (times[j] - want)  # the nearer neighbour
        shown = times[np.unique(j)]
        if shown[-1] != times[-1]:
            shown = np.r_[shown, times[-1]]  # always show how it ended
        return shown, float(speedup)
    if speedup is not None:  # no faster than one sample a frame
        stride = 1
    elif max_frames == 1:
        return times[-1:], dt * fps
    else:  # the last sample comes on top of every stride-th: room for it within max_frames
        stride = max(1, math.ceil((len(times) - 1) / (max_frames - 1)))
    shown = times[::stride]
    if shown[-1] != times[-1]:
        shown = np.r_[shown, times[-1]]  # always show how it ended
    return shown, stride * dt * fps


class _Scene:
    """The figure of one trial, its artists updated in place frame by frame."""

    def __init__(
        self,
        cfg: dict,
        rob: pd.DataFrame,
        prey: pd.DataFrame,
        row,
        point: int,
        trial: int,
        size: tuple[int, int],
        speedup: float,
        recruit_note: str | None = None,
        seed: int | None = None,
        swept: tuple = (),
    ):
        # laid out for 12.8 in wide and scaled by the dpi: the same picture at any size
        w, h = size
        self.fig = figure(figsize=(12.8, 12.8 * h / w), dpi=w / 12.8, layout=None)
        self.cfg, self.point, self.trial, self.speedup = cfg, point, trial, speedup
        # analysis.recruitment_note of the point: why recruit has no effect there, or None
        self.recruit_note = recruit_note
        self.by_t = {t: g for t, g in rob.groupby("t_s")}
        self.prey = prey.set_index("t_s")
        self.row = row
        # the run's other swept keys (strategy=..., scenario=...): what tells this point apart
        self.swept = [c for c in swept if c not in ("prey_mass", "recruit", "n_robots") and c in row.index]
        ax = self.fig.add_axes((0.05, 0.08, 0.60, 0.86))
        draw_arena(ax, cfg)
        self.ax = ax
        (self.trail,) = ax.plot([], [], color=style.PREY_PATH, lw=1.5, zorder=2)
        self.prey_th = prey_angle(self.prey)
        p0 = self.prey.iloc[0]
        self.prey_body = draw_prey(ax, cfg, p0["prey_x"], p0["prey_y"], self.prey_th.iloc[0])
        r = cfg["robot"]["radius_m"]
        n = int(rob["robot"].max()) + 1
        self.discs = [
            ax.add_patch(Circle((0, 0), r, lw=1.2, ec=style.ROBOT_EDGE, zorder=4)) for _ in range(n)
        ]
        self.ticks = [ax.plot([], [], color=style.ROBOT_EDGE, lw=1.4, zorder=5)[0] for _ in range(n)]
        of = "" if seed is None else f" of master seed {seed}"  # a merged dataset's: trial k is one per seed
        ax.set_title(f"point {point}, trial {trial}{of}: {self._where()}", fontsize=11)
        # beside the arena: the legend, the clock and the numbers, the speed over the trial
        leg = self.fig.add_axes((0.68, 0.50, 0.31, 0.46))
        leg.axis("off")
        handles = (
            led_handles()
            + arena_handles(cfg, prey=True)
            + [Line2D([], [], color=style.PREY_PATH, lw=1.5, label="prey path so far")]
        )
        leg.legend(handles=handles, loc="upper left", fontsize=9, frameon=False)
        self.clock = self.fig.text(
            0.69, 0.47, "", ha="left", va="top", fontsize=18, family="monospace", weight="bold"
        )
        self.info = self.fig.text(
            0.69, 0.40, "", ha="left", va="top", fontsize=9.5, family="monospace", linespacing=1.4
        )
        sp = self.fig.add_axes((0.73, 0.08, 0.25, 0.14))
        sp.plot(prey["t_s"], prey["prey_speed"], lw=0.6, color=style.SPEED)
        sp.set_xlabel("t (s)", fontsize=8)
        sp.set_ylabel("prey speed\n(m/s)", fontsize=8)
        sp.tick_params(labelsize=7)
        self.cursor = sp.axvline(0, color=style.NEST, lw=1)
        # blitting: draw the static parts once, then only what moves (~10x faster)
        self.dynamic = [
            self.trail,
            self.prey_body,
            *self.discs,
            *self.ticks,
            self.clock,
            self.info,
            self.cursor,
        ]
        for a in self.dynamic:
            a.set_animated(True)
        self.fig.canvas.draw()
        self.background = self.fig.canvas.copy_from_bbox(self.fig.bbox)

    def _where(self) -> str:
        c = self.cfg
        s = (
            f"{number(c['prey_mass'])} kg prey, {recruit_label(c['recruit'], self.recruit_note)}, "
            f"{c['n_robots']} robots"
        )
        if self.swept:
            s += ", " + point_label(self.row, self.swept)
        if self.row["transported"]:
            s += f"; at the nest after {self.row['transport_time_s']:.1f} s"
        return s

    def draw(self, t: float) -> np.ndarray:
        """Render the frame at sample time t; its RGB pixels, (h, w, 3) uint8."""
        seen = self.prey.loc[:t]
        self.trail.set_data(seen["prey_x"].to_numpy(), seen["prey_y"].to_numpy())
        px, py = self.prey.at[t, "prey_x"], self.prey.at[t, "prey_y"]
        move_prey(self.prey_body, self.cfg, px, py, self.prey_th.at[t])
        fr = self.by_t[t]
        r = self.cfg["robot"]["radius_m"]
        for disc, tick in zip(self.discs, self.ticks):
            disc.set_visible(False)
            tick.set_visible(False)
        for k, x, y, phi, led in zip(fr["robot"], fr["x_m"], fr["y_m"], fr["phi_rad"], fr["led"]):
            self.discs[k].set_center((x, y))
            self.discs[k].set_facecolor(style.LED_COLOURS.get(led, "#4d4d4d"))
            self.ticks[k].set_data([x, x + r * math.cos(phi)], [y, y + r * math.sin(phi)])
            self.discs[k].set_visible(True)
            self.ticks[k].set_visible(True)
        self.clock.set_text(f"t = {t:6.1f} s")
        states = [f"{n} {s}" for s, n in fr["state"].value_counts().items()]
        self.info.set_text(
            "\n".join(
                [
                    f"speed-up x{self.speedup:.0f}: 1 s of video = {self.speedup:.0f} s simulated",
                    f"prey speed {self.prey.at[t, 'prey_speed']:.3f} m/s, "
                    f"{_robots(int(self.prey.at[t, 'pushers']))} pushing",
                    *_wrap("FSM states: ", states),
                ]
            )
        )
        self.cursor.set_xdata([t, t])
        canvas = self.fig.canvas
        canvas.restore_region(self.background)
        for a in self.dynamic:
            if a.get_visible():
                (a.axes or self.fig).draw_artist(a)
        return np.asarray(canvas.buffer_rgba())[:, :, :3]


# characters of the info text's monospace that fit beside the arena (the layout is the
# same at every size: 12.8 in wide, scaled by the dpi)
INFO_CHARS = 44


def _wrap(head: str, items: list[str], width: int = INFO_CHARS) -> list[str]:
    """`head` and the items joined by commas, in lines of at most `width` characters (an
    item longer than a line has one of its own), continuations indented under the first."""
    lines, line, empty = [], head, True
    for k, item in enumerate(items):
        piece = item + ("," if k < len(items) - 1 else "")
        if not empty and len(line) + len(piece) > width:
            lines.append(line.rstrip())
            line = " " * len(head)
        line, empty = line + piece + " ", False
    return lines + [line.rstrip()]


def _robots(k: int) -> str:
    return f"{k} robot" if k == 1 else f"{k} robots"


def _parse_size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise VideoError(f"--size {text}: give WIDTHxHEIGHT in pixels, e.g. 1280x720") from None
    if not (64 <= w <= 7680 and 64 <= h <= 4320) or w % 2 or h % 2:
        raise VideoError(f"--size {text}: width and height must be even, 64..7680 x 64..4320")
    return w, h


def _mp4_writer(path: Path, size: tuple[int, int], fps: int):
    try:
        import imageio_ffmpeg
    except ImportError:
        raise VideoError(
            "MP4 needs imageio-ffmpeg (it ships its own ffmpeg): "
            "pip install 'swarmvec[video]', or use --format gif"
        ) from None
    w = imageio_ffmpeg.write_frames(
        str(path),
        size,
        fps=fps,
        codec="libx264",
        pix_fmt_out="yuv420p",
        quality=8,
        macro_block_size=2,
        output_params=["-movflags", "+faststart"],
    )
    w.send(None)  # start the generator
    return w


def replay(
    out: str | Path,
    trial: int,
    point: int | None = None,
    fmt: str = "mp4",
    fps: float | None = None,
    max_frames: int | None = None,
    speedup: float | None = None,
    size: tuple[int, int] | None = None,
    dest: str | Path | None = None,
    quiet: bool = True,
    master_seed: int | None = None,
    note=None,
) -> Path:
    """Write the video of trial `trial` of grid point `point` (default 0: analysis.point_shown,
    whose line goes to `note`), of a merged dataset under `master_seed` (default its first);
    returns its path."""
    out = Path(out)
    if fmt not in FORMATS:
        raise VideoError(f"--format {fmt}: one of {', '.join(FORMATS)}")
    fps = DEFAULTS[fmt]["fps"] if fps is None else fps
    if fps < 1:
        raise VideoError(f"--fps {fps}: must be at least 1")
    if max_frames is not None and max_frames < 1:
        raise VideoError(f"--max-frames {max_frames}: must be at least 1")
    if speedup is not None and not 0 < speedup < math.inf:
        raise VideoError(f"--speedup {speedup:g}: must be a positive number")
    if speedup is not None and max_frames is not None:  # the speed-up sets the frames: one or the other
        raise VideoError(
            f"--speedup {speedup:g} and --max-frames {max_frames}: give one of them "
            "(a speed-up sets the number of frames, --max-frames the speed-up)"
        )
    if dest is not None:
        dest = Path(dest)
        # a video's own name only: a typo must not replace a run's tables or manifest
        if dest.suffix.lower() != f".{fmt}":
            raise VideoError(f"--out {dest}: must end in .{fmt} (--format {fmt})")
        if dest.exists() and not dest.is_file():
            raise VideoError(f"--out {dest}: exists and is not a file")
    if fmt == "gif":
        fps = gif_fps(fps)
    size = size or DEFAULTS[fmt]["size"]
    max_frames = max_frames or DEFAULTS[fmt]["max_frames"]
    notes: list[str] = []  # said once the video can be written
    manifest, rob, prey, row = _trial_data(out, point, trial, master_seed, notes.append)
    point = int(row["point"])
    cfg = manifest["points"][point]["config"]
    times, speed = frame_times(np.sort(rob["t_s"].unique()), fps, max_frames, speedup)
    # a seed asked for by name has a name of its own: another seed's video is not replaced
    tag = "" if master_seed is None or not manifest.get("master_seeds") else f"-seed{master_seed}"
    dest = dest if dest is not None else out / f"replay-point{point}-trial{trial}{tag}.{fmt}"
    tmp = dest.with_name(f".{dest.stem}.tmp-{os.getpid()}{dest.suffix}")
    try:  # before rendering: a destination that cannot be written is said at once
        tmp.touch()
    except OSError as e:
        raise VideoError(f"--out {dest}: cannot write in {dest.parent} ({e.strerror or e})") from None
    writer = None
    gif: list = []
    try:
        for line in notes:
            tell(line, note)
        scene = _Scene(
            cfg,
            rob,
            prey,
            row,
            point,
            trial,
            size,
            speed,
            recruitment_note(manifest["points"][point]),
            manifest["master_seed"] if manifest.get("master_seeds") else None,
            tuple(manifest.get("grid_keys", ())),
        )
        writer = _mp4_writer(tmp, size, round(fps)) if fmt == "mp4" else None
        with Frames(len(times), f"rendering {dest.name}", quiet=quiet) as bar:
            for k, t in enumerate(times):
                rgb = scene.draw(t)
                if writer is not None:
                    writer.send(np.ascontiguousarray(rgb))
                else:
                    from PIL import Image

                    gif.append(Image.fromarray(rgb).quantize(colors=128, dither=0))
                bar.update(k + 1)
        if writer is not None:
            writer.close()
            writer = None
        else:
            gif[0].save(
                tmp, format="GIF", save_all=True, append_images=gif[1:], duration=round(1000 / fps), loop=0
            )
        os.replace(tmp, dest)
    finally:
        if writer is not None:
            writer.close()
        tmp.unlink(missing_ok=True)
    return dest


def main(argv: list[str] | None = None) -> int:
    ap = cli.Parser(
        prog=PROG, description="A video (MP4 or GIF) of one trial (needs a sweep run with record=robots)."
    )
    ap.add_argument("out", help="results directory of a sweep")
    ap.add_argument("--trial", type=int, required=True, help="trial index within its grid point")
    ap.add_argument("--point", type=int, help=f"grid point {cli.POINT_DEFAULT}")
    ap.add_argument("--master-seed", type=int, help=cli.MASTER_SEED_HELP)
    ap.add_argument(
        "--format", default="mp4", choices=FORMATS, help="mp4 (needs the video extra) or gif (default mp4)"
    )
    ap.add_argument(
        "--fps",
        type=int,
        help="video frames per second (default 30 for mp4, 20 for gif, whose delays are whole centiseconds)",
    )
    ap.add_argument(
        "--speedup",
        type=float,
        help="simulated seconds per second of video (default: the smallest that fits --max-frames)",
    )
    ap.add_argument(
        "--max-frames",
        type=int,
        help="at most this many frames (default 900 for mp4, 300 for gif; not with --speedup)",
    )
    ap.add_argument("--size", help="WIDTHxHEIGHT in pixels (default 1280x720 for mp4, 800x450 for gif)")
    ap.add_argument(
        "--out",
        type=cli.path,
        dest="dest",
        help="output file (default OUT/replay-point{P}-trial{K}.{mp4,gif}; "
        "-seed{S} before the dot with --master-seed)",
    )
    ap.add_argument("--quiet", action="store_true", help="no progress on stderr")
    args = ap.parse_args(argv)
    try:
        size = _parse_size(args.size) if args.size else None
        path = replay(
            args.out,
            args.trial,
            args.point,
            args.format,
            args.fps,
            args.max_frames,
            args.speedup,
            size,
            args.dest,
            quiet=args.quiet,
            master_seed=args.master_seed,
            note=lambda line: print(note_line(PROG, line), file=sys.stderr, flush=True),
        )
    except (ResultsError, VideoError, OSError) as e:
        print(error_line(PROG, e), file=sys.stderr)
        return 2
    print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
