"""Two processes compiling two signatures of one cached function at the same moment: how
often Numba's on-disk cache loses an entry or sends a signature to the other's code, with
Numba's own save and with swarmvec's locked one (swarmvec/cachelock.py).

    python experiments/cache_race.py [--pairs 150]

Each pair gets an empty NUMBA_CACHE_DIR; its two processes import Numba, wait for a
common start time, and call `f(1)` and `f(1.0)` (a small `cache=True` function), so both
compile and save at about the same moment. A third process then calls both from the cache:
an entry is lost when it has to compile one again, and misdirected when a call returns
the other signature's type (int code run for a float, or the reverse).
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time

from swarmvec import cli

MODULE = """
from numba import njit
@njit(cache=True)
def f(x):
    s = x
    for i in range(3):
        s = s * 2 + i
    return s
"""

CHILD = """
import sys, time
sys.path.insert(0, sys.argv[1])
if sys.argv[4] == "locked":
    from swarmvec import cachelock
    cachelock.install()
import numba  # noqa: F401  (imported before the start: the race is in the compile and save)
import racemod
go = float(sys.argv[3])
while time.time() < go:
    pass
racemod.f(1 if sys.argv[2] == "int" else 1.0)
"""

CHECK = """
import sys
sys.path.insert(0, sys.argv[1])
import racemod
a, b = racemod.f(1), racemod.f(1.0)
misses = sum(racemod.f.stats.cache_misses.values())
print(misses, int(type(a) is not int or type(b) is not float))
"""


def pair(src: str, how: str) -> tuple[int, int]:
    """(entries lost, calls misdirected) for one pair of processes."""
    env = dict(os.environ, NUMBA_CACHE_DIR=tempfile.mkdtemp(prefix="cache-race-"))
    go = f"{time.time() + 2.0:.3f}"
    cmd = [sys.executable, "-c", CHILD, src]
    procs = [subprocess.Popen([*cmd, kind, go, how], env=env) for kind in ("int", "float")]
    for p in procs:
        if p.wait() != 0:
            raise SystemExit(f"cache_race: a compiling process exited {p.returncode}")
    out = subprocess.run(
        [sys.executable, "-c", CHECK, src], env=env, capture_output=True, text=True, check=True
    ).stdout.split()
    return int(out[0]), int(out[1])


def main(argv=None) -> int:
    ap = cli.ScriptParser(__file__, description=__doc__.split("\n\n")[0])
    ap.add_argument("--pairs", type=cli.whole(1), default=150)
    a = ap.parse_args(argv)
    src = tempfile.mkdtemp(prefix="cache-race-src-")
    with open(os.path.join(src, "racemod.py"), "w") as f:
        f.write(MODULE)
    print(f"# python experiments/cache_race.py --pairs {a.pairs}")
    for how in ("numba", "locked"):
        lost = wrong = 0
        for _ in range(a.pairs):
            m, w = pair(src, how)
            lost += m > 0
            wrong += w
        label = "Numba's save" if how == "numba" else "swarmvec's locked save"
        print(f"{label:>22}: {lost} of {a.pairs} pairs lost an entry, {wrong} ran the other's code")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
