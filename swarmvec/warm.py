"""Compile the engine into Numba's on-disk cache, so that the first run starts at once.

    python -m swarmvec.warm [--version]

`make venv` runs it after installing. It runs one trial of the default config for two
steps (the engine, the start poses, the random numbers: every kernel a sweep calls) and
says how long that took: the compile on a fresh checkout, a cache load (about a second,
mostly imports) once the cache holds the engine. A source change invalidates the cache
entries of the functions it touches; the next run, or this, compiles them again.
"""

from __future__ import annotations

import sys
import time


def warm() -> float:
    """Seconds to compile (or load) the kernels of a run; see the module docstring."""
    t0 = time.perf_counter()
    from . import batch
    from .config import compose_one
    from .engine import collector_held

    with collector_held():  # the start poses' kernels too
        b = batch.make_batch([compose_one(["sim.max_steps=2"])], 1, 0)
        batch.run(b)
    return time.perf_counter() - t0


PROG = "python -m swarmvec.warm"


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if args in (["-h"], ["--help"]):
        print(__doc__.strip())
        return 0
    if args == ["--version"]:
        from .about import show

        return show()
    if args:  # it takes none: a typo is not a compile
        from .errors import error_line

        print(error_line(PROG, f"unexpected argument {args[0]!r}: it takes none (--help)"), file=sys.stderr)
        return 2
    s = warm()
    print(f"swarmvec: engine compiled or loaded from Numba's cache in {s:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
