"""The command: run a grid of experiments in one engine batch.

    python -m swarmvec.sweep prey_mass=3,4.5 recruit=on,off
    python -m swarmvec.sweep prey_mass=3 recruit=off trials=200 seed=7 out=results/my-run
    python -m swarmvec.sweep -m prey_mass=3,4.5 hydra/launcher=...   # one Hydra job per point

Without -m the grid is expanded here (Hydra's override grammar) and every trial of every
point runs in one batch. With -m/--multirun Hydra's sweeper and launcher run one job per
grid point, each a run of this same code writing to its job directory (with out=DIR: to
DIR/0, DIR/1, ..., Hydra's own records under DIR/.hydra).

Exit codes (also in --help): 0 done; 2 bad input (one line naming the key, nothing
written); 74 the results directory could not be written (disk full, read-only, I/O error:
fix that and run the same command, it resumes); 75 another run is writing to the same out;
70 out of memory or an unexpected error (a bug); 130/143 interrupted (Ctrl-C / SIGTERM; the
same command resumes); 141 stdout closed early (`| head`). Every failure is one line on
stderr, never a traceback.

The heavy imports (Hydra, Numba, pandas) happen inside main(), so that a Ctrl-C while they
load is an ordinary interruption: they run with Ctrl-C and SIGTERM held off (interrupts.held)
and the signal is delivered as soon as they are in. (Raised at whatever line an import was
on, it landed inside OmegaConf - Hydra builds its configs as it is imported - and came out as
an AttributeError with a traceback, or in a __del__ that swallowed it and the run went on.)
"""

from __future__ import annotations

import _thread
import gc
import os
import signal
import sys
import textwrap
import threading
import time
from contextlib import contextmanager
from datetime import datetime
from pathlib import Path

from . import interrupts  # the standard library only: light
from .errors import EXIT_PIPE, command_name, error_line  # light too
from .errors import printed as _print  # a closed stdout (| head) ends it quietly

PROG = "python -m swarmvec.sweep"
NAME = command_name(PROG)
EXIT_USAGE = 2
EXIT_IO = 74  # sysexits.h EX_IOERR
EXIT_BUSY = 75  # sysexits.h EX_TEMPFAIL: try again later
EXIT_BUG = 70  # sysexits.h EX_SOFTWARE: an error swarmvec did not expect (a bug)
EXIT_CLUSTER = 69  # sysexits.h EX_UNAVAILABLE: the cluster cannot be reached or has no usable worker
# -m: the keys the sweep varies, in every job's Hydra config (hydra.job.env_set): its grid columns
GRID_ENV = "SWARMVEC_MULTIRUN_GRID"
# Hydra's command-line options (hydra/_internal/utils.py, get_args_parser; a test checks
# it): name -> (its short spelling, its value: "" none, "1" any one, or the choices it takes)
_CFG_CHOICES = ("job", "hydra", "all")
_INFO_CHOICES = ("all", "config", "defaults", "defaults-tree", "plugins", "searchpath")
_HYDRA_OPTIONS = {
    "--help": ("-h", ""),
    "--hydra-help": (None, ""),
    "--version": (None, ""),
    "--cfg": ("-c", _CFG_CHOICES),
    "--resolve": (None, ""),
    "--package": ("-p", "1"),
    "--run": ("-r", ""),
    "--multirun": ("-m", ""),
    "--shell-completion": ("-sc", ""),
    "--config-path": ("-cp", "1"),
    "--config-name": ("-cn", "1"),
    "--config-dir": ("-cd", "1"),
    "--experimental-rerun": (None, "1"),
    "--info": ("-i", _INFO_CHOICES),
}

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
    ("cluster", "null: one process; local, tcp://HOST:PORT, slurm, pbs: shards on Dask"),
    ("workers", "cluster=local: processes (null: one per core); slurm/pbs: jobs"),
    ("shard_trials", "trials per shard (null: chosen for the grid and workers)"),
]


def help_text() -> str:
    from .config import compose_one, keys_help
    from .params import get

    cfg = compose_one([])
    types = dict(keys_help())
    lines = [
        f"usage: {PROG} [KEY=VALUE | KEY=A,B,... ...] [--config-dir DIR] [-m] [--cfg] [-h] [--hydra-help]",
        f"       {PROG} --version",
        "",
        "Runs every trial of every grid point in one engine batch, writes trials.parquet,",
        "trajectories.parquet, manifest.json and config.yaml to out/, and prints the",
        "thesis's Tables 4.3/4.4 for the grid. Overrides use Hydra's grammar: a=1,2 or",
        "'a=range(1,4)' or 'a=choice(x,y)' sweep a key; 'group=glob(*)' sweeps a config",
        "group (in quotes: a shell reads the brackets and the star).",
        "",
        "main keys (KEY=default  meaning [type]):",
    ]
    for key, what in _MAIN_KEYS:
        default = _yaml({"v": get(cfg, key)}).strip()[3:]  # YAML spelling: true, null
        lines.append(f"  {key + '=' + default:<30} {what} [{types[key]}]")
    lines += [
        "",
        *textwrap.wrap(
            "config groups: arena, robot, prey, sensors, controller (option: thesis); "
            "scenario, the world (thesis, obstacles, polygon, large; docs/scenarios.md); and "
            f"strategy, the controller's states and transitions (options: {', '.join(_strategies())}; "
            "strategy=a,b and scenario=a,b sweep). Every other parameter is set by its path, "
            "e.g. robot.motor.gear_ratio=25 or sensors.ir.noise_sigma=0,0.05,0.1; list them all "
            f"with: {PROG} --cfg",
            88,
        ),
        "",
        "options:",
        "  -h, --help        this text",
        "  --cfg [job]       print the composed config of each grid point and exit",
        "  --config-dir DIR  also look for config options in DIR, e.g. DIR/strategy/mine.yaml",
        "                    or DIR/scenario/mine.yaml (repeatable; docs/strategies.md,",
        "                    docs/scenarios.md)",
        "  -m, --multirun    hand the grid to Hydra's sweeper/launcher: one job (one batch)",
        "                    per grid point, each writing to its Hydra job directory",
        "                    (with out=DIR: DIR/0, DIR/1, ...); it takes one --config-dir,",
        "                    and none of Hydra's --cfg, --info, --run, --shell-completion",
        "  --hydra-help      Hydra's own help",
        "  --version         swarmvec's version, git commit, engine source hash and libraries",
        "  (a long option may be shortened where no other begins the same: --config-d DIR)",
        "",
        "out=DIR: finished trials are saved as they complete; if the run stops (Ctrl-C, kill,",
        "power cut, full disk), the same command resumes it. One run at a time per DIR.",
        "",
        "cluster=local (or tcp://HOST:PORT, slurm, pbs; pip install 'swarmvec[dask]'): the",
        "trials run as shards (grid point, trial range) on Dask workers, with the numbers of",
        "one batch, bit for bit; out/ then holds one dataset per table partitioned by grid",
        "point (trials/point=P/...), which analysis, plots and swarmvec.merge read.",
        "",
        "exit codes:",
        "  0    done",
        f"  {EXIT_USAGE}    bad input: one line naming the key; nothing written",
        f"  {EXIT_IO}   out could not be written (disk full, read-only, I/O error); the trials",
        "       finished so far are kept: fix it and run the same command to resume",
        f"  {EXIT_BUSY}   another run is writing to the same out; wait, or give another out",
        f"  {EXIT_CLUSTER}   cluster=: no scheduler there, no worker, or no worker computing this",
        "       machine's numbers (canary); nothing is lost: the same command resumes",
        f"  {EXIT_BUG}   out of memory, shards that failed on the workers after their retries, or",
        "       an error swarmvec did not expect (a bug; the line says so; SWARMVEC_DEBUG=1",
        "       shows the traceback)",
        "  130  interrupted (Ctrl-C), 143 terminated (SIGTERM): the same command resumes",
        f"  {EXIT_PIPE}  stdout was closed early (e.g. | head); the results are written",
        "",
        "examples:",
        f"  {PROG} prey_mass=3,4.5 recruit=on,off",
        f"  {PROG} prey_mass=3 recruit=off trials=200 seed=7 out=results/my-run",
        f"  {PROG} 'n_robots=range(3,8)' trials=20 quiet=true",
        f"  {PROG} scenario=thesis,obstacles prey_mass=3",
        "then: python -m swarmvec.plots OUT; python -m swarmvec.replay OUT --trial 0 (record=robots)",
    ]
    return "\n".join(lines)


def _strategies() -> list[str]:
    from .config import conf_dir

    return sorted(p.stem for p in (conf_dir() / "strategy").glob("*.yaml"))


def default_out(root: Path | str = "results") -> Path:
    """The base name of a new directory under `root`; outdir.claim(unique=True) makes it
    unique when the run starts (so a failed run leaves nothing)."""
    return Path(root) / datetime.now().strftime("sweep-%Y%m%d-%H%M%S")


def _interrupted_line(e, what: str, of: str, resume: str) -> str:
    """What a stopped run (api.Interrupted `e`) leaves: `what` had finished, or nothing, or
    e.done of its trials (`of`: whose) saved, then `resume`."""
    name = "SIGTERM" if e.signum == signal.SIGTERM else "interrupted"
    if e.complete:
        return f"{name} after {what} had finished: all {e.total} trials are in {e.out}"
    if e.out is None:
        return f"{name}; nothing written"
    return f"{name}; {e.done} of {e.total} trials{of} are saved in {e.out}; {resume}"


def _say(msg: str) -> None:
    _line(f"{NAME}: {msg}")


def _line(text: str) -> None:
    try:
        print(" ".join(str(text).split()), file=sys.stderr, flush=True)
    except (OSError, ValueError):
        pass


def _yaml(d: dict) -> str:
    """OmegaConf's YAML of a plain dict, not cut half-way by a signal (interrupts.py)."""
    from omegaconf import OmegaConf

    from .interrupts import held

    with held():
        return OmegaConf.to_yaml(OmegaConf.create(d))


def fail(msg: str, code: int = EXIT_USAGE) -> int:
    _line(error_line(PROG, msg))
    return code


class _Terminated(KeyboardInterrupt):
    def __init__(self, signum):
        super().__init__(signum)
        self.signum = signum


@contextmanager
def _signals(restore: bool = True):
    """SIGTERM stops the run like Ctrl-C (between chunks), so finished trials are kept;
    after the first SIGINT/SIGTERM further ones are ignored, so the run's cleanup and its
    one-line message are not cut short. With restore=False (the command's process) signals
    stay ignored after main returns: one that arrives while the interpreter exits does not
    turn a finished run's exit code into a kill."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    fired, raised, in_hook, over = [], [], [], []

    def handler(signum, frame):
        if in_hook:  # the resent signal came before the hook returned: raised here it is dropped again
            _send_later(signum, over)
            return
        if fired:
            return
        fired.append(signum)
        raised.append(KeyboardInterrupt() if signum == signal.SIGINT else _Terminated(signum))
        raise raised[-1]

    # Python runs the handler wherever the main thread is, also inside a __del__ (llvmlite's
    # ObjectRef, while Numba compiles): there the exception is printed as "Exception ignored"
    # with a traceback and dropped, and the run went on. Such a one is sent again from another
    # thread, so that it lands once the finalizer has returned (again, should it not have)
    unraisable = sys.unraisablehook

    def hook(u):
        if raised and u.exc_value is raised[-1] and fired and fired[-1] is not None:
            signum = getattr(u.exc_value, "signum", signal.SIGINT)  # _Terminated is a KeyboardInterrupt
            fired.clear()
            in_hook.append(1)
            try:
                _send_later(signum, over)
            finally:
                in_hook.clear()
            return
        unraisable(u)

    before = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    sys.unraisablehook = hook
    try:
        yield
    finally:
        fired.append(None)
        over.append(1)  # the run is over: nothing left to stop
        sys.unraisablehook = unraisable
        for s, h in before.items():
            # SIG_IGN, not a Python handler: the interpreter resets those to the default
            # while it shuts down, and SIG_IGN it keeps
            signal.signal(s, h if restore else signal.SIG_IGN)


def _send_later(signum: int, over: list) -> None:
    """Sends the main thread `signum` in 1 ms from a new thread, unless `over` by then. A bare
    thread, not threading.Timer: Timer.start() waits for its thread to run, and under load the
    signal came during that wait, inside the hook, where it was dropped (CI, 2026-12-17)."""

    def send():
        time.sleep(0.001)
        if not over:
            _thread.interrupt_main(signum)

    _thread.start_new_thread(send, ())


def main(argv: list[str] | None = None, _restore_signals: bool = True) -> int:
    """The command; returns its exit code (see the module docstring)."""
    state: dict = {}
    try:
        with _signals(_restore_signals):
            return _main(list(sys.argv[1:] if argv is None else argv), state)
    except KeyboardInterrupt as e:
        # outside a run (the imports, the composition, the printing of the table)
        signum = getattr(e, "signum", signal.SIGINT)
        name = "SIGTERM" if signum == signal.SIGTERM else "interrupted"
        res = state.get("result")
        _say(
            f"{name}; nothing written"
            if res is None
            else f"{name}; the run had finished: all results are in {res.out}"
        )
        return 128 + int(signum)


def _main(argv: list[str], state: dict) -> int:
    if not all(isinstance(a, str) for a in argv):
        return fail("arguments must be strings")
    bad = [a for a in argv if "\x00" in a]
    if bad:
        return fail(f"{bad[0]!r}: contains a NUL character")
    argv = _long_flags(argv)
    if isinstance(argv, str):
        return fail(argv)
    if "-h" in argv or "--help" in argv:
        return _help()
    if "--version" in argv:  # with or without -m: swarmvec's, with Hydra's among the libraries
        from .about import text

        return _print(text)
    if any(a.partition("=")[0] in ("-m", "--multirun") for a in argv):  # --multirun=x too: its line
        return _multirun(argv)
    # the directories first: --config-dir --cfg is a flag without its directory
    argv, dirs = _config_dir_flags(argv)
    if isinstance(argv, str):
        return fail(argv)
    if "--hydra-help" in argv:
        return _hydra_help(dirs)
    shown = _cfg_flag(argv)
    if isinstance(shown, str):
        return fail(shown)
    show_cfg, argv = shown
    argv = _config_name_flags(argv)
    if isinstance(argv, str):
        return fail(argv)
    flags = [a for a in argv if a.startswith("-")]
    if flags:
        return fail(
            f"{_as_typed(flags[0])}: unknown option; options are -h/--help, --cfg, --config-dir DIR, "
            f"--version, -m/--multirun (settings are KEY=VALUE, e.g. trials=10)"
        )
    with interrupts.held():  # a signal while Hydra is imported: delivered once it is in
        from .config import config_dirs
        from .errors import ConfigError

    try:
        with config_dirs(dirs):
            return _run(argv, show_cfg, state, dirs)
    except ConfigError as e:
        return fail(str(e))


class _Spelled(str):
    """An option _long_flags spelled out (--version), remembering the word typed (--ver)."""

    typed: str


def _long_flags(argv: list[str]):
    """argv with each unambiguous abbreviation of one of Hydra's long options spelled out
    (--config-d DIR -> --config-dir DIR, --mul -> --multirun, --hel -> --help), with and
    without -m alike, as Hydra's argparse reads -m's command line and cli.Parser the other
    commands'; or the line refusing an ambiguous one, naming the options it could be. A
    line about a spelled-out one says what was typed (_as_typed)."""
    out = []
    for a in argv:
        given, eq, value = a.partition("=")
        if a.startswith("--") and len(given) > 2 and given not in _HYDRA_OPTIONS:
            hits = [name for name in _HYDRA_OPTIONS if name.startswith(given)]
            if len(hits) > 1:
                return f"{given}: ambiguous option; it could be {', '.join(hits)}: give the whole name"
            if hits:
                typed, a = a, _Spelled(hits[0] + eq + value)
                a.typed = typed
        out.append(a)
    return out


def _as_typed(a: str, value: bool = True) -> str:
    """A word of the command line as the user typed it, for a line about it: a shortened
    option with the one it stands for, "--ver (--version)", "--mul=x (--multirun)" (value
    False: without its =value, "--cf (--cfg)" of --cf=x)."""
    typed = getattr(a, "typed", None)
    if typed is None:
        return a if value else a.partition("=")[0]
    return f"{typed if value else typed.partition('=')[0]} ({a.partition('=')[0]})"


def _help() -> int:
    with interrupts.held():  # it imports Hydra and composes the defaults
        text = help_text()
    return _print(lambda: text)


def _hydra_help(dirs: list[str]) -> int:
    """Hydra's own --hydra-help, with the users' config directories. Without the overrides:
    Hydra composes its help as one run, which a sweep's a=1,2 cannot be."""
    with interrupts.held():
        from .config import config_dirs
        from .errors import ConfigError

    try:
        with config_dirs(dirs):  # a missing one: the one line, not Hydra's error
            pass
    except ConfigError as e:
        return fail(str(e))
    path = ",".join(_quoted("file://" + str(Path(d).expanduser().resolve()), always=True) for d in dirs)
    sys.argv = [sys.argv[0], "--hydra-help", *([f"hydra.searchpath=[{path}]"] if dirs else [])]
    try:
        _hydra_main()()
    except SystemExit as e:  # Hydra exits after its help
        return e.code if isinstance(e.code, int) else 1
    return 0


def _cfg_flag(argv: list[str]):
    """Without -m: (whether --cfg was given, argv without it), or an error line. Hydra's
    --cfg job / -c job is --cfg: every grid point's config; such a run has no Hydra config."""
    rest, show, i = [], False, 0
    while i < len(argv):
        a = argv[i]
        i += 1
        given, eq, value = a.partition("=")
        if given not in ("--cfg", "-c"):
            rest.append(a)
            continue
        if not eq:
            if i < len(argv) and argv[i] in _CFG_CHOICES:
                value = argv[i]
                i += 1
            elif given == "-c":  # Hydra's -c needs its value: an unknown option here
                rest.append(a)
                continue
            else:
                value = "job"
        if value in ("hydra", "all"):
            return (
                f"{_as_typed(a, value=False)} {value}: a run without -m has no Hydra config to show; "
                f"--cfg (or --cfg job) prints every grid point's config"
            )
        if value != "job":
            return f"{_as_typed(a)}: {given} takes job or no value (--cfg prints every grid point's config)"
        show = True
    return show, rest


def _config_dir_flags(argv: list[str]):
    """(argv without the --config-dir/-cd DIR flags, the DIRs), or an error line. The
    directory is the next word unless that is an option (as -m's, _hydra_args), or the
    flag's own =DIR."""
    rest, dirs, i = [], [], 0
    while i < len(argv):
        a = argv[i]
        i += 1
        flag, eq, d = a.partition("=")
        if flag not in ("--config-dir", "-cd"):
            rest.append(a)
            continue
        tokens = [a]
        if not eq:
            d = argv[i] if i < len(argv) and not argv[i].startswith("-") else None
            if d is not None:
                tokens.append(d)
                i += 1
        bad = _no_directory(tokens, d)
        if bad:
            return bad, []
        dirs.append(d)
    if dirs and any(a.startswith("hydra.searchpath=") for a in rest):
        return "--config-dir and hydra.searchpath=: give the directories one way", []
    return rest, dirs


def _no_directory(tokens: list[str], value: str | None) -> str | None:
    """The error line of a --config-dir/-cd flag (its `tokens` as given) without a directory:
    none, an empty one (Hydra's abspath("") would be the working directory) or an option
    for one; else None."""
    if value is not None and value.strip() and not value.startswith("-"):
        return None
    return f"{' '.join(_as_typed(t) if t else repr(t) for t in tokens)}: needs a directory"


# As a command, the cyclic garbage collector is off while the run's modules are imported
# (Numba, pandas, Hydra: ~180,000 objects, no garbage; its passes over them took 0.18 s of a
# 1.2 s start), and those objects are then frozen out of the run's own passes (0.06 s).
_GC_OFF_FOR_IMPORTS = False

# As a command, Numba's import-time probe for BLAS is turned away: numba.np.arraymath imports
# scipy.linalg to find it (0.12-0.15 s of the start), and no kernel calls BLAS (no np.dot,
# np.linalg). The run's own code never compiles anything else, and scipy.linalg imports as
# usual once the run's modules are in.
_BLAS_PROBE = "scipy.linalg"
_blas_probe_turned_away = False


def _turn_away_blas_probe() -> None:
    global _blas_probe_turned_away
    if _BLAS_PROBE not in sys.modules:
        sys.modules[_BLAS_PROBE] = None  # an import of it raises ImportError
        _blas_probe_turned_away = True


def _imported() -> None:
    """The run's modules are imported: freeze what they made and collect again; let
    scipy.linalg be imported again."""
    global _blas_probe_turned_away
    if _blas_probe_turned_away and sys.modules.get(_BLAS_PROBE, 0) is None:
        del sys.modules[_BLAS_PROBE]
    _blas_probe_turned_away = False
    _collect_again()


def _collect_again() -> None:
    """Modules are imported: freeze what they made and collect again (the composition of a
    grid makes cyclic garbage, ~0.2 MB a point: 1 GB for 5,000 points with the collector off)."""
    if _GC_OFF_FOR_IMPORTS and not gc.isenabled():
        gc.freeze()
        gc.enable()


@contextmanager
def _importing():
    """The collector off while the engine's modules are imported (as a command), then on;
    the BLAS probe let through again (_imported). Once: a later -m job's imports are in, and
    freezing again would keep that job's cycles from ever being collected."""
    first = "swarmvec.api" not in sys.modules
    if first and _GC_OFF_FOR_IMPORTS:
        gc.disable()
    yield
    if first:
        _imported()


def _run(argv: list[str], show_cfg: bool, state: dict, dirs: list[str]) -> int:
    with interrupts.held():  # see _main
        from .errors import ClusterError, ConfigError, OutInUse, OutputError, ResultsError, ShardsFailed
        from .plans import ComposeProgress, Interrupted, grid_size, plan_of, settle

        _collect_again()  # before the grid is composed
    try:
        quiet = any(a.replace(" ", "").lower() in ("quiet=true", "quiet=on", "quiet=yes") for a in argv)
        bar = ComposeProgress(grid_size(argv), quiet or show_cfg)
        try:
            plan = plan_of(argv, progress=bar)
        finally:
            bar.close()
        if show_cfg:
            return _print(
                lambda: "\n".join(
                    f"# point {p.index}: {' '.join(p.overrides)}\n" + _yaml(p.config) for p in plan.points
                )
            )
        settings = settle(plan, {})
        # the command is checked: now Numba, pandas, pyarrow and the engine (a refused one
        # never waited for them)
        with interrupts.held(), _importing():
            from .api import execute
        unique = settings["out"] is None
        if unique:
            settings["out"] = str(default_out())
        flags = [f for d in dirs for f in ("--config-dir", d)]
        res = execute(plan, settings, argv=[PROG, *flags, *argv], unique_out=unique, read_back="trials")
    except (ConfigError, ResultsError) as e:
        return fail(str(e))
    except ClusterError as e:
        return fail(str(e), EXIT_CLUSTER)
    except ShardsFailed as e:
        return fail(str(e), EXIT_BUG)
    except OutputError as e:
        return fail(str(e), EXIT_IO)
    except OutInUse as e:
        return fail(str(e), EXIT_BUSY)
    except Interrupted as e:
        again = "the same command" if not unique else f"the same command with out={e.out}"
        _say(_interrupted_line(e, "the run", "", f"run {again} to resume"))
        return 128 + int(e.signum)
    except MemoryError:
        return fail(
            "out of memory while running; the trials finished so far are saved in out "
            "(the same command resumes); lower trials or raise record_every_s",
            EXIT_BUG,
        )
    except Exception as e:  # noqa: BLE001  (never a traceback; SWARMVEC_DEBUG=1 shows it)
        if os.environ.get("SWARMVEC_DEBUG"):
            raise
        return fail(
            f"unexpected {type(e).__name__}: {e} (a bug in swarmvec: please report this "
            f"line; SWARMVEC_DEBUG=1 shows the traceback)",
            EXIT_BUG,
        )
    state["result"] = res
    return _print(lambda: _report(res))


def _report(res) -> str:
    with interrupts.held():
        from . import analysis

    no_recruit = analysis.no_recruitment(res.manifest)
    lines = [analysis.format_summary(analysis.summary(res.trials, manifest=res.manifest), no_recruit)]
    effect = analysis.format_recruit_effect(
        analysis.recruit_effect(res.trials, no_recruit=no_recruit), no_recruit
    )
    if effect:
        lines.append("\n" + effect)
    lines.append("\n" + final_line(res.manifest, res.out))
    return "\n".join(lines)


def final_line(m: dict, out) -> str:
    """The last line: what this run computed, what it found already done, the wall time."""
    n, resumed = m["n_trials"], m.get("resumed_trials", 0)
    trials = lambda k: f"{k} trial{'s' if k != 1 else ''}"  # noqa: E731
    wall = f"{m['wall_time_s']:.1f} s"
    if resumed:
        rejected = len(m.get("rejected_parts") or [])
        redo = (
            f"; {rejected} saved chunk{'s' if rejected != 1 else ''} unusable, computed again"
            if rejected
            else ""
        )
        head = (
            f"{trials(n - resumed)} computed in {wall}, {resumed} found already done in out "
            f"(resumed){redo}; {n} in all"
        )
    else:
        head = f"{trials(n)} in {wall}"
    return f"{head}; results in {out}"


# ---- -m / --multirun: Hydra's sweeper and launcher, one job per grid point ----------------


def _multirun(argv: list[str]) -> int:
    with interrupts.held():  # see _main; the jobs import the engine (Hydra's launcher)
        from .errors import ConfigError, OutInUse
        from .plans import plan_of

        _collect_again()  # before the grid is composed (the jobs import the engine: _job)

    args = _hydra_args(argv)
    if isinstance(args, str):
        return fail(args)
    options, overrides = args
    given = _as_given(options)
    dirs = [value for name, _, value in options if name == "--config-dir"]
    bad = next(filter(None, (_no_directory(t, v) for n, t, v in options if n == "--config-dir")), None)
    if bad:
        return fail(bad)
    if len(dirs) > 1:  # Hydra's argparse keeps the last: the jobs would not see the others
        return fail(
            f"--config-dir given {len(dirs)} times: -m takes one (Hydra's --config-dir); "
            f"put the config options in one directory"
        )
    if "--hydra-help" in given:
        return _hydra_help(dirs)
    refused = _refused(given, {v for n, _, v in options if n == "--config-name"})
    if refused:
        return fail(refused)
    flags = [str(t) for name, tokens, _ in options for t in tokens]  # spelled out, for Hydra
    try:  # the same one-line errors as without -m, before Hydra starts any job
        with interrupts.held():
            from .config import config_dirs, multirun_grid_keys, sweeper_params

        with config_dirs(dirs):  # Hydra takes the same flag for its jobs
            plan = plan_of(overrides, multirun=True)
            plans = [plan]
            params = sweeper_params(overrides)  # its config file's and the command line's
            for text, swept in params:
                try:  # as the basic sweeper gives it to the jobs: before the command line's
                    plans.append(plan_of([swept, *overrides], multirun=True))
                except ConfigError as e:
                    raise ConfigError(f"{text}: {e}") from None
            grid = multirun_grid_keys(overrides, [swept for _, swept in params])
        if plan.run.get("cluster") is None:
            from .api import preflight
            from .plans import settle

            # each job's own refusals (memory, start box), before Hydra writes or runs any
            for p in plans:
                preflight(p, settle(p, {}))
    except ConfigError as e:
        return fail(str(e))
    if plan.run.get("cluster") is not None:
        return fail(
            "cluster=: -m and cluster= are two ways of scaling out, use one: cluster= "
            "runs one grid's trials as shards on Dask workers (one dataset); -m runs one "
            "Hydra job per grid point (merge their outputs with python -m swarmvec.merge)"
        )
    out = plan.run.get("out")
    if out is not None:
        from . import io, outdir

        d = Path(os.path.expanduser(str(out)))
        if d.exists() and not d.is_dir():
            return fail(f"out={out}: exists and is not a directory")
        if (d / io.MANIFEST).exists() or (d / io.RUN_STATE).exists() or io.has_table(d, "trials"):
            # -m writes one directory per job under out: never into another run's own
            return fail(
                f"out={out}: holds a run of its own; -m writes one directory per job under out: "
                f"give a new directory (or the out of an earlier -m sweep, to resume it)"
            )
        try:  # inside another run's directory: Hydra would write its records there first
            outdir.refuse_nested(d)
        except ConfigError as e:
            return fail(str(e))
        except OutInUse as e:
            return fail(str(e), EXIT_BUSY)
    if out is not None and not any(
        o.startswith(("hydra.sweep.dir=", "hydra.sweep.subdir=")) for o in overrides
    ):
        # Hydra's own records go under out/.hydra, not into ./multirun of the working directory
        where = os.path.abspath(os.path.join(os.path.expanduser(str(out)), ".hydra"))
        other = _other_sweep(Path(where), overrides)
        if other is not None:  # Hydra would write this sweep's records over that one's
            return fail(
                f"out={out}: holds the -m sweep {other}; the same command resumes it, another "
                f"would replace its records ({where}): give a new directory"
            )
        overrides += [f"hydra.sweep.dir={_quoted(where)}", "hydra.sweep.subdir=${hydra.job.num}"]
    # every job's grid columns are the keys the sweep varies (a job sees its own overrides
    # only): told through Hydra's config of every job, whatever launcher runs it
    overrides.append(f"++hydra.job.env_set.{GRID_ENV}={_quoted(' '.join(grid), always=True)}")
    # flags first: Hydra's argparse takes the overrides as one positional list, which it
    # cannot split around a flag (`a=1 -m b=2` is an argparse error)
    sys.argv = [sys.argv[0], *flags, *overrides]
    _hydra_main()()
    return 0


# each of Hydra's option words (--config-name, -cn) -> its long name
_OPTION_NAMES = {a: name for name, (short, _) in _HYDRA_OPTIONS.items() for a in (name, short) if a}


def _option(argv: list[str], i: int, kind) -> tuple[list[str], str | None, int]:
    """The option argv[i - 1], which takes `kind` (_HYDRA_OPTIONS: "" nothing, "1" any word,
    a tuple of choices), as Hydra's argparse reads it: (its tokens, its value or None, the
    index of the word after them). Its value is its own =VALUE, or else the next word when
    that is one of its choices, or for a free one any word that is not an option."""
    a = argv[i - 1]
    _, eq, value = a.partition("=")
    if eq:
        return [a], value, i
    nxt = argv[i] if i < len(argv) else None
    free = not isinstance(kind, tuple)
    if kind and nxt is not None and (not nxt.startswith("-") if free else nxt in kind):
        return [a, nxt], nxt, i + 1
    return [a], None, i


def _hydra_args(argv: list[str]):
    """-m's command line as Hydra's argparse reads it (--name=value; the unique prefixes of
    the long names are spelled out before, _long_flags): ([(option, its tokens, its value or
    None)], the overrides), or an error line."""
    options, overrides, i = [], [], 0
    while i < len(argv):
        a = argv[i]
        i += 1
        if not a.startswith("-"):
            overrides.append(a)
            continue
        given, eq, _ = a.partition("=")
        name = _OPTION_NAMES.get(given)
        if name is None:
            return (
                f"{given}: unknown option; with -m the options are -h/--help, --hydra-help, --version, "
                f"--config-dir DIR (settings are KEY=VALUE, e.g. trials=10)"
            )
        kind = _HYDRA_OPTIONS[name][1]
        if eq and not kind:
            return f"{_as_typed(a)}: {name} takes no value"
        tokens, value, i = _option(argv, i, kind)
        options.append((name, tokens, value))
    return options, overrides


def _as_given(options: list) -> dict:
    """Each option of _hydra_args' list -> its words as first typed ("-cn other")."""
    return {name: " ".join(map(_as_typed, tokens)) for name, tokens, _ in reversed(options)}


def _config_name_flags(argv: list[str]):
    """Without -m: argv without --config-name config (-cn config: the config the sweep
    composes, which -m takes as well), or the line -m says of another config's name or of
    --config-path/-cp (_own_config): the same with and without -m."""
    rest, options, i = [], [], 0
    while i < len(argv):
        a = argv[i]
        i += 1
        name = _OPTION_NAMES.get(a.partition("=")[0])
        if name not in ("--config-name", "--config-path"):
            rest.append(a)
            continue
        tokens, value, i = _option(argv, i, _HYDRA_OPTIONS[name][1])
        options.append((name, tokens, value))
    refused = _own_config(_as_given(options), {v for n, _, v in options if n == "--config-name"})
    return refused or rest


def _refused(given: dict, config_names: set) -> str | None:
    """The line refusing a Hydra option that -m does not go with (given: option -> as given;
    the --config-name values), or None. Hydra itself takes one of -m, --cfg, --info, --run
    and --shell-completion."""
    m = given["--multirun"]
    drop = f"to print every grid point's config without running anything, drop {m}: {PROG} --cfg KEY=V ..."
    one = "Hydra takes one of -m, --cfg, --info, --run, --shell-completion"
    for name in ("--cfg", "--run", "--info", "--shell-completion"):
        if name in given:
            what = {
                "--cfg": drop,
                "--run": f"{m} runs one Hydra job per grid point; without it the grid runs in one batch",
            }.get(name, f"{NAME} takes no {name} either; {drop}")
            return f"{given[name]} and {m}: {one}; {what}"
    for name in ("--resolve", "--package"):
        if name in given:
            return f"{given[name]}: only with Hydra's --cfg, which {m} does not go with; {drop}"
    refused = _own_config(given, config_names)
    if refused:
        return refused
    if "--experimental-rerun" in given:
        return (
            f"{given['--experimental-rerun']}: not with {NAME}; every job's manifest.json records "
            f"the command that runs it again (rerun)"
        )
    return None


def _own_config(given: dict, config_names: set) -> str | None:
    """The line refusing a config of Hydra's other than the sweep's own (given: option -> as
    typed; the --config-name values), with and without -m, or None."""
    own = "add config options of your own with --config-dir DIR (e.g. DIR/strategy/mine.yaml)"
    if config_names - {"config"}:  # --config-name config, the one it is, runs as before
        return f"{given['--config-name']}: {NAME}'s config is config (conf/config.yaml); {own}"
    if "--config-path" in given:
        return f"{given['--config-path']}: {NAME} composes its own conf/; {own}"
    return None


def _other_sweep(records: Path, overrides: list[str]) -> str | None:
    """The overrides of the -m sweep whose Hydra records are in `records` (out/.hydra), said
    as typed, when they are not `overrides`; None when there is none or it is this one."""
    f = records / "multirun.yaml"
    if not f.is_file():
        return None
    import yaml
    from hydra.core.override_parser.overrides_parser import OverridesParser

    try:
        task = yaml.safe_load(f.read_text(encoding="utf-8"))["hydra"]["overrides"]["task"]
    except (OSError, ValueError, yaml.YAMLError, KeyError, TypeError):
        return f"whose records cannot be read ({f})"
    # Hydra records its own overrides (hydra/launcher=joblib, hydra.*) apart from the task's
    mine = [
        o.input_line for o in OverridesParser.create().parse_overrides(overrides) if not o.is_hydra_override()
    ]
    return None if list(task) == mine else repr(" ".join(map(str, task)))


def _quoted(path: str, always: bool = False) -> str:
    """A path (or any text) as a value in Hydra's override grammar."""
    if not always and all(c.isalnum() or c in "/._-" for c in path):
        return path
    from .config import quote

    return quote(path)


def _hydra_main():
    import hydra

    from .config import conf_dir

    @hydra.main(config_path=str(conf_dir()), config_name="config", version_base="1.3")
    def job(cfg) -> None:
        """One Hydra job: its overrides are one grid point, run as a batch of `trials` trials."""
        from hydra.core.hydra_config import HydraConfig
        from hydra.types import RunMode

        with _importing():  # -m imports the engine here, in its jobs (_multirun checks without it)
            from .api import Interrupted, execute, finished_here, settle
        from . import analysis
        from .config import plan_of_job
        from .errors import ConfigError, OutInUse, OutputError

        hc = HydraConfig.get()
        task = [o for o in hc.overrides.task if o.partition("=")[0].lstrip("+~") != "out"]
        # the keys the sweep varies, its sweeper's params' among them (_multirun)
        swept = hc.job.env_set.get(GRID_ENV)
        if swept is not None:
            swept = swept.split()
        out = Path(hc.runtime.output_dir)
        # Hydra's job directory holds its records (.hydra/) and the job's log before the job
        # starts: the results go there beside them (any other entry, hidden or not, is refused)
        allow = (f"{hc.job.name}.log", ".hydra")
        if cfg.out is not None:  # a shared out= would make every job write the same files
            out = Path(cfg.out) / str(hc.job.num) if hc.mode == RunMode.MULTIRUN else Path(cfg.out)
            allow = ()
        # the users' config directories (--config-dir, hydra.searchpath=): not in the
        # job's overrides, and its re-run command needs them
        dirs = [
            str(Path(c.path).resolve())
            for c in hc.runtime.config_sources
            if c.schema == "file" and c.provider in ("command-line", "hydra.searchpath in command-line")
        ]
        try:
            plan = plan_of_job(cfg, task, swept, dirs)
            settings = settle(plan, {"out": str(out)})
            done = finished_here(plan, settings) if hc.mode == RunMode.MULTIRUN else None
            if done is not None:  # the same sweep run again on its out: this job had finished
                trials, manifest = done
                s = analysis.summary(trials, manifest=manifest)
                print(analysis.format_summary(s, analysis.no_recruitment(manifest)))
                print(f"results in {out} (finished before)")
                return
            # the command as the user gave it: _multirun's note to the jobs is not theirs
            argv = [PROG, *(a for a in sys.argv[1:] if not a.startswith(f"++hydra.job.env_set.{GRID_ENV}="))]
            res = execute(plan, settings, argv=argv, allow_files=allow, read_back="trials")
        except Interrupted as e:  # the job's own words: main's would say nothing was written
            resume = "run the same command to resume the sweep (the jobs that finished are kept)"
            _say(_interrupted_line(e, f"job {hc.job.num}", f" of job {hc.job.num}", resume))
            sys.exit(128 + int(e.signum))
        except ConfigError as e:
            sys.exit(fail(str(e)))
        except OutputError as e:
            sys.exit(fail(str(e), EXIT_IO))
        except OutInUse as e:
            sys.exit(fail(str(e), EXIT_BUSY))
        s = analysis.summary(res.trials, manifest=res.manifest)
        print(analysis.format_summary(s, analysis.no_recruitment(res.manifest)))
        print(f"results in {res.out}")

    return job


if __name__ == "__main__":
    _GC_OFF_FOR_IMPORTS = True
    gc.disable()
    _turn_away_blas_probe()
    sys.exit(main(_restore_signals=False))
