"""The command line shared by the optimisation studies (study_fastest.py, study_calibrate.py):
python experiments/study_NAME.py [--size full|reduced|timing] [--seed S] [--out DIR] [--quiet]
"""

from __future__ import annotations

from pathlib import Path

from swarmvec import cli, io
from swarmvec import optimize as opt
from swarmvec.errors import ConfigError


def optimize_or_load(overrides: list[str], out: Path, **kw) -> opt.OptimizeResult:
    """swarmvec.optimize into `out`, or, when `out` holds this very optimisation finished
    (the same settings, configs and code), what it found: a rerun after an interruption
    keeps what is done. A finished optimisation of other settings there is refused (a
    ConfigError naming what differs), never read back as this one."""
    try:
        return opt.optimize(overrides, out=out, **kw)
    except opt.Finished:
        return opt.load(out)


def main(name: str, doc: str, sizes: dict, run, argv=None) -> int:
    """Parse the study's arguments, `run(out, size, seed, quiet)` -> its summary text, print it
    and write it to OUT/summary.txt."""
    ap = cli.ScriptParser(name, description=doc.split("\n\n")[0])
    ap.add_argument("--size", choices=sorted(sizes), default="full")
    ap.add_argument("--seed", type=cli.SEED, default=0)
    ap.add_argument("--out", type=cli.path, default=None, help=f"default: results/{name}[-SIZE]")
    ap.add_argument("--quiet", action="store_true")
    a = ap.parse_args(argv)
    out = Path(a.out) if a.out else Path("results") / (name + ("" if a.size == "full" else f"-{a.size}"))
    # where the study writes, before it runs (it was a traceback, or said as the optimiser's out=)
    if out.exists() and not out.is_dir():
        return ap.fail(f"--out {out}: exists and is not a directory; give a directory", 74)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        return ap.fail(f"--out {out}: cannot write there ({e.strerror or e}); give a writable directory", 74)
    try:
        text = run(out, a.size, a.seed, a.quiet)
    except ConfigError as e:  # one line, as swarmvec's commands say it
        return ap.fail(e)
    io.write_text(text + "\n", out / "summary.txt")
    print(text)
    return 0
