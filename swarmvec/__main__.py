"""python -m swarmvec: swarmvec's commands, and a way to run them.

    python -m swarmvec                      the commands, one line each (also -h, --help)
    python -m swarmvec COMMAND [ARGS ...]   the same as python -m swarmvec.COMMAND [ARGS ...]
    python -m swarmvec --version            swarmvec's version, git commit, libraries

Each command has its own --help. Nothing is imported here beyond the standard library until
a command runs, and a command runs as its own `python -m` would run it (runpy, with its
module as __main__ and the arguments after its name as sys.argv[1:]), so its exit codes,
messages and signals are its own.
"""

from __future__ import annotations

import runpy
import sys

PROG = "python -m swarmvec"

# name -> what it does, in the order a study uses them
COMMANDS = {
    "sweep": "run a grid of trials in one engine batch (the thesis's: prey_mass=3,4.5 recruit=on,off)",
    "analysis": "summaries with confidence intervals and paired tests, from a results directory",
    "plots": "the thesis's figures (paths, speed, a snapshot) of a results directory",
    "replay": "a video (mp4 or gif) of one recorded trial (a sweep with record=robots)",
    "view": "a trial viewer in the browser: one self-contained HTML file",
    "merge": "merge finished runs of one study (other master seeds, -m jobs) into one dataset",
    "optimize": "CMA-ES over numeric config keys: the best controller, or a calibration",
    "bench": "the engine's throughput (bench), the default sweep end to end (bench job), CI's check",
    "warm": "compile the engine into Numba's cache, so that the first run starts at once",
}


def help_text() -> str:
    width = max(map(len, COMMANDS))
    return "\n".join(
        [
            f"usage: {PROG} COMMAND [ARGS ...]   (the same as python -m swarmvec.COMMAND [ARGS ...])",
            f"       {PROG} --version",
            "",
            "commands (each has its own --help):",
            *(f"  {name:<{width}}  {what}" for name, what in COMMANDS.items()),
        ]
    )


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else list(argv)
    if not args or args[0] in ("-h", "--help"):
        print(help_text())
        return 0
    if args[0] == "--version":
        from .about import show

        return show()
    name, rest = args[0], args[1:]
    if name.startswith("-"):  # an option before any command: the index takes -h and --version
        from .errors import error_line

        line = f"{name}: unknown option; options are -h/--help, --version"
        line += f"; or a command first: {PROG} COMMAND {name}"
        print(error_line(PROG, line), file=sys.stderr)
        return 2
    if name not in COMMANDS:
        import difflib

        from .errors import error_line

        near = difflib.get_close_matches(name, COMMANDS, n=1)
        hint = f"did you mean {near[0]}? " if near else ""
        line = f"{name!r}: unknown command; {hint}commands: {', '.join(COMMANDS)} (see {PROG} --help)"
        print(error_line(PROG, line), file=sys.stderr)
        return 2
    sys.argv = [f"swarmvec.{name}", *rest]  # runpy puts the module's path first, as python -m does
    runpy.run_module(f"swarmvec.{name}", run_name="__main__", alter_sys=True)
    return 0  # a command that returns without sys.exit has succeeded


if __name__ == "__main__":
    sys.exit(main())
