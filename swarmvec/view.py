"""A trial viewer in the browser: one self-contained HTML file (the data and the script
inline; no server, no internet, no library) that plays, pauses and scrubs recorded trials.

    python -m swarmvec.view OUT [--point P] [--trial K] [--all-points] [--max-frames N]
                                [--out PATH] [--master-seed S]

needs a sweep run with record=robots; writes OUT/view-point{P}.html (OUT/view.html with
--all-points, where --point and --trial pick the trial it opens on) and prints its path.
Open it in any browser. It shows the arena with the nest and its success ring, the robots
in their LED colours with their headings, the prey (a polygon prey as its outline at its
recorded angle) and the path it has come so far, the time, the prey's speed, the robots
pushing and the robots in each FSM state; hovering over a robot names its state and LED;
a switch draws the IR rays (cast in the page against walls, obstacles, prey and robots,
as the engine does) and the camera ranges; a list picks another trial of the grid point
(or of every point).

Positions are stored in millimetres and headings (and the prey's angle) in milliradians
(integers keep the file small: ~0.1 MB per 5-robot trial of 200 s); `--max-frames` caps
the frames per trial by keeping every k-th recorded sample (the last always).
"""

from __future__ import annotations

import html
import json
import math
import os
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from . import cli, io, obstacles, shapes, style
from .analysis import (
    check_point_shown,
    grid_columns,
    load,
    load_manifest,
    load_robots,
    no_recruitment,
    point_label,
    point_shown,
    show_seed,
    tell,
)
from .errors import ResultsError, error_line, note_line

PROG = "python -m swarmvec.view"
FORMAT = "swarmvec-view/1"
MAX_FRAMES = 3000


def _geometry(cfg: dict) -> dict:
    a, s = cfg["arena"], cfg["sensors"]
    return {
        "width_m": a["width_m"],
        "height_m": a["height_m"],
        "nest_x_m": a["nest_x_m"],
        "nest_y_m": a["nest_y_m"],
        "nest_radius_m": a["nest_radius_m"],
        "success_dist_m": cfg["sim"]["success_dist_m"],
        "robot_radius_m": cfg["robot"]["radius_m"],
        "prey_radius_m": cfg["prey"]["radius_m"],
        # a polygon prey's body-frame outline (prey.vertices_m); None for a disc
        "prey_vertices_m": shapes.vertices(cfg).tolist() if shapes.kind(cfg) == "polygon" else None,
        "prey_start": [cfg["prey"]["x_m"], cfg["prey"]["y_m"]],
        "ir_offset_rad": math.radians(s["ir"]["offset_deg"]),
        "ir_opening_rad": math.radians(s["ir"]["opening_deg"]),
        "ir_rays": 3,
        "ir_range_m": s["ir"]["range_m"],
        "camera_range_m": s["camera"]["range_m"],
        # the scenario's static obstacles (obstacles.py): [x0, y0, x1, y1] and [x, y, r] rows
        "segments": obstacles.arrays(cfg)[0].tolist(),
        "discs": obstacles.arrays(cfg)[1].tolist(),
    }


def _mm(a) -> list[int]:
    return np.rint(np.asarray(a, dtype=np.float64) * 1000.0).astype(np.int64).tolist()


def trial_data(
    rob: pd.DataFrame, prey: pd.DataFrame, row: pd.Series, states: list[str], leds: list[str], max_frames: int
) -> dict:
    """One trial as the page reads it: frame times (s), prey x/y (mm), angle (mrad), speed
    (mm/s) and pushers per frame; robot x/y (mm), heading (mrad), state and LED indices per frame
    and robot, flattened frame-major ([frame * n_robots + robot])."""
    rob = rob.sort_values(["t_s", "robot"], kind="stable")
    times = np.sort(rob["t_s"].unique())
    # every k-th sample plus the last: k sized so that both together are at most max_frames
    stride = max(1, math.ceil((len(times) - 1) / (max_frames - 1)))
    keep = times[::stride]
    if keep[-1] != times[-1]:
        keep = np.r_[keep, times[-1]]
    rob = rob[rob["t_s"].isin(keep)]
    n = int(rob.groupby("t_s").size().max())
    if not (rob.groupby("t_s").size() == n).all():
        raise ResultsError(
            f"point {row['point']}, trial {row['trial']}: robots.parquet has a "
            f"varying number of robots per sample; not a swarmvec table"
        )
    p = prey.set_index("t_s").loc[keep]
    s_idx = {s: k for k, s in enumerate(states)}
    l_idx = {s: k for k, s in enumerate(leds)}
    return {
        "point": int(row["point"]),
        "trial": int(row["trial"]),
        "n_robots": n,
        "success": bool(row["success"]),
        "transported": bool(row["transported"]),
        "transport_time_s": None if pd.isna(row["transport_time_s"]) else float(row["transport_time_s"]),
        "t": np.round(keep, 3).tolist(),
        "prey_x": _mm(p["prey_x"]),
        "prey_y": _mm(p["prey_y"]),
        # a run written before prey_th_rad: 0, the angle it started at
        "prey_th": _mm(p["prey_th_rad"]) if "prey_th_rad" in p else [0] * len(p),
        "prey_speed": _mm(p["prey_speed"]),
        "pushers": p["pushers"].astype(np.int64).tolist() if "pushers" in p else [],
        "x": _mm(rob["x_m"]),
        "y": _mm(rob["y_m"]),
        "phi": _mm(rob["phi_rad"]),
        "state": [s_idx[s] for s in rob["state"]],
        "led": [l_idx[s] for s in rob["led"]],
    }


def page_data(
    out: Path,
    point: int | None = None,
    max_frames: int = MAX_FRAMES,
    master_seed: int | None = None,
    all_points: bool = False,
    note=None,
) -> dict:
    """Everything the page shows: the run, its points' geometry and labels, every trial of
    grid point `point` (of every point with `all_points`, the page opening on `point`); of a
    merged dataset, under `master_seed` (default its first), which must have run a `point`
    given (analysis.check_point_shown). `point` None: 0, or the first that seed ran where it
    ran none at 0, said in one line by `note` (analysis.point_shown); "opens_on": the point."""
    rob = load_robots(out)
    manifest = load_manifest(out)
    n_points = len(manifest["points"])
    if point is not None and not 0 <= point < n_points:
        raise ResultsError(f"--point {point}: the run has grid points 0..{n_points - 1}")
    all_trials, traj = load(out)
    # a merged dataset of several master seeds: one seed's trials (trial k is one trial)
    shown, all_trials, traj, rob = show_seed(manifest, all_trials, traj, rob, seed=master_seed)
    point = point_shown(
        shown, all_trials, point, "the page opens on" if all_points else "the page is of", note
    )
    check_point_shown(shown, point, all_trials)
    trials = all_trials
    if not all_points:
        trials, traj, rob = (d[d["point"] == point] for d in (all_trials, traj, rob))
    cols = [c for c in grid_columns(all_trials) if all_trials[c].nunique() > 1] or ["prey_mass"]
    states = list(dict.fromkeys(rob["state"].tolist()))
    leds = list(style.LED_COLOURS) + [v for v in dict.fromkeys(rob["led"]) if v not in style.LED_COLOURS]
    by_rob = {k: g for k, g in rob.groupby(["point", "trial"])}
    by_traj = {k: g for k, g in traj.groupby(["point", "trial"])}
    out_trials = []
    for _, row in trials.sort_values(["point", "trial"]).iterrows():
        key = (int(row["point"]), int(row["trial"]))
        if key in by_rob and key in by_traj:
            out_trials.append(trial_data(by_rob[key], by_traj[key], row, states, leds, max_frames))
    points = []
    no_recruit = no_recruitment(manifest)
    for p in manifest["points"]:
        g = all_trials[all_trials["point"] == p["point"]]
        points.append(
            {
                "point": p["point"],
                "label": point_label(g.iloc[0], cols, no_recruit) if len(g) else "",
                "geometry": _geometry(p["config"]),
            }
        )
    return {
        "format": FORMAT,
        "out": str(out),
        # the seed shown, of a merged dataset (its header says it); None for a single run
        "master_seed": shown["master_seed"] if manifest.get("master_seeds") else None,
        "opens_on": point,  # the grid point the page opens on (of every point's: --point's)
        "rerun": manifest.get("rerun") or "",  # a merged dataset's is None
        "record_every_s": manifest["points"][0]["config"].get("record_every_s"),
        "states": states,
        "leds": leds,
        "led_colours": {k: style.LED_COLOURS.get(k, "#4d4d4d") for k in leds},
        "led_meanings": {k: style.LED_MEANINGS.get(k, k) for k in leds},
        "colours": {
            k: getattr(style, k)
            for k in (
                "FLOOR",
                "WALL",
                "NEST",
                "SUCCESS_RING",
                "PREY",
                "PREY_EDGE",
                "PREY_PATH",
                "IR_RAY",
                "CAMERA",
                "ROBOT_EDGE",
            )
        },
        "points": points,
        "trials": out_trials,
    }


def render(data: dict, initial: int = 0) -> str:
    """The HTML page of `data` (page_data), opening on data['trials'][initial]."""
    blob = json.dumps({**data, "initial": initial}, separators=(",", ":"), allow_nan=False)
    blob = blob.replace("</", "<\\/")  # never closes the script element early
    title = html.escape(f"swarmvec viewer: {data['out']}")
    return (
        _PAGE.replace("__TITLE__", title)
        .replace("__STYLE__", _CSS)
        .replace("__DATA__", blob)
        .replace("__SCRIPT__", _JS)
    )


def write(
    out: str | Path,
    point: int | None = None,
    trial: int | None = None,
    max_frames: int = MAX_FRAMES,
    dest: str | Path | None = None,
    all_points: bool = False,
    master_seed: int | None = None,
    note=None,
) -> Path:
    """Write the viewer of `point`'s trials (every point's with `all_points`), opening on
    `trial` of `point` (default: its first), of a merged dataset under `master_seed` (default
    its first); `point` None: 0, or that seed's first where it ran none at 0, said in one line
    by `note` (page_data). Returns the file's path."""
    out = Path(out)
    if max_frames < 2:
        raise ResultsError(f"--max-frames {max_frames}: must be at least 2")
    # a page's own name only: a typo must not replace a run's tables or manifest
    if dest is not None and Path(dest).suffix.lower() != ".html":
        raise ResultsError(f"--out {dest}: must end in .html")
    notes: list[str] = []  # said once the page can be written
    data = page_data(out, point, max_frames, master_seed, all_points, notes.append)
    point = data["opens_on"]
    # a seed asked for by name has a name of its own: another seed's page is not replaced
    tag = "" if master_seed is None or data["master_seed"] is None else f"-seed{master_seed}"
    name = f"view{tag}.html" if all_points else f"view-point{point}{tag}.html"
    what = "--out " if dest is not None else ""
    dest = Path(dest) if dest is not None else out / name
    keys = [(t["point"], t["trial"]) for t in data["trials"]]
    if not keys:
        raise ResultsError(f"{out}: no recorded trials" + ("" if all_points else f" at point {point}"))
    have = sorted(k for p, k in keys if p == point)
    if not have:
        raise ResultsError(f"--point {point}: no recorded trials at point {point}")
    if trial is not None and trial not in have:
        raise ResultsError(
            f"--trial {trial}: no recorded trial {trial} at point {point}; it has "
            f"trials {have[0]}..{have[-1]}"
        )
    initial = keys.index((point, have[0] if trial is None else trial))
    _check_writable(dest, what + str(dest))
    for line in notes:
        tell(line, note)
    io.write_text(render(data, initial), dest)
    return dest


def _check_writable(dest: Path, what: str) -> None:
    # before rendering: a destination that cannot be written is said in one line, not as an OSError
    if dest.exists() and not dest.is_file():
        raise ResultsError(f"{what}: exists and is not a file")
    probe = dest.with_name(f".{dest.name}.probe-{os.getpid()}")
    try:
        probe.touch()
    except OSError as e:
        raise ResultsError(f"{what}: cannot write in {dest.parent} ({e.strerror or e})") from None
    probe.unlink(missing_ok=True)


def main(argv: list[str] | None = None) -> int:
    ap = cli.Parser(
        prog=PROG,
        description="Write a self-contained HTML page that "
        "plays the recorded trials of a sweep run with record=robots.",
    )
    ap.add_argument("out", help="results directory of a sweep")
    ap.add_argument(
        "--point",
        type=int,
        help=f"grid point whose trials to include; with --all-points, the one to open on {cli.POINT_DEFAULT}",
    )
    ap.add_argument("--trial", type=int, help="the trial to open on (default: the first)")
    ap.add_argument("--master-seed", type=int, help=cli.MASTER_SEED_HELP)
    ap.add_argument(
        "--all-points", action="store_true", help="include the trials of every grid point (a larger file)"
    )
    ap.add_argument(
        "--max-frames",
        type=int,
        default=MAX_FRAMES,
        help=f"at most this many frames per trial (default {MAX_FRAMES})",
    )
    ap.add_argument(
        "--out",
        type=cli.path,
        dest="dest",
        help="output file, ending in .html (default OUT/view-point{P}.html; OUT/view.html with --all-points; "
        "-seed{S} before the dot with --master-seed)",
    )
    args = ap.parse_args(argv)
    try:
        path = write(
            args.out,
            args.point,
            args.trial,
            args.max_frames,
            args.dest,
            args.all_points,
            args.master_seed,
            note=lambda line: print(note_line(PROG, line), file=sys.stderr, flush=True),
        )
    except (ResultsError, OSError) as e:
        print(error_line(PROG, e), file=sys.stderr)
        return 2
    print(path)
    return 0


_PAGE = """<!doctype html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>__TITLE__</title>
<style>__STYLE__</style>
</head>
<body>
<header><b>swarmvec</b> trial viewer <span id="run"></span></header>
<main>
  <aside>
    <label for="trials">Trials (&#10003; transported in time)</label>
    <select id="trials" size="24"></select>
  </aside>
  <section>
    <div id="stage"><canvas id="arena" aria-label="the arena"></canvas><div id="tip" hidden></div></div>
    <div id="controls">
      <button id="play" type="button">&#9654; Play</button>
      <input id="slider" type="range" min="0" max="0" value="0" step="1" aria-label="time">
      <span id="clock">t = 0.0 s</span>
      <label>speed <select id="speed">
        <option value="1">1&times;</option><option value="5">5&times;</option>
        <option value="10" selected>10&times;</option><option value="20">20&times;</option>
        <option value="50">50&times;</option></select></label>
      <label><input id="rays" type="checkbox"> IR rays</label>
      <label><input id="camera" type="checkbox"> camera range</label>
    </div>
    <div id="readout"></div>
  </section>
  <aside id="legend"></aside>
</main>
<script type="application/json" id="swarmvec-data">__DATA__</script>
<script>__SCRIPT__</script>
</body>
</html>
"""

_CSS = """
body { font: 14px system-ui, sans-serif; margin: 0; color: #222; background: #fafafa; }
header { padding: 8px 14px; background: #fff; border-bottom: 1px solid #ddd; }
header #run { color: #666; margin-left: 8px; }
main { display: flex; gap: 12px; padding: 10px; align-items: flex-start; }
aside { flex: 0 0 230px; }
aside label { display: block; margin-bottom: 4px; color: #555; }
#trials { width: 100%; font: 12px ui-monospace, monospace; }
section { flex: 1 1 auto; min-width: 480px; }
#stage { position: relative; }
#arena { background: #fff; border: 1px solid #ddd; display: block; }
#tip { position: absolute; pointer-events: none; background: rgba(20,20,20,.85); color: #fff;
       padding: 3px 7px; border-radius: 4px; font-size: 12px; white-space: nowrap; }
#controls { display: flex; gap: 10px; align-items: center; margin: 8px 0; flex-wrap: wrap; }
#slider { flex: 1 1 200px; }
#clock { font: 15px ui-monospace, monospace; min-width: 110px; }
#readout { font: 13px ui-monospace, monospace; white-space: pre-wrap; color: #333; }
#legend { flex: 0 0 250px; font-size: 13px; }
#legend div { display: flex; align-items: center; gap: 8px; margin: 3px 0; }
#legend i { display: inline-block; width: 14px; height: 14px; border: 1px solid #000;
            border-radius: 50%; flex: none; }
#legend i.ring { background: none !important; border: 2px dashed; }
#legend i.line { border: none; border-radius: 0; height: 3px; }
"""

_JS = r"""
"use strict";
const DATA = JSON.parse(document.getElementById("swarmvec-data").textContent);
const $ = (id) => document.getElementById(id);
const canvas = $("arena"), ctx = canvas.getContext("2d");
const C = DATA.colours;
// what the page drew last, for tests and for hover: in metres and in CSS pixels
const view = window.swarmview = { data: DATA, errors: [], drawn: null, trial: null, frame: 0 };
window.addEventListener("error", (e) => view.errors.push(String(e.message)));

let tr = null, geo = null, frame = 0, playing = false, simT = 0, lastTs = null;
let scale = 1, margin = 24;

function decode(t) {
  // millimetres and milliradians back to metres and radians
  const m = (a) => Float64Array.from(a, (v) => v / 1000);
  return Object.assign({}, t, { prey_x: m(t.prey_x), prey_y: m(t.prey_y), prey_th: m(t.prey_th),
    prey_speed: m(t.prey_speed),
    x: m(t.x), y: m(t.y), phi: m(t.phi) });
}

function resize() {
  // the arena as large as the stage's width and the window's height allow
  const dpr = window.devicePixelRatio || 1;
  const room = Math.max(320, window.innerHeight - 150);
  scale = Math.min(($("stage").clientWidth - 2 - 2 * margin) / geo.width_m,
                   (room - 2 * margin) / geo.height_m);
  const w = Math.round(geo.width_m * scale + 2 * margin);
  const h = Math.round(geo.height_m * scale + 2 * margin);
  canvas.style.width = w + "px";
  canvas.style.height = h + "px";
  canvas.width = Math.round(w * dpr);
  canvas.height = Math.round(h * dpr);
  ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
}

// metres (y up) to CSS pixels (y down)
const px = (x) => margin + x * scale;
const py = (y) => margin + (geo.height_m - y) * scale;

function circle(x, y, r, fill, stroke, width, dash) {
  ctx.beginPath();
  ctx.arc(px(x), py(y), r * scale, 0, 2 * Math.PI);
  if (fill) { ctx.fillStyle = fill; ctx.fill(); }
  if (stroke) { ctx.setLineDash(dash || []); ctx.lineWidth = width || 1; ctx.strokeStyle = stroke;
                ctx.stroke(); ctx.setLineDash([]); }
}

// a polygon prey's outline at pose (x, y, th), [[x, y], ...] in metres; null for a disc
function outline(x, y, th) {
  const v = geo.prey_vertices_m;
  if (!v) return null;
  const c = Math.cos(th), s = Math.sin(th);
  return v.map((p) => [x + c * p[0] - s * p[1], y + s * p[0] + c * p[1]]);
}
function drawPrey(x, y, th, fill, stroke, width, dash) {
  const q = outline(x, y, th);
  if (!q) { circle(x, y, geo.prey_radius_m, fill, stroke, width, dash); return; }
  ctx.beginPath();
  q.forEach((p, k) => (k ? ctx.lineTo(px(p[0]), py(p[1])) : ctx.moveTo(px(p[0]), py(p[1]))));
  ctx.closePath();
  if (fill) { ctx.fillStyle = fill; ctx.fill(); }
  if (stroke) { ctx.setLineDash(dash || []); ctx.lineWidth = width || 1; ctx.strokeStyle = stroke;
                ctx.stroke(); ctx.setLineDash([]); }
}

// ray casts as the engine's (world.ray_circle, world.ray_box): distance along the unit ray
function rayCircle(ox, oy, dx, dy, cx, cy, r) {
  const fx = ox - cx, fy = oy - cy, b = fx * dx + fy * dy, c = fx * fx + fy * fy - r * r;
  if (c <= 0) return 0;
  const disc = b * b - c;
  if (disc < 0 || b > 0) return Infinity;
  return -b - Math.sqrt(disc);
}
function raySegment(ox, oy, dx, dy, x0, y0, x1, y1) {
  const ex = x1 - x0, ey = y1 - y0, den = dx * ey - dy * ex;
  if (den === 0) return Infinity;
  const wx = x0 - ox, wy = y0 - oy, t = (wx * ey - wy * ex) / den, u = (wx * dy - wy * dx) / den;
  return t < 0 || u < 0 || u > 1 ? Infinity : t;
}
function rayObstacles(ox, oy, dx, dy) {
  let d = Infinity;
  for (const s of geo.segments) d = Math.min(d, raySegment(ox, oy, dx, dy, s[0], s[1], s[2], s[3]));
  for (const c of geo.discs) d = Math.min(d, rayCircle(ox, oy, dx, dy, c[0], c[1], c[2]));
  return d;
}
// geometry.ray_polygon: Cyrus-Beck against the counter-clockwise outline q; 0 from inside
function rayPolygon(ox, oy, dx, dy, q) {
  let tIn = 0, tOut = Infinity;
  for (let k = 0; k < q.length; k++) {
    const a = q[k], b = q[(k + 1) % q.length], ex = b[0] - a[0], ey = b[1] - a[1];
    const L = Math.hypot(ex, ey), nx = ey / L, ny = -ex / L;
    const num = (a[0] - ox) * nx + (a[1] - oy) * ny, den = dx * nx + dy * ny;
    if (den < 0) tIn = Math.max(tIn, num / den);
    else if (den > 0) tOut = Math.min(tOut, num / den);
    else if (num < 0) return Infinity;
  }
  return tIn > tOut ? Infinity : tIn;
}
function rayBox(ox, oy, dx, dy, w, h) {
  let tx = Infinity, ty = Infinity;
  if (dx > 0) tx = (w - ox) / dx; else if (dx < 0) tx = -ox / dx;
  if (dy > 0) ty = (h - oy) / dy; else if (dy < 0) ty = -oy / dy;
  return Math.max(Math.min(tx, ty), 0);
}
// the IR rays of every robot at frame f: [robot, sensor x, sensor y, end x, end y, length]
function rays(f) {
  const n = tr.n_robots, g = geo, out = [];
  const q = outline(tr.prey_x[f], tr.prey_y[f], tr.prey_th[f]);
  for (let i = 0; i < n; i++) {
    const x = tr.x[f * n + i], y = tr.y[f * n + i], phi = tr.phi[f * n + i];
    for (const side of [1, -1]) {
      const a0 = phi + side * g.ir_offset_rad;
      const sx = x + g.robot_radius_m * Math.cos(a0), sy = y + g.robot_radius_m * Math.sin(a0);
      for (let k = 0; k < g.ir_rays; k++) {
        const a = a0 + g.ir_opening_rad * (k / (g.ir_rays - 1) - 0.5);
        const dx = Math.cos(a), dy = Math.sin(a);
        let d = Math.min(rayBox(sx, sy, dx, dy, g.width_m, g.height_m),
                         q ? rayPolygon(sx, sy, dx, dy, q)
                           : rayCircle(sx, sy, dx, dy, tr.prey_x[f], tr.prey_y[f], g.prey_radius_m),
                         rayObstacles(sx, sy, dx, dy), g.ir_range_m);
        for (let j = 0; j < n; j++) {
          if (j !== i) d = Math.min(d, rayCircle(sx, sy, dx, dy, tr.x[f * n + j], tr.y[f * n + j],
                                                 g.robot_radius_m));
        }
        out.push([i, sx, sy, sx + d * dx, sy + d * dy, d]);
      }
    }
  }
  return out;
}
view.rays = (f) => rays(f === undefined ? frame : f);

function draw() {
  const g = geo, n = tr.n_robots, f = frame;
  const w = canvas.clientWidth, h = canvas.clientHeight;
  ctx.clearRect(0, 0, w, h);
  ctx.fillStyle = C.FLOOR;
  ctx.fillRect(px(0), py(g.height_m), g.width_m * scale, g.height_m * scale);
  ctx.lineWidth = 2; ctx.strokeStyle = C.WALL;
  ctx.strokeRect(px(0), py(g.height_m), g.width_m * scale, g.height_m * scale);
  circle(g.nest_x_m, g.nest_y_m, g.nest_radius_m, C.NEST);
  circle(g.nest_x_m, g.nest_y_m, g.success_dist_m, null, C.SUCCESS_RING, 1.5, [6, 4]);
  drawPrey(g.prey_start[0], g.prey_start[1], 0, null, C.PREY_EDGE, 1, [4, 4]);
  // the scenario's obstacles, in the walls' colour
  ctx.lineWidth = 3; ctx.lineCap = "round"; ctx.strokeStyle = C.WALL;
  for (const s of g.segments) {
    ctx.beginPath(); ctx.moveTo(px(s[0]), py(s[1])); ctx.lineTo(px(s[2]), py(s[3])); ctx.stroke();
  }
  ctx.lineCap = "butt";
  for (const c of g.discs) circle(c[0], c[1], c[2], C.WALL);
  // the prey's path so far
  ctx.beginPath();
  for (let k = 0; k <= f; k++) {
    if (k === 0) ctx.moveTo(px(tr.prey_x[k]), py(tr.prey_y[k]));
    else ctx.lineTo(px(tr.prey_x[k]), py(tr.prey_y[k]));
  }
  ctx.lineWidth = 2; ctx.strokeStyle = C.PREY_PATH; ctx.stroke();
  drawPrey(tr.prey_x[f], tr.prey_y[f], tr.prey_th[f], C.PREY, C.PREY_EDGE, 1);
  if ($("camera").checked) {
    for (let i = 0; i < n; i++) circle(tr.x[f * n + i], tr.y[f * n + i], g.camera_range_m, null,
                                       C.CAMERA, 1, [2, 3]);
  }
  if ($("rays").checked) {
    ctx.lineWidth = 1; ctx.strokeStyle = C.IR_RAY;
    for (const r of rays(f)) {
      ctx.beginPath(); ctx.moveTo(px(r[1]), py(r[2])); ctx.lineTo(px(r[3]), py(r[4])); ctx.stroke();
    }
  }
  const robots = [];
  for (let i = 0; i < n; i++) {
    const x = tr.x[f * n + i], y = tr.y[f * n + i], phi = tr.phi[f * n + i];
    const led = DATA.leds[tr.led[f * n + i]], state = DATA.states[tr.state[f * n + i]];
    circle(x, y, g.robot_radius_m, DATA.led_colours[led], C.ROBOT_EDGE, 1.5);
    ctx.beginPath(); ctx.moveTo(px(x), py(y));
    ctx.lineTo(px(x + g.robot_radius_m * Math.cos(phi)), py(y + g.robot_radius_m * Math.sin(phi)));
    ctx.lineWidth = 2; ctx.strokeStyle = C.ROBOT_EDGE; ctx.stroke();
    robots.push({ robot: i, x: x, y: y, phi: phi, px: px(x), py: py(y), r_px: g.robot_radius_m * scale,
                  state: state, led: led, colour: DATA.led_colours[led] });
  }
  const t = tr.t[f];
  view.frame = f;
  view.drawn = { point: tr.point, trial: tr.trial, frame: f, t: t, robots: robots,
                 prey: { x: tr.prey_x[f], y: tr.prey_y[f], th: tr.prey_th[f], px: px(tr.prey_x[f]),
                         py: py(tr.prey_y[f]), outline: outline(tr.prey_x[f], tr.prey_y[f], tr.prey_th[f]) },
                 nest: { px: px(g.nest_x_m), py: py(g.nest_y_m) },
                 floor: { px: px(g.width_m * 0.5), py: py(0.25) } };
  $("clock").textContent = "t = " + t.toFixed(1) + " s";
  const counts = {};
  for (const r of robots) counts[r.state] = (counts[r.state] || 0) + 1;
  const states = Object.entries(counts).map(([s, k]) => k + " " + s).join(", ");
  const end = tr.transported ? "reached the nest at " + tr.transport_time_s.toFixed(1) + " s" +
      (tr.success ? "" : " (after the time limit)") : "not transported";
  $("readout").textContent = "prey speed " + tr.prey_speed[f].toFixed(3) + " m/s" +
      (tr.pushers.length ? ", " + tr.pushers[f] + (tr.pushers[f] === 1 ? " robot" : " robots") +
                           " pushing" : "") + "\nFSM states: " + states +
      "\npoint " + tr.point + " (" + DATA.points[tr.point].label + "), trial " + tr.trial + ": " + end;
  $("slider").value = String(f);
}

function seek(f) { frame = Math.max(0, Math.min(tr.t.length - 1, f)); simT = tr.t[frame]; draw(); }

function select(k) {
  tr = decode(DATA.trials[k]);
  geo = DATA.points.find((p) => p.point === tr.point).geometry;
  legend();  // the prey's swatch is the selected point's shape
  view.trial = k;
  $("slider").max = String(tr.t.length - 1);
  $("trials").value = String(k);
  resize();
  seek(0);
}

function tick(ts) {
  if (!playing) return;
  if (lastTs !== null) simT += (ts - lastTs) / 1000 * Number($("speed").value);
  lastTs = ts;
  let f = frame;
  while (f + 1 < tr.t.length && tr.t[f + 1] <= simT) f++;
  frame = f; draw();
  if (f === tr.t.length - 1) { setPlaying(false); return; }
  requestAnimationFrame(tick);
}
function setPlaying(on) {
  playing = on; lastTs = null;
  $("play").innerHTML = on ? "&#10074;&#10074; Pause" : "&#9654; Play";
  if (on) { if (frame === tr.t.length - 1) seek(0); requestAnimationFrame(tick); }
}

// the legend's prey: a disc, or the selected point's polygon outline (at angle 0, y up)
function preySwatch() {
  const v = geo && geo.prey_vertices_m;
  if (!v) {
    return '<i id="prey-swatch" style="background:' + C.PREY + ';border-color:' + C.PREY_EDGE + '"></i>';
  }
  const r = Math.max(...v.map((p) => Math.hypot(p[0], p[1])));
  const pts = v.map((p) => (7 + 6.5 * p[0] / r).toFixed(2) + "," + (7 - 6.5 * p[1] / r).toFixed(2));
  return '<svg id="prey-swatch" width="14" height="14" style="flex:none"><polygon points="' + pts.join(" ") +
         '" fill="' + C.PREY + '" stroke="' + C.PREY_EDGE + '"/></svg>';
}

function legend() {
  const rows = DATA.leds.map((k) => '<div><i style="background:' + DATA.led_colours[k] + '"></i>' +
                                    DATA.led_meanings[k] + "</div>");
  rows.push('<div><i style="background:' + C.NEST + ';border-color:' + C.NEST + '"></i>nest</div>');
  rows.push('<div><i class="ring" style="border-color:' + C.SUCCESS_RING + '"></i>' +
            "success ring: the prey's " +
            "centre inside it counts as transported</div>");
  rows.push("<div>" + preySwatch() + "prey</div>");
  if (geo && (geo.segments.length || geo.discs.length))  // the selected point's own
    rows.push('<div><i class="line" style="background:' + C.WALL + '"></i>' +
              "obstacle (static, as the walls)</div>");
  rows.push('<div><i class="line" style="background:' + C.PREY_PATH + '"></i>prey path so far</div>');
  rows.push('<div><i class="line" style="background:' + C.IR_RAY + '"></i>IR ray (to what it hits)</div>');
  rows.push('<div><i class="ring" style="border-color:' + C.CAMERA + '"></i>camera range</div>');
  rows.push("<p>Hover over a robot for its FSM state.</p>");
  $("legend").innerHTML = "<b>Colours</b>" + rows.join("");
}

function hover(ev) {
  const rect = canvas.getBoundingClientRect(), mx = ev.clientX - rect.left, my = ev.clientY - rect.top;
  const tip = $("tip");
  const robots = view.drawn ? view.drawn.robots : [];
  const hit = robots.find((r) => Math.hypot(r.px - mx, r.py - my) <= r.r_px + 2);
  if (!hit) { tip.hidden = true; return; }
  tip.textContent = "robot " + hit.robot + ": " + hit.state + " (" + DATA.led_meanings[hit.led] + ")";
  tip.style.left = (mx + 12) + "px"; tip.style.top = (my + 12) + "px"; tip.hidden = false;
}

function init() {
  const seed = DATA.master_seed === null ? "" : " (master seed " + DATA.master_seed + ")";
  $("run").textContent = DATA.out + seed;
  const list = $("trials");
  DATA.trials.forEach((t, k) => {
    const o = document.createElement("option");
    o.value = String(k);
    // no-break spaces: an option's text collapses ordinary ones, and the columns must line up
    const time = t.transported ? t.transport_time_s.toFixed(1).padStart(6) + " s" : "     -  ";
    const text = (t.success ? "\u2713 " : "  ") + "p" + t.point + " trial " +
                 String(t.trial).padEnd(4) + time;
    o.textContent = text.replace(/ /g, "\u00a0");
    o.title = DATA.points[t.point].label;
    list.appendChild(o);
  });
  list.addEventListener("change", () => { setPlaying(false); select(Number(list.value)); });
  $("slider").addEventListener("input", () => { setPlaying(false); seek(Number($("slider").value)); });
  $("play").addEventListener("click", () => setPlaying(!playing));
  $("rays").addEventListener("change", draw);
  $("camera").addEventListener("change", draw);
  canvas.addEventListener("mousemove", hover);
  canvas.addEventListener("mouseleave", () => { $("tip").hidden = true; });
  window.addEventListener("resize", () => { resize(); draw(); });
  document.addEventListener("keydown", (e) => {
    if (e.target.tagName === "SELECT") return;
    if (e.key === " ") { e.preventDefault(); setPlaying(!playing); }
    if (e.key === "ArrowRight") seek(frame + 1);
    if (e.key === "ArrowLeft") seek(frame - 1);
  });
  select(DATA.initial);
}
init();
"""


if __name__ == "__main__":
    sys.exit(main())
