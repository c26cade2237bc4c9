"""Where the cold compile goes: the engine compiled into an empty Numba cache, each jitted
function's own compile time (its callees' compiles taken out) from Numba's compile events.

    python experiments/compile_profile.py [--top 25]

Runs `swarmvec.warm` (one trial of the default config for two steps: every kernel a sweep
calls) with NUMBA_CACHE_DIR set to a new temporary directory, so nothing is loaded from a
cache, and prints the warm-up's wall time, the functions' exclusive compile seconds, largest
first, and how long LLVM held its lock (optimisation and code generation). A function's
inclusive time holds the compiles its typing set off (a callee is compiled when its caller is
typed), so each callee's time is taken out of its caller's. The temporary cache is removed
when it ends, also after an error, Ctrl-C or SIGTERM.
"""

from __future__ import annotations

import os
import shutil
import signal
import sys
import tempfile
import time
from contextlib import contextmanager

from swarmvec import cli


def exclusive(events) -> dict[str, float]:
    """{function: seconds} from (timestamp, is_start, name) compile events, nested as the
    compiles were (a start inside another's start and end is its callee's)."""
    stack, own = [], {}
    for ts, is_start, name in events:
        if is_start:
            stack.append([name, ts, 0.0])
            continue
        top, t0, inner = stack.pop()
        if top != name:
            raise ValueError(f"compile events out of order: {name} ended inside {top}")
        total = ts - t0
        own[top] = own.get(top, 0.0) + total - inner
        if stack:
            stack[-1][2] += total
    return own


def held(events) -> float:
    """Seconds between each (timestamp, is_start) start event and the end that follows it."""
    total, t0 = 0.0, None
    for ts, is_start in events:
        if is_start:
            t0 = ts
        elif t0 is not None:
            total += ts - t0
            t0 = None
    return total


def _terminated(signum, frame):
    raise SystemExit(128 + signum)


@contextmanager
def cold_cache():
    """NUMBA_CACHE_DIR set to a new temporary directory (yielded), removed with what Numba
    wrote there on the way out: after an error or Ctrl-C too, and after SIGTERM, which
    raises SystemExit(143) here so that the removal runs."""
    path = tempfile.mkdtemp(prefix="swarmvec-cold-")
    before = signal.signal(signal.SIGTERM, _terminated)
    os.environ["NUMBA_CACHE_DIR"] = path
    try:
        yield path
    finally:
        shutil.rmtree(path, ignore_errors=True)
        signal.signal(signal.SIGTERM, before)


def main(argv=None) -> int:
    ap = cli.ScriptParser(__file__, description=__doc__.split("\n\n")[0])
    ap.add_argument("--top", type=cli.whole(0), default=25, help="functions listed")
    a = ap.parse_args(argv)
    if "numba" in sys.modules:
        raise SystemExit("compile_profile: Numba is imported already; run it as a script")
    try:
        with cold_cache():
            from numba.core import event as ev

            comp, lock = ev.RecordingListener(), ev.RecordingListener()
            ev.register("numba:compile", comp)
            ev.register("numba:llvm_lock", lock)
            from swarmvec import warm

            t0 = time.perf_counter()
            warm.warm()
            wall = time.perf_counter() - t0
    except KeyboardInterrupt:
        print("compile_profile: interrupted; its temporary Numba cache is removed", file=sys.stderr)
        return 130

    def name(e):
        f = e.data["dispatcher"].py_func
        return f"{f.__module__}.{f.__qualname__}"

    own = exclusive([(ts, e.is_start, name(e)) for ts, e in comp.buffer])
    print(f"# python experiments/compile_profile.py --top {a.top}")
    print(f"cold warm-up {wall:.1f} s; {len(own)} functions compiled, {sum(own.values()):.1f} s in all")
    for fn, t in sorted(own.items(), key=lambda kv: -kv[1])[: a.top]:
        print(f"  {t:6.2f} s  {fn}")
    print(f"LLVM held its lock {held([(ts, e.is_start) for ts, e in lock.buffer]):.1f} s of it")
    return 0


if __name__ == "__main__":
    sys.exit(main())
