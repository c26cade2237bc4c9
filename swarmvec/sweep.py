"""The command: run a grid of experiments in one engine batch.

    python -m swarmvec.sweep prey_mass=3,4.5 recruit=on,off
    python -m swarmvec.sweep prey_mass=3 recruit=off trials=200 seed=7 out=results/my-run
    python -m swarmvec.sweep -m prey_mass=3,4.5 hydra/launcher=...   # one Hydra job per point

Without -m the grid is expanded here (Hydra's override grammar) and every trial of every
point runs in one batch. With -m/--multirun Hydra's sweeper and launcher run one job per
grid point, each a run of this same code writing to its job directory.
Bad input: one line on stderr naming the key, exit code 2, nothing written.
Interrupted (Ctrl-C, SIGTERM; exit 130/143) or killed, a run with out=DIR keeps the trials
it finished in DIR; the same command again resumes it (see api.execute).
"""
from __future__ import annotations

import signal
import sys
import threading
from contextlib import contextmanager
from datetime import datetime
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode
from omegaconf import OmegaConf

from . import analysis
from .api import Interrupted, execute, plan_of, settle
from .config import ConfigError, compose_one, conf_dir, keys_help, plan_of_job
from .io import ResultsError
from .params import get

PROG = "python -m swarmvec.sweep"
EXIT_USAGE = 2
# Hydra's flags that take a value (so it is not taken for an override when checking a -m grid)
_HYDRA_VALUE_FLAGS = {"-cp", "--config-path", "-cn", "--config-name", "-cd", "--config-dir",
                      "--experimental-rerun", "-c", "--cfg", "-p", "--package", "-i", "--info"}

_MAIN_KEYS = [
    ("prey_mass", "kg; the thesis ran 3 and 4.5"),
    ("recruit", "recruitment (thesis 3.3.3)"),
    ("n_robots", "swarm size"),
    ("trials", "trials per grid point"),
    ("seed", "master seed; trial k's seed is derived from it and k"),
    ("out", "output directory; null: a new one under results/"),
    ("quiet", "true: no progress bar"),
    ("record", "robots adds robots.parquet (replays)"),
    ("record_every_s", "trajectory sample interval, s"),
    ("sim.max_steps", "step cap (50000 = 500 s)"),
    ("sim.time_limit_s_per_kg", "success time limit per kg of prey"),
    ("controller.strategy", "the controller's strategy"),
]


def help_text() -> str:
    cfg = compose_one([])
    types = dict(keys_help())
    lines = [
        f"usage: {PROG} [KEY=VALUE | KEY=A,B,... ...] [-m] [--cfg] [-h]",
        "",
        "Runs every trial of every grid point in one engine batch, writes trials.parquet,",
        "trajectories.parquet, manifest.json and config.yaml to out/, and prints the",
        "thesis's Tables 4.3/4.4 for the grid. Overrides use Hydra's grammar: a=1,2 or",
        "a=range(1,4) or a=choice(x,y) sweep a key; group=glob(*) sweeps a config group.",
        "",
        "main keys (KEY=default  meaning [type]):",
    ]
    for key, what in _MAIN_KEYS:
        default = OmegaConf.to_yaml({"v": get(cfg, key)}).strip()[3:]     # YAML spelling: true, null
        lines.append(f"  {key + '=' + default:<30} {what} [{types[key]}]")
    lines += [
        "",
        "config groups: arena, robot, prey, sensors, controller (option: thesis). Every other",
        "parameter is set by its path, e.g. robot.motor.gear_ratio=25 or",
        f"sensors.ir.noise_sigma=0,0.05,0.1; list them all with: {PROG} --cfg",
        "",
        "options:",
        "  -h, --help        this text",
        "  --cfg             print the composed config of each grid point and exit",
        "  -m, --multirun    hand the grid to Hydra's sweeper/launcher: one job (one batch)",
        "                    per grid point, each writing to its Hydra job directory",
        "",
        "examples:",
        f"  {PROG} prey_mass=3,4.5 recruit=on,off",
        f"  {PROG} prey_mass=3 recruit=off trials=200 seed=7 out=results/my-run",
        f"  {PROG} n_robots=range(3,8) trials=20 quiet=true",
        "then: python -m swarmvec.plots OUT; python -m swarmvec.replay OUT --trial 0 (record=robots)",
    ]
    return "\n".join(lines)


def default_out(root: Path | str = "results") -> Path:
    """The base name of a new directory under `root`; io.prepare_out(unique=True) makes it
    unique when the run starts (so a failed run leaves nothing)."""
    return Path(root) / datetime.now().strftime("sweep-%Y%m%d-%H%M%S")


def fail(msg: str) -> int:
    print(f"{PROG.split()[-1]}: error: {' '.join(str(msg).split())}", file=sys.stderr)
    return EXIT_USAGE


class _Terminated(KeyboardInterrupt):
    def __init__(self, signum):
        super().__init__(signum)
        self.signum = signum


@contextmanager
def _sigterm_interrupts():
    """SIGTERM stops the run like Ctrl-C (between chunks), so finished trials are kept."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        raise _Terminated(signum)
    before = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, before)


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not all(isinstance(a, str) for a in argv):
        return fail("arguments must be strings")
    bad = [a for a in argv if "\x00" in a]
    if bad:
        return fail(f"{bad[0]!r}: contains a NUL character")
    if "-h" in argv or "--help" in argv:
        print(help_text())
        return 0
    if "-m" in argv or "--multirun" in argv:
        return _multirun(argv)
    show_cfg = "--cfg" in argv
    argv = [a for a in argv if a != "--cfg"]
    flags = [a for a in argv if a.startswith("-")]
    if flags:
        return fail(f"{flags[0]}: unknown option; options are -h/--help, --cfg, -m/--multirun "
                    f"(settings are KEY=VALUE, e.g. trials=10)")
    try:
        plan = plan_of(argv)
        if show_cfg:
            for p in plan.points:
                print(f"# point {p.index}: {' '.join(p.overrides)}")
                print(OmegaConf.to_yaml(OmegaConf.create(p.config)))
            return 0
        settings = settle(plan, {})
        unique = settings["out"] is None
        if unique:
            settings["out"] = str(default_out())
        with _sigterm_interrupts():
            res = execute(plan, settings, argv=[PROG, *argv], unique_out=unique)
    except (ConfigError, ResultsError) as e:
        return fail(str(e))
    except Interrupted as e:
        name = "SIGTERM" if e.signum == signal.SIGTERM else "interrupted"
        if e.out is None:
            msg = f"{name}; nothing written"
        else:
            again = "the same command" if not unique else f"the same command with out={e.out}"
            msg = (f"{name}; {e.done} of {e.total} trials are saved in {e.out}; run {again} "
                   f"to resume")
        print(f"{PROG.split()[-1]}: {msg}", file=sys.stderr)
        return 128 + int(e.signum)
    except KeyboardInterrupt:
        print(f"{PROG.split()[-1]}: interrupted; nothing written", file=sys.stderr)
        return 130
    print(analysis.format_summary(analysis.summary(res.trials)))
    effect = analysis.format_recruit_effect(analysis.recruit_effect(res.trials))
    if effect:
        print("\n" + effect)
    print(f"\n{res.manifest['n_trials']} trials in {res.manifest['wall_time_s']:.1f} s; "
          f"results in {res.out}")
    return 0


# ---- -m / --multirun: Hydra's sweeper and launcher, one job per grid point ----------------

def _multirun(argv: list[str]) -> int:
    overrides, skip = [], False
    for a in argv:
        if skip:
            skip = False
        elif a in _HYDRA_VALUE_FLAGS:
            skip = True
        elif not a.startswith("-"):
            overrides.append(a)
    try:       # the same one-line errors as without -m, before Hydra starts any job
        plan_of(overrides, multirun=True)
    except ConfigError as e:
        return fail(str(e))
    sys.argv = [sys.argv[0], *argv]
    hydra_main()
    return 0


@hydra.main(config_path=str(conf_dir()), config_name="config", version_base="1.3")
def hydra_main(cfg) -> None:
    """One Hydra job: its overrides are one grid point, run as a batch of `trials` trials."""
    hc = HydraConfig.get()
    task = [o for o in hc.overrides.task if o.partition("=")[0].lstrip("+~") != "out"]
    out = Path(hc.runtime.output_dir)
    if cfg.out is not None:      # a shared out= would make every job write the same files
        out = Path(cfg.out) / str(hc.job.num) if hc.mode == RunMode.MULTIRUN else Path(cfg.out)
    try:
        plan = plan_of_job(cfg, task)
        settings = settle(plan, {"out": str(out)})
        res = execute(plan, settings, argv=[PROG, *sys.argv[1:]])
    except ConfigError as e:
        sys.exit(fail(str(e)))
    print(analysis.format_summary(analysis.summary(res.trials)))
    print(f"results in {res.out}")


if __name__ == "__main__":
    sys.exit(main())
