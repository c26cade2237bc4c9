"""Figures in the thesis's form, from a results directory (matplotlib's Agg canvas: no
display needed), each with a legend that says what every colour and line means:

  paths     prey paths per grid point on the arena, coloured by transport time (Fig. 4.1);
            a polygon prey's outline at its start and, turned, at each path's end
  speed     prey speed and pushing robots over time, one sample trial per point (Fig. 4.2)
  snapshot  one moment of a trial: the robots in their LED colours and, close up, their
            IR rays, bumpers and camera range (Fig. 2.4)
  by-KEY    success, transport time and path efficiency against a swept key with 95 %
            error bars (`python -m swarmvec.analysis OUT --by KEY`)
  adequacy  interval half-widths against the number of trials (`analysis --adequacy`)

    python -m swarmvec.plots OUT [--format png|pdf|svg] [--dpi 200] [--dest DIR]
                                 [--point P --trial K]      # the snapshot's trial
                                 [--master-seed S]          # of a merged dataset (default its first)

The snapshot draws a recorded frame of robots.parquet when the run had record=robots;
otherwise it re-simulates that one trial (bit-identical to the sweep's; this needs the
engine, so it is the one figure that imports Numba).
"""

from __future__ import annotations

import math
import os
import sys
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.cm import ScalarMappable
from matplotlib.colors import Normalize
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch, Polygon, Rectangle
from matplotlib.ticker import LogLocator, MaxNLocator, NullFormatter, ScalarFormatter

from . import cli, io, obstacles, shapes, style
from .analysis import (
    RECRUITMENT_UNKNOWN,
    _kv,
    at_seed,
    check_point_shown,
    counted,
    figure_dest,
    figures_dir,
    grid_columns,
    load,
    load_manifest,
    load_robots,
    master_seeds,
    no_recruitment,
    one_seed,
    point_label,
    point_shown,
    points_without_trials,
    recruitment_unknown,
    show_seed,
    spans,
    summary_grid_columns,
    tell,
)
from .errors import ResultsError, error_line, note_line

PROG = "python -m swarmvec.plots"
FORMATS = ("png", "pdf", "svg")
DPI = 200
TIME_CMAP = "viridis"


# ---- figures and files ------------------------------------------------------------------


def figure(**kw) -> Figure:
    """A Figure on the Agg canvas, outside pyplot: no global state, nothing to close, and
    it still shows inline in a notebook. Constrained layout unless told otherwise."""
    kw.setdefault("layout", "constrained")
    fig = Figure(**kw)
    FigureCanvasAgg(fig)
    return fig


def save(fig: Figure, dest: str | Path, name: str, fmt: str = "png", dpi: int = DPI) -> Path:
    """Write `fig` as dest/name.fmt (png, pdf or svg; `dpi` for rasters) atomically."""
    if fmt not in FORMATS:
        raise ValueError(f"format {fmt!r}: one of {', '.join(FORMATS)}")
    dest = Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    path = dest / f"{name}.{fmt}"
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        fig.savefig(tmp, format=fmt, dpi=dpi)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def _panels(n: int, size=(5.2, 4.0), ncol: int = 2, **kw):
    ncol = min(n, ncol)
    nrow = math.ceil(n / ncol)
    fig = figure(figsize=(size[0] * ncol, size[1] * nrow + 0.8))
    axes = fig.subplots(nrow, ncol, squeeze=False, **kw)
    for ax in axes.flat[n:]:
        fig.delaxes(ax)
    return fig, list(axes.flat[:n])


def _label_outer(axes: list, ncol: int = 2) -> None:
    """Axis labels and tick labels only on the outer panels of _panels' grid: x on a panel
    with none below it (also above an empty cell of an odd count, which Axes.label_outer
    and sharex leave bare), y on the first column."""
    ncol = min(len(axes), ncol)
    for i, ax in enumerate(axes):
        below = i + ncol < len(axes)
        ax.xaxis.set_tick_params(which="both", labelbottom=not below)
        ax.xaxis.label.set_visible(not below)
        ax.yaxis.set_tick_params(which="both", labelleft=i % ncol == 0)
        ax.yaxis.label.set_visible(i % ncol == 0)


# ---- drawing primitives (shared with replay.py) -----------------------------------------


def draw_obstacles(ax, cfg: dict) -> None:
    """The scenario's static obstacles (obstacles.py): wall segments and box sides as thick
    wall-coloured lines, pillars as wall-coloured discs."""
    segs, discs = obstacles.shapes(cfg)
    for x0, y0, x1, y1 in segs:
        ax.plot([x0, x1], [y0, y1], color=style.WALL, lw=2.5, solid_capstyle="round", zorder=2)
    for x, y, r in discs:
        ax.add_patch(Circle((x, y), r, color=style.WALL, zorder=2))


def draw_arena(ax, cfg: dict, prey_start: bool = True) -> None:
    """Floor and walls, the nest (red disc), the success ring (dashed red: the prey's
    centre inside it counts as transported) and the prey's start (dashed; a polygon prey's
    outline at angle 0), in metres."""
    a, pr = cfg["arena"], cfg["prey"]
    ax.add_patch(
        Rectangle((0, 0), a["width_m"], a["height_m"], fc=style.FLOOR, ec=style.WALL, lw=2, zorder=0)
    )
    ax.add_patch(Circle((a["nest_x_m"], a["nest_y_m"]), a["nest_radius_m"], color=style.NEST, zorder=3))
    ax.add_patch(
        Circle(
            (a["nest_x_m"], a["nest_y_m"]),
            cfg["sim"]["success_dist_m"],
            fill=False,
            ls="--",
            lw=1.2,
            color=style.SUCCESS_RING,
            zorder=3,
        )
    )
    if prey_start:  # at angle 0: the vertices as given
        ax.add_patch(
            prey_patch(
                cfg, pr["x_m"], pr["y_m"], 0.0, fill=False, ls="--", color=style.PREY_EDGE, lw=1, zorder=1
            )
        )
    draw_obstacles(ax, cfg)
    ax.set_xlim(-0.2, a["width_m"] + 0.2)
    ax.set_ylim(-0.2, a["height_m"] + 0.2)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def arena_handles(cfg: dict, prey_start: bool = True, prey: bool = False) -> list:
    """Legend entries for draw_arena's (and draw_prey's) shapes."""
    h = [
        Line2D([], [], marker="o", ls="", color=style.NEST, ms=8, label="nest"),
        Line2D(
            [],
            [],
            ls="--",
            color=style.SUCCESS_RING,
            label=f"success ring (prey centre within {cfg['sim']['success_dist_m']:g} m)",
        ),
    ]
    if prey:
        h.append(Patch(fc=style.PREY, ec=style.PREY_EDGE, label="prey"))
    if any(len(s) for s in obstacles.shapes(cfg)):  # drawn in the walls' colour (draw_obstacles)
        h.append(Line2D([], [], color=style.WALL, lw=2.5, label="obstacle (static, as the walls)"))
    if prey_start:
        h.append(Line2D([], [], ls="--", color=style.PREY_EDGE, label="prey start"))
    return h


def is_polygon(cfg: dict) -> bool:
    return shapes.kind(cfg) == "polygon"


def prey_patch(cfg: dict, x: float, y: float, th: float, **kw):
    """The prey at pose (x, y, th) as a patch (not added): a polygon prey's outline
    (prey.vertices_m turned by th), a disc prey's circle (th changes nothing)."""
    if is_polygon(cfg):
        return Polygon(shapes.outline(cfg, x, y, th), closed=True, **kw)
    return Circle((x, y), cfg["prey"]["radius_m"], **kw)


def prey_bound(cfg: dict) -> float:
    """The prey's circumscribed radius (a disc's radius)."""
    if is_polygon(cfg):
        v = shapes.vertices(cfg)
        return float(np.hypot(v[:, 0], v[:, 1]).max())
    return float(cfg["prey"]["radius_m"])


def move_prey(patch, cfg: dict, x: float, y: float, th: float) -> None:
    """Put prey_patch's patch at pose (x, y, th)."""
    if is_polygon(cfg):
        patch.set_xy(shapes.outline(cfg, x, y, th))
    else:
        patch.set_center((x, y))


def prey_angle(traj) -> object:
    """trajectories' prey_th_rad (a row's or a frame's); 0 for a run written before it."""
    return traj["prey_th_rad"] if "prey_th_rad" in traj else 0.0 * traj["prey_x"]


def draw_prey(ax, cfg: dict, x: float, y: float, th: float = 0.0):
    return ax.add_patch(prey_patch(cfg, x, y, th, fc=style.PREY, ec=style.PREY_EDGE, lw=1, zorder=2))


def draw_robots(ax, cfg: dict, frame: pd.DataFrame, detail: bool = False, labels: bool = False) -> list:
    """Robots of one frame (columns x_m, y_m, phi_rad, led[, state]) as discs in their LED
    colour, outlined in black (visible on any background), with a heading tick; with
    `detail`, also IR sensors and rays, bumpers and camera range; with `labels`, each
    robot's FSM state beside it."""
    r = cfg["robot"]["radius_m"]
    artists = []
    for row in frame.itertuples():
        c, s = math.cos(row.phi_rad), math.sin(row.phi_rad)
        artists.append(
            ax.add_patch(
                Circle(
                    (row.x_m, row.y_m),
                    r,
                    zorder=4,
                    lw=1.2,
                    fc=style.LED_COLOURS.get(row.led, "#4d4d4d"),
                    ec=style.ROBOT_EDGE,
                )
            )
        )
        artists += ax.plot(
            [row.x_m, row.x_m + r * c],
            [row.y_m, row.y_m + r * s],
            color=style.ROBOT_EDGE,
            lw=1.4,
            zorder=5,
            solid_capstyle="butt",
        )
        if labels:
            artists.append(
                ax.annotate(
                    row.state,
                    (row.x_m, row.y_m),
                    xytext=(0, -14),
                    textcoords="offset points",
                    ha="center",
                    va="top",
                    fontsize=7,
                    zorder=7,
                    bbox=dict(boxstyle="round,pad=0.15", fc="white", ec="none", alpha=0.8),
                )
            )
    if detail:
        artists += _draw_sensors(ax, cfg, frame)
    return artists


def led_handles() -> list:
    """Legend entries for the LED colours, with what each means."""
    return [
        Patch(fc=style.LED_COLOURS[k], ec=style.ROBOT_EDGE, label=style.LED_MEANINGS[k])
        for k in style.LED_COLOURS
    ]


def sensor_handles(cfg: dict) -> list:
    sc = cfg["sensors"]
    return [
        Line2D([], [], marker="o", ls="", color=style.IR_SENSOR, ms=4, label="IR sensor"),
        Line2D(
            [],
            [],
            color=style.IR_RAY,
            lw=0.8,
            label=f"IR ray (to what it hits, at most {sc['ir']['range_m']:g} m)",
        ),
        Line2D([], [], marker="s", ls="", color=style.BUMPER, ms=4, label="bumper"),
        Line2D([], [], ls=":", color=style.CAMERA, label=f"camera range ({sc['camera']['range_m']:g} m)"),
    ]


def _draw_sensors(ax, cfg: dict, frame: pd.DataFrame) -> list:
    # the engine's own ray geometry (world.py), so the picture is what the robots sense;
    # imported here so that the other figures do not need Numba
    from . import world

    sc, r = cfg["sensors"], cfg["robot"]["radius_m"]
    ir, bump = sc["ir"], sc["bumper"]
    w, h = cfg["arena"]["width_m"], cfg["arena"]["height_m"]
    xs, ys = frame["x_m"].to_numpy(), frame["y_m"].to_numpy()
    prey_x, prey_y, prey_r = frame.attrs["prey_x"], frame.attrs["prey_y"], cfg["prey"]["radius_m"]
    seg, disc = obstacles.arrays(cfg)
    the_world = world.World(w, h, prey_x, prey_y, prey_r, obstacles.record(seg, disc))
    if is_polygon(cfg):  # the rays stop at the outline, as the engine's
        from . import geometry

        v = shapes.vertices(cfg)
        body = np.rec.array(np.zeros(1, shapes.DTYPE))[0]
        body.n = len(v)
        body.v[: len(v)] = v
        q = np.rec.array(np.zeros(1, geometry.POLY))[0]
        geometry.place(q, body, prey_x, prey_y, frame.attrs.get("prey_th", 0.0))
        the_world = the_world._replace(prey_r=prey_bound(cfg), poly=q)
    out = []
    for i, row in enumerate(frame.itertuples()):
        out.append(
            ax.add_patch(
                Circle(
                    (row.x_m, row.y_m),
                    sc["camera"]["range_m"],
                    fill=False,
                    ls=":",
                    color=style.CAMERA,
                    lw=0.8,
                    zorder=1,
                )
            )
        )
        for side in (1.0, -1.0):  # two IR sensors at +-offset, 3 rays each (Table 4.2)
            a0 = row.phi_rad + side * math.radians(ir["offset_deg"])
            sx, sy = row.x_m + r * math.cos(a0), row.y_m + r * math.sin(a0)
            for k in range(3):
                a = a0 + math.radians(ir["opening_deg"]) * (k / 2 - 0.5)
                dx, dy = math.cos(a), math.sin(a)
                d = min(
                    world.ray(the_world, sx, sy, dx, dy),
                    *[world.ray_circle(sx, sy, dx, dy, xs[j], ys[j], r) for j in range(len(xs)) if j != i],
                    ir["range_m"],
                )
                out += ax.plot([sx, sx + d * dx], [sy, sy + d * dy], color=style.IR_RAY, lw=0.8, zorder=6)
            out.append(ax.add_patch(Circle((sx, sy), 0.025, color=style.IR_SENSOR, zorder=7)))
        half = bump["size_m"] / 2
        span = math.radians(bump["span_deg"])
        for k in range(5):  # five bumpers over [-span, span] (Table 4.2)
            a = row.phi_rad + span * (2 * k / 4 - 1)
            ux, uy = math.cos(a), math.sin(a)
            cx, cy = row.x_m + (r + half) * ux, row.y_m + (r + half) * uy
            corners = [
                (cx + half * (p * ux - q * uy), cy + half * (p * uy + q * ux))
                for p, q in ((-1, -1), (1, -1), (1, 1), (-1, 1))
            ]
            out.append(ax.add_patch(Polygon(corners, color=style.BUMPER, zorder=6)))
    return out


def _of_seed(seed) -> str:
    """How a merged dataset's figure title ends: naming the one master seed it shows (`seed`,
    or a list of one), or saying that it pools several (a list), by name where a few: ", 2 master
    seeds pooled (0, 1)"; "" for a single run's (None, [])."""
    seeds = [] if seed is None else sorted(seed) if isinstance(seed, (list, tuple)) else [seed]
    if len(seeds) < 2:
        return "".join(f", master seed {s}" for s in seeds)
    names = ", ".join(map(str, seeds)) if len(seeds) <= 6 else spans(seeds)  # a long run: 0..11
    return f", {len(seeds)} master seeds pooled" + (f" ({names})" if len(names) <= 18 else "")


def _points(trials: pd.DataFrame) -> tuple[pd.DataFrame, list[str]]:
    if trials.empty:  # no panel to draw: said, not an empty figure
        raise ResultsError("no trials to draw")
    grid = grid_columns(trials)
    varying = [c for c in grid if trials[c].nunique() > 1]
    cols = ["prey_mass", "recruit"] + [c for c in varying if c not in ("prey_mass", "recruit")]
    return trials.groupby("point").first().reset_index(), cols


def _bottom_legend(fig: Figure, handles: list, ncol: int | None = None) -> None:
    """The legend below the panels, in `ncol` columns or as many fewer as fit the figure's
    width: one panel (5.2 in) cannot hold the columns a grid of them can, and the figure is
    saved at its own size, so a wider legend is cut at both edges. The figure grows by the
    rows that adds, so that the panels and titles keep their room."""
    ncol = ncol or min(len(handles), 4)
    renderer = fig.canvas.get_renderer()
    first = None
    while True:
        leg = fig.legend(handles=handles, loc="outside lower center", ncol=ncol, fontsize=8, frameon=False)
        box = leg.get_window_extent(renderer)
        first = box if first is None else first
        if ncol == 1 or box.width <= 0.98 * fig.bbox.width:
            break
        leg.remove()
        ncol -= 1
    fig.set_figheight(fig.get_figheight() + (box.height - first.height) / fig.dpi)


# ---- Fig. 4.1: paths ----------------------------------------------------------------------


def fig_paths(trials: pd.DataFrame, traj: pd.DataFrame, manifest: dict, max_paths: int = 25):
    """Thesis Fig. 4.1: the prey's centroid path of up to `max_paths` trials per grid
    point, panels on shared axes. Colour: transport time (one colour scale for every
    panel; where no trial shown was transported, no scale, and the bar's place says so);
    solid: transported within the time limit, dashed: later, dotted grey: never; a trial of
    one sample, a dot; trials with no sample, counted apart in their panel's title (its
    "k/n shown transported in time", the colour scale and its "no trial shown reached the
    nest" are of the trials drawn). Of a merged
    dataset, the trials of the master seed the manifest sets, else of its first."""
    # a merged dataset's trials of every seed (a notebook's): one seed's, where trial k is one trial
    seed, trials, traj = one_seed(trials, traj, seed=manifest.get("master_seed"))
    pts, cols = _points(trials)
    fig, axes = _panels(len(pts), sharex=True, sharey=True)
    shown = trials.groupby("point").head(max_paths)
    # the scale and its "no trial shown reached the nest" are of the paths drawn: not of a trial
    # with no trajectory sample (its panel's title counts it apart)
    sampled = pd.MultiIndex.from_frame(traj[["point", "trial"]]).unique()
    drawn_trials = shown[pd.MultiIndex.from_frame(shown[["point", "trial"]]).isin(sampled)]
    times = drawn_trials.loc[drawn_trials["transported"].astype(bool), "transport_time_s"]
    timed = len(times) > 0  # else no time to colour by: a 0-1 s colour bar would mean nothing
    lo, hi = (float(times.min()), float(times.max())) if timed else (0.0, 1.0)
    if lo == hi:  # one time: the scale around it (Normalize gives vmin's colour, the bar's centre is t)
        lo, hi = lo - max(1.0, 0.05 * abs(lo)), hi + max(1.0, 0.05 * abs(hi))
    norm = Normalize(lo, hi)
    cmap = ScalarMappable(norm=norm, cmap=TIME_CMAP)
    cfg0 = manifest["points"][0]["config"]
    no_recruit = no_recruitment(manifest)
    dots = False
    for k, (ax, (_, pt)) in enumerate(zip(axes, pts.iterrows())):
        g = int(pt["point"])
        cfg = manifest["points"][g]["config"]
        draw_arena(ax, cfg)
        tr = shown[shown["point"] == g]
        by_trial = {t: p for t, p in traj[traj["point"] == g].groupby("trial")}
        # trials without a trajectory sample: nothing to draw, counted in the title apart from those drawn
        unsampled = drawn = n_ok = 0
        for t in tr.itertuples():
            p = by_trial.get(t.trial)
            if p is None:
                unsampled += 1
                continue
            drawn, n_ok = drawn + 1, n_ok + bool(t.success)
            colour = cmap.to_rgba(t.transport_time_s) if t.transported else "0.45"
            if len(p) < 2:  # a one-point line is invisible (sim.max_steps=1, say): its sample as a dot
                ax.plot(p["prey_x"], p["prey_y"], "o", ms=3, color=colour, zorder=2)
                dots = True
            elif t.transported:
                ax.plot(
                    p["prey_x"],
                    p["prey_y"],
                    lw=1.1,
                    color=cmap.to_rgba(t.transport_time_s),
                    ls="-" if t.success else "--",
                    zorder=2,
                )
            else:
                ax.plot(p["prey_x"], p["prey_y"], lw=1.0, color="0.45", ls=":", zorder=2)
            if is_polygon(cfg):  # how it ended up turned (its start: draw_arena's)
                end = p.sort_values("t_s").iloc[-1]
                ax.add_patch(
                    prey_patch(
                        cfg,
                        end["prey_x"],
                        end["prey_y"],
                        prey_angle(end),
                        fill=False,
                        lw=0.6,
                        ec=colour,
                        zorder=2,
                    )
                )
        title = [f"({chr(ord('a') + k)}) {point_label(pt, cols, no_recruit)}"]
        if drawn:  # of the paths drawn: a trial not drawn is not counted as one shown
            title.append(f"{n_ok}/{drawn} shown transported in time")
        if unsampled:
            title.append(f"{counted(unsampled, 'trial')} with no trajectory samples not drawn")
        ax.set_title("\n".join(title), fontsize=9)
    _label_outer(axes)
    bar = fig.colorbar(cmap, ax=axes, label="transport time (s)", shrink=0.8)
    if not timed:  # no scale; its label says why (the bar kept: the panels keep their layout)
        bar.solids.set_visible(False)
        bar.outline.set_visible(False)
        bar.set_ticks([])
        bar.set_label("no trial shown reached the nest:\nno transport time to colour a path by")
    lines = [Line2D([], [], color="0.45", ls=":", label="not transported")]
    if timed:  # the transported entries only where a path has a time to be coloured by
        lines[:0] = [
            Line2D([], [], color="0.2", label="transported within the time limit (colour: time)"),
            Line2D([], [], color="0.2", ls="--", label="transported later (colour: time)"),
        ]
    if dots:
        lines.append(
            Line2D([], [], marker="o", ms=3, ls="", color="0.45", label="a trial of one sample: its position")
        )
    if any(is_polygon(p["config"]) for p in manifest["points"]):
        end = "prey at the end" + (" (colour: time)" if timed else "")
        lines.append(Patch(fill=False, ec="0.2" if timed else "0.45", lw=0.6, label=end))
    _bottom_legend(fig, lines + arena_handles(cfg0), ncol=3)
    fig.suptitle("Prey paths (thesis Fig. 4.1)" + _of_seed(seed))
    return fig


# ---- Fig. 4.2: speed ----------------------------------------------------------------------


def sample_trial(trials: pd.DataFrame, point: int) -> int:
    """A trial to show for a grid point: its first successful one, else its first."""
    t = trials[trials["point"] == point]
    ok = t[t["success"]]
    return int((ok if len(ok) else t)["trial"].iloc[0])


REACHES = "prey reaches the nest"
REACHES_LATE = "prey reaches the nest after the time limit"
TIME_LIMIT = "time limit (sim.time_limit_s_per_kg x prey mass)"


def fig_speed(trials: pd.DataFrame, traj: pd.DataFrame, no_recruit: dict | None = None):
    """Thesis Fig. 4.2: the prey's speed over time in one sample trial per grid point (its
    first transported in time), the number of robots pushing behind it, and the moment it
    reached the nest (dashed; dotted when after the time limit: no success), and the time
    limit (grey dash-dot) where it falls within the trial's samples, each in the legend only
    where a panel draws it; every panel on the same axes. no_recruit: analysis.no_recruitment
    of the run's manifest (the panels of strategies without recruitment say so). A trial of
    fewer than two samples (a run of a few steps) has a note saying so in its panel. Of a
    merged dataset, the trials of its first master seed (write_all passes the seed it shows)."""
    seed, trials, traj = one_seed(trials, traj)  # as fig_paths: trial k must be one trial
    pts, cols = _points(trials)
    fig, axes = _panels(len(pts), size=(6.0, 3.2), sharex=True, sharey=True)
    n_max = max(1, int(trials["n_robots"].max()))
    twins, in_time, late, limits = [], False, False, False
    for ax, (_, pt) in zip(axes, pts.iterrows()):
        g = int(pt["point"])
        k = sample_trial(trials, g)
        p = traj[(traj["point"] == g) & (traj["trial"] == k)]
        row = trials[(trials["point"] == g) & (trials["trial"] == k)].iloc[0]
        ax2 = ax.twinx()
        twins.append(ax2)
        ax2.fill_between(p["t_s"], p["pushers"], step="post", color=style.PUSHERS, lw=0, alpha=0.6)
        ax2.set_ylim(0, n_max + 0.5)
        ax.set_zorder(ax2.get_zorder() + 1)
        ax.patch.set_visible(False)
        ax.plot(p["t_s"], p["prey_speed"], lw=0.8, color=style.SPEED)
        if len(p) < 2:  # a line needs two samples: a blank panel would read as a prey that never moved
            _too_few_samples(ax, p, row)
        if row["transported"]:  # a transport after the time limit is no success: not marked as one
            ok = bool(row["success"])
            in_time |= ok
            late |= not ok
            ax.axvline(
                row["transport_time_s"],
                color=style.NEST,
                ls="--" if ok else ":",
                lw=1,
                label=REACHES if ok else REACHES_LATE,
            )
        if len(p) and row["time_limit_s"] <= p["t_s"].max():
            limits = True
            ax.axvline(row["time_limit_s"], color=style.TIME_LIMIT, ls="-.", lw=0.8, label=TIME_LIMIT)
        ax.set_title(f"{point_label(pt, cols, no_recruit)}, trial {k}", fontsize=9)
    ncol = min(len(axes), 2)
    for i, (ax, ax2) in enumerate(zip(axes, twins)):
        ax.set_xlabel("t (s)")
        ax.set_ylabel("prey speed (m/s)")
        # the right axis labelled where no panel stands to the right (the last of an odd count too)
        if i % ncol == ncol - 1 or i == len(axes) - 1:
            ax2.set_ylabel("robots pushing", color="0.4")
        else:
            ax2.tick_params(labelright=False)
    _label_outer(axes, ncol)
    for ax in twins[1:]:
        ax.sharey(twins[0])
    entries = [
        Line2D([], [], color=style.SPEED, label="prey speed (left axis)"),
        Patch(color=style.PUSHERS, alpha=0.6, label="robots pushing (right axis)"),
    ]
    if in_time:  # the arrivals and the time limit only where a panel draws them
        entries.append(Line2D([], [], color=style.NEST, ls="--", label=REACHES))
    if late:
        entries.append(Line2D([], [], color=style.NEST, ls=":", label=REACHES_LATE))
    if limits:
        entries.append(Line2D([], [], color=style.TIME_LIMIT, ls="-.", lw=0.8, label=TIME_LIMIT))
    _bottom_legend(fig, entries)
    fig.suptitle("Prey speed during transport (thesis Fig. 4.2)" + _of_seed(seed))
    return fig


def _too_few_samples(ax, p: pd.DataFrame, row) -> None:
    """The note of a speed panel whose trial has fewer than two samples (a run of a few steps,
    or record_every_s longer than the trial), with its one sample as a dot."""
    steps = int(row["steps"])
    ran = f"the trial ran {steps} step{'s' if steps != 1 else ''}"
    if len(p):
        ax.plot(p["t_s"], p["prey_speed"], "o", ms=3, color=style.SPEED)
        what = f"one sample (t = {float(p['t_s'].iloc[0]):g} s; {ran})"
    else:
        what = f"no sample recorded ({ran})"
    ax.text(  # above the axes' middle, where a one-sample dot (speed 0 at t 0) sits
        0.5,
        0.75,
        f"{what}:\nno speed over time to draw",
        transform=ax.transAxes,
        ha="center",
        va="center",
        color="0.4",
    )


# ---- Fig. 2.4: snapshot -----------------------------------------------------------------


def pick_frame(robots: pd.DataFrame) -> float:
    """A telling moment: the first sample with the most robots at the prey."""
    at = robots.assign(at=robots["state"].isin(style.PREY_STATES)).groupby("t_s")["at"].sum()
    return float(at.idxmax()) if at.max() > 0 else float(at.index[len(at) // 2])


def check_trial(manifest: dict, point: int, trial: int, trials: pd.DataFrame | None = None) -> None:
    """ResultsError unless the run has grid point `point` and trial `trial`: among `trials`
    when given (of a merged dataset, the one master seed shown: analysis.one_seed), else as
    the manifest's trials_per_point says."""
    n_points = len(manifest["points"])
    if not 0 <= point < n_points:
        raise ResultsError(f"--point {point}: the run has grid points 0..{n_points - 1}")
    if trials is None:
        if not 0 <= trial < manifest["trials_per_point"]:
            raise ResultsError(f"--trial {trial}: the run has trials 0..{manifest['trials_per_point'] - 1}")
        return
    have = sorted(int(k) for k in trials.loc[trials["point"] == point, "trial"].unique())
    if trial in have:
        return
    check_point_shown(manifest, point, trials)  # a seed that never ran the point: the points it ran
    raise ResultsError(
        f"--trial {trial}: no such trial at point {point}; the run has "
        + (f"trials {have[0]}..{have[-1]}" if have else "no trials there")
        + seed_shown(manifest)
    )


def missing_points_note(manifest: dict, missing: list[int], snapshot: int | None = None) -> str:
    """One line naming the grid points of a merged dataset that the paths and speed figures
    leave out (none of their trials ran under the master seed shown) and the seeds that ran them;
    with `snapshot`, the point the snapshot is of in place of point 0, one of them (no --point
    given): the same cause, in the same line."""
    seeds = sorted({int(s) for q in missing for s in manifest["points"][q].get("master_seeds") or []})
    many = len(missing) > 1
    points = f"grid point{'s' if many else ''} {', '.join(map(str, missing))}"
    ran = f"master seed{'s' if len(seeds) > 1 else ''} {', '.join(map(str, seeds))}"
    out, seed = f"the paths and speed figures leave {'them' if many else 'it'} out", manifest["master_seed"]
    if snapshot is None:
        return f"{points}: no trials under master seed {seed}, so {out} (run under {ran}: see --master-seed)"
    return (
        f"master seed {seed} ran no trials at {points} ({ran} did: see --master-seed), "
        f"so {out} and, no --point given, the snapshot is of grid point {snapshot}, the first it ran "
        f"(choose another with --point)"
    )


def seed_shown(manifest: dict) -> str:
    """The words naming the master seed shown, for a merged dataset's manifest with that seed
    set (write_all, replay): another seed may have run more trials than it; else ""."""
    if not manifest.get("master_seeds") or manifest.get("master_seed") is None:
        return ""
    return (
        f" under master seed {manifest['master_seed']} (the one a merged dataset's figures and replays show)"
    )


def snapshot_data(
    out: Path, manifest: dict, point: int = 0, trial: int = 0, quiet: bool = True
) -> pd.DataFrame:
    """The robots of one frame of (point, trial), with prey_x, prey_y, prey_th, t_s, point
    and trial in `.attrs`: from robots.parquet, or by re-running that one trial with robot
    records (with progress on stderr unless `quiet`). Of a merged dataset, the trial of the
    master seed the manifest sets (write_all's), else of its first seed."""
    out = Path(out)
    if manifest.get("master_seeds"):
        # a merged dataset's own manifest: its first seed, as write_all
        if manifest.get("master_seed") is None:
            manifest = {**manifest, "master_seed": master_seeds(manifest)[0]}
        # among the trials of that seed: another may have run more (trials_per_point is the most)
        check_trial(manifest, point, trial, at_seed(load(out)[0], manifest["master_seed"]))
    else:
        check_trial(manifest, point, trial)
    seed = manifest.get("master_seed")
    if io.has_table(out, "robots"):
        rob = at_seed(load_robots(out), seed)
        rob = rob[(rob["point"] == point) & (rob["trial"] == trial)]
        traj = at_seed(load(out)[1], seed)
    else:
        rob, traj = _resimulate(out, manifest, point, trial, quiet)
    t = pick_frame(rob)
    frame = rob[rob["t_s"] == t].reset_index(drop=True)
    prey = traj[(traj["point"] == point) & (traj["trial"] == trial) & (traj["t_s"] == t)].iloc[0]
    frame.attrs.update(
        prey_x=float(prey["prey_x"]),
        prey_y=float(prey["prey_y"]),
        prey_th=float(prey_angle(prey)),
        t_s=t,
        point=point,
        trial=trial,
    )
    return frame


def _resimulate(out: Path, manifest: dict, point: int, trial: int, quiet: bool):
    """Robots and trajectory of one trial, re-run with robot records."""
    from . import batch, tables
    from .params import ParamError
    from .progress import Progress

    cfg = manifest["points"][point]["config"]
    # only the wanted trial; its seed derives from its index, so it is the sweep's trial
    try:
        b = batch.make_batch(
            [cfg], 1, manifest["master_seed"], record_robots=True, trial_ids=np.array([[0, trial]])
        )
    except ParamError as e:
        raise ResultsError(
            f"{out}: cannot re-simulate trial {trial} for the snapshot ({e}); "
            f"the engine changed since this run: re-run it with record=robots"
        ) from None
    with Progress(1, b.params.point, quiet=quiet, what="re-simulating the snapshot's trial") as pr:
        batch.run(b, progress=pr)
    fr = tables.frames(
        b, [{"prey_mass": cfg["prey_mass"], "recruit": cfg["recruit"], "n_robots": cfg["n_robots"]}]
    )
    return fr["robots"].assign(point=point), fr["trajectories"].assign(point=point)


def fig_snapshot(cfg: dict, frame: pd.DataFrame, zoom: bool = True):
    """Thesis Fig. 2.4: the arena with the prey, the nest, its success ring and the robots
    in their LED colours; with `zoom`, a second panel closes in on the prey and shows each
    robot's FSM state, IR sensors (red dots) and rays (black, to what they hit), bumpers
    (black squares) and camera range (dotted blue)."""
    fig = figure(figsize=(13 if zoom else 7, 6.2))
    axes = list(fig.subplots(1, 2 if zoom else 1, squeeze=False).flat)
    px, py = frame.attrs["prey_x"], frame.attrs["prey_y"]
    for ax in axes:
        draw_arena(ax, cfg)
        draw_prey(ax, cfg, px, py, frame.attrs.get("prey_th", 0.0))
    draw_robots(axes[0], cfg, frame)
    if zoom:
        ax = axes[1]
        draw_robots(ax, cfg, frame, detail=True, labels=True)
        near = np.hypot(frame["x_m"] - px, frame["y_m"] - py) < prey_bound(cfg) + 1.5
        xs = np.r_[frame["x_m"][near], px]
        ys = np.r_[frame["y_m"][near], py]
        pad = prey_bound(cfg) + 0.6
        x0, x1, y0, y1 = xs.min() - pad, xs.max() + pad, ys.min() - pad, ys.max() + pad
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
        ax.set_title("close up: FSM states and sensors", fontsize=9)
        axes[0].add_patch(
            Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, ls="--", lw=0.8, color="0.3", zorder=8)
        )
        axes[0].set_title("the arena (dashed box: the close up)", fontsize=9)
    _bottom_legend(
        fig, led_handles() + arena_handles(cfg, prey=True) + (sensor_handles(cfg) if zoom else []), ncol=4
    )
    states = ", ".join(f"{n} {s}" for s, n in frame["state"].value_counts().items())
    where = f"point {frame.attrs.get('point', 0)}, trial {frame.attrs.get('trial', 0)}"
    fig.suptitle(
        f"Snapshot at t = {frame.attrs['t_s']:.1f} s, {where} ({states}); thesis Fig. 2.4", fontsize=10
    )
    return fig


# ---- metric against a swept key; trials adequacy -------------------------------------------


def _x_positions(values: pd.Series):
    """Numeric axis for numeric keys; evenly spaced categories otherwise."""
    if pd.api.types.is_numeric_dtype(values) and not pd.api.types.is_bool_dtype(values):
        return values.astype(float).to_numpy(), None
    cats = list(dict.fromkeys(sorted(values.unique(), key=str)))
    return np.array([cats.index(v) for v in values], dtype=float), cats


def _tick(key: str, value, noted: bool) -> str:
    """A category's tick on a by-key figure's axis: recruit in the summary's words, "with" /
    "without" (the axis says "recruitment"), or what it was set to, "recruit=on" / "off", where
    some point's strategy has no recruitment or is not known (analysis.no_recruitment)."""
    if key != "recruit":
        return str(value)
    if noted:
        return _kv("recruit", value)
    return "with" if bool(value) else "without"


# axis labels of the usual swept keys; another key is its config path with the unit its
# name ends in (schema.py's convention: range_m, dt_s, ...)
KEY_LABELS = {"prey_mass": "prey mass (kg)", "n_robots": "number of robots", "recruit": "recruitment"}
UNIT_SUFFIXES = {"_m": "m", "_s": "s", "_kg": "kg", "_deg": "deg", "_rad": "rad", "_mps": "m/s", "_hz": "Hz"}


def key_label(key: str) -> str:
    """A swept key as an axis label, with its unit: 'prey mass (kg)', 'sensors.ir.range (m)'."""
    if key in KEY_LABELS:
        return KEY_LABELS[key]
    for suffix, unit in UNIT_SUFFIXES.items():
        if key.endswith(suffix):
            return f"{key[: -len(suffix)]} ({unit})"
    return key


def _series_label(setting: dict, cols: list[str], points: pd.Series, no_recruit: dict | None) -> str:
    """A by-key series' label, its `setting` of `cols` as point_label writes a point's: recruit with
    the note (analysis.no_recruitment) its `points` share or, where they differ, as it was set and
    what some of them are: 'recruit=on (recruitment unknown at some points)'."""
    notes = [(no_recruit or {}).get(int(q)) for q in points]  # in the points' order: a stable label
    if len(set(notes)) == 1 or "recruit" not in cols:  # one note, or none, at every point: theirs
        return point_label(pd.Series({**setting, "point": points.iloc[0]}), cols, no_recruit)
    kinds = dict.fromkeys(RECRUITMENT_UNKNOWN if recruitment_unknown(n) else "no effect" for n in notes if n)
    return ", ".join(
        f"{_kv(c, setting[c])} ({' / '.join(kinds)} at some points)"
        if c == "recruit"
        else point_label(pd.Series(setting), [c])
        for c in cols
    )


def fig_by_key(s: pd.DataFrame, key: str, no_recruit: dict | None = None, seed: int | None = None):
    """analysis.by_key's table as three panels against `key` on a shared x axis: success
    rate with its Wilson interval, mean transport time and mean path efficiency (over the
    successful trials) with their Student t intervals, as error bars wherever an interval
    exists; one line per setting of the other swept keys; the thesis's numbers as crosses
    in the colour of their series where the set-up matches. no_recruit:
    analysis.no_recruitment of the run's manifest (a series whose points all have a
    strategy without recruitment is labelled so; one whose points differ, by what some are).
    seed: the one master seed of a merged dataset the table is of (analysis --master-seed),
    named in the title; else the seeds the table pools (analysis.summary's attrs), said there."""
    series = [c for c in summary_grid_columns(s) if c != key and s[c].nunique() > 1]
    fixed = [c for c in summary_grid_columns(s) if c != key and c not in series]
    fig = figure(figsize=(13, 4.4))
    axes = fig.subplots(1, 3, sharex=True)
    panels = [
        ("success_rate", "success_ci_lo", "success_ci_hi", 100.0, "success (%)", "thesis_success_rate"),
        (
            "transport_time_mean_s",
            "transport_time_ci_lo_s",
            "transport_time_ci_hi_s",
            1.0,
            "mean transport time (s)",
            "thesis_transport_time_mean_s",
        ),
        (
            "path_efficiency",
            "path_efficiency_ci_lo",
            "path_efficiency_ci_hi",
            1.0,
            "mean path efficiency",
            "thesis_path_efficiency",
        ),
    ]
    x_all, cats = _x_positions(s[key])
    s = s.assign(_x=x_all)
    noted = any((no_recruit or {}).get(int(q)) for q in s["point"])  # recruit's effect not plain
    groups = s.groupby(series, sort=True) if series else [((), s)]
    thesis_shown = False
    drawn = [False] * len(panels)  # which panels have an interval to show
    for i, (setting, g) in enumerate(groups):
        setting = setting if isinstance(setting, tuple) else (setting,)
        # one series: named by the settings it holds (its means are over successful trials)
        label = _series_label(dict(zip(series, setting)), series, g["point"], no_recruit) or (
            _series_label({c: g[c].iloc[0] for c in fixed}, fixed, g["point"], no_recruit) or "the run"
        )
        g = g.sort_values("_x")
        colour = f"C{i % 10}"
        for k, (ax, (mean, lo, hi, scale, _, ref)) in enumerate(zip(axes, panels)):
            # error bars, not a band: a band needs two neighbouring intervals and hides a lone one
            ok = g[lo].notna() & g[hi].notna()
            if ok.any():
                ax.errorbar(
                    g.loc[ok, "_x"],
                    (g.loc[ok, lo] + g.loc[ok, hi]) * scale / 2,
                    yerr=(g.loc[ok, hi] - g.loc[ok, lo]) * scale / 2,
                    fmt="none",
                    ecolor=colour,
                    elinewidth=1.2,
                    capsize=4,
                    alpha=0.7,
                )
                drawn[k] = True
            ax.plot(g["_x"], g[mean] * scale, "o-", color=colour, label=label, ms=4)
            if ref in g and g[ref].notna().any():
                ax.plot(g["_x"], g[ref] * scale, "X", color=colour, mec="k", mew=0.8, ms=8, ls="", zorder=5)
                thesis_shown = True
    for ax, (_, _, _, _, ylabel, _) in zip(axes, panels):
        ax.set_xlabel(key_label(key))
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        if cats is not None:
            ax.set_xticks(range(len(cats)), [_tick(key, c, noted) for c in cats])
        elif pd.api.types.is_integer_dtype(s[key]):  # a count: no 4.5 robots
            ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    if cats is None and s["_x"].nunique() == 1:  # one value: centred, with whole ticks room to show
        v = float(s["_x"].iloc[0])
        d = 1.0 if pd.api.types.is_integer_dtype(s[key]) or v == 0 else 0.1 * abs(v)
        axes[0].set_xlim(v - d, v + d)
    axes[0].set_ylim(-2, 102)
    handles = [
        Line2D([], [], color=f"C{i % 10}", marker="o", ms=4, label=lab)
        for i, lab in enumerate(
            h.get_label()
            for h in axes[0].get_lines()
            if not h.get_label().startswith("_") and h.get_marker() == "o"
        )
    ]
    kinds = ["Wilson for success"] * drawn[0] + ["Student t for the means"] * any(drawn[1:])
    if kinds:  # only what is drawn
        none = "" if any(drawn[1:]) else "; none for the means: fewer than two successful trials"
        handles.append(
            Line2D(
                [],
                [],
                ls="",
                marker="|",
                ms=12,
                mew=1.2,
                color="0.4",
                label=f"95 % interval ({'; '.join(kinds)}){none}",
            )
        )
    if thesis_shown:
        handles.append(
            Line2D(
                [],
                [],
                marker="X",
                ls="",
                color="0.6",
                mec="k",
                mew=0.8,
                ms=8,
                label="thesis (in the colour of its series)",
            )
        )
    _bottom_legend(fig, handles, ncol=min(len(handles), 3))
    fig.suptitle(
        f"Against {key}: success over all trials, means over the successful ones; 95 % intervals"
        + _of_seed(s.attrs.get("master_seeds") if seed is None else seed)
    )
    return fig


def fig_adequacy(rep: dict, no_recruit: dict | None = None, seed: int | None = None):
    """analysis.adequacy's growth table: the half-widths of the success-rate and mean-time
    intervals against the number of trials (log-log), one line per grid point, with the
    1/sqrt(n) slope that more trials would follow. no_recruit, seed: as fig_by_key's (the seeds
    pooled: the report's master_seeds)."""
    growth, swept = rep["growth"], rep["swept"]
    fig = figure(figsize=(11, 4.4))
    axes = fig.subplots(1, 2, sharex=True)
    for i, (point, g) in enumerate(growth.groupby("point", sort=True)):
        label = f"point {point}" + (f": {point_label(g.iloc[0], swept, no_recruit)}" if swept else "")
        hs = 100 * (g["success_ci_hi"] - g["success_ci_lo"]) / 2
        ht = (g["transport_time_ci_hi_s"] - g["transport_time_ci_lo_s"]) / 2
        for ax, h in zip(axes, (hs, ht)):
            ax.plot(g["n"], h.where(h > 0), "o-", color=f"C{i % 10}", ms=4, label=label)
    n = np.array(sorted(growth["n"].unique()), dtype=float)
    slope = False
    for ax in axes:
        ends = [ln.get_ydata()[-1] for ln in ax.get_lines()]
        ends = [y for y in ends if np.isfinite(y)]
        ax.set_xscale("log")
        ax.set_xticks(n, [f"{v:g}" for v in n])
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xlabel("trials per grid point (the first n)")
        ax.grid(alpha=0.3, which="both")
        if not ends:  # e.g. no point with two successful trials: no mean interval
            ax.text(
                0.5,
                0.5,
                "no interval yet\n(fewer than two successful trials)",
                transform=ax.transAxes,
                ha="center",
                va="center",
                color="0.4",
            )
            continue
        if len(n) > 1:  # a slope needs two n; the legend names it only when drawn
            y_end = float(np.median(ends))
            ax.plot(n, y_end * np.sqrt(n[-1] / n), "--", color="0.4", lw=1)
            slope = True
        ax.set_yscale("log")
        ax.yaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
        ax.yaxis.set_major_formatter(ScalarFormatter())
        ax.yaxis.set_minor_formatter(NullFormatter())
    axes[0].set_ylabel("success interval half-width (pp)")
    axes[1].set_ylabel("mean-time interval half-width (s)")
    handles = [
        Line2D([], [], color=h.get_color(), marker="o", ms=4, label=h.get_label())
        for h in axes[0].get_lines()
        if h.get_marker() == "o"
    ]
    if slope:
        handles.append(Line2D([], [], ls="--", color="0.4", label="∝ 1/√n (what more trials give)"))
    _bottom_legend(fig, handles, ncol=min(len(handles), 3))
    fig.suptitle(
        "Have I run enough trials? 95 % interval half-widths on nested subsets of the trials"
        + _of_seed(rep.get("master_seeds") if seed is None else seed)
    )
    return fig


# ---- the command -------------------------------------------------------------------------


def write_all(
    out: str | Path,
    dest: str | Path | None = None,
    fmt: str = "png",
    dpi: int = DPI,
    point: int | None = None,
    trial: int = 0,
    log=None,
    quiet: bool = True,
    master_seed: int | None = None,
    note=None,
) -> list[Path]:
    """The paths, speed and snapshot figures of a results directory as dest/NAME.fmt
    (default dest: OUT/figures); `log(path)` after each is written. The snapshot is of trial
    `trial` of grid point `point` (default 0: analysis.point_shown). Of a merged dataset, the
    trials of `master_seed` (default its first); grid points with no trials under it are named
    in one line, `note(line)` (default: a warning), which also says the snapshot's point where,
    not asked for, it is not 0 (point 0 being one of those points)."""
    out = Path(out)
    trials, traj = load(out)
    # a merged dataset of several master seeds: the figures show one seed's trials
    manifest, trials, traj = show_seed(load_manifest(out), trials, traj, seed=master_seed)
    asked = point
    # a point other than 0 not asked for: said with the points left out below (0 is one of them)
    point = point_shown(manifest, trials, point, "the snapshot is of", lambda line: None)
    check_trial(manifest, point, trial, trials)  # before any figure is written
    dest, where = figure_dest(out, dest, manifest, master_seed)
    cli.check_dest(dest, where)  # as analysis: before a note or a figure
    missing = points_without_trials(manifest, trials)
    if missing:  # their panels would be absent without a word
        chosen = point if asked is None and point != 0 else None
        tell(missing_points_note(manifest, missing, chosen), note)
    written = []
    for name, make in (
        ("paths", lambda: fig_paths(trials, traj, manifest)),
        ("speed", lambda: fig_speed(trials, traj, no_recruitment(manifest))),
        (
            "snapshot",
            lambda: fig_snapshot(
                manifest["points"][point]["config"], snapshot_data(out, manifest, point, trial, quiet=quiet)
            ),
        ),
    ):
        path = save(make(), dest, name, fmt, dpi)
        written.append(path)
        if log is not None:
            log(path)
    return written


def _manifest_or_none(out) -> dict | None:
    try:
        return load_manifest(out)
    except (ResultsError, OSError):
        return None


def main(argv: list[str] | None = None) -> int:
    ap = cli.Parser(prog=PROG, description="Write the thesis-style figures of a sweep.")
    ap.add_argument("out", help="results directory of a sweep")
    ap.add_argument(
        "--dest",
        type=cli.path,
        help="where to write the figures (default OUT/figures; OUT/figures-seed{S} with --master-seed)",
    )
    ap.add_argument("--format", default="png", choices=FORMATS)
    ap.add_argument("--dpi", type=cli.dpi, default=DPI, help=f"raster resolution (default {DPI})")
    ap.add_argument("--point", type=int, help=f"grid point of the snapshot {cli.POINT_DEFAULT}")
    ap.add_argument("--trial", type=int, default=0, help="trial of the snapshot (default 0)")
    ap.add_argument("--master-seed", type=int, help=cli.MASTER_SEED_HELP)
    try:
        args = ap.parse_args(argv)
    except SystemExit as e:  # a usage error (one line, cli.Parser) or --help
        return int(e.code or 0)
    try:
        write_all(
            args.out,
            args.dest,
            args.format,
            args.dpi,
            args.point,
            args.trial,
            log=lambda p: print(p, flush=True),
            quiet=False,
            master_seed=args.master_seed,
            note=lambda line: print(note_line(PROG, line), file=sys.stderr, flush=True),
        )
    except ResultsError as e:
        print(error_line(PROG, e), file=sys.stderr)
        return 2
    except OSError as e:
        dest = Path(args.dest or Path(args.out) / figures_dir(_manifest_or_none(args.out), args.master_seed))
        dest = dest.absolute()
        failed = Path(e.filename).absolute() if e.filename else None
        if failed is not None and (failed == dest or dest in failed.parents):  # writing: name --dest
            where = f"--dest {args.dest}" if args.dest else str(dest)
            e = f"{where}: cannot write the figures ({e.strerror or e})"
        print(error_line(PROG, e), file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
