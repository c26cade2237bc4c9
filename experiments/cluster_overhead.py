"""What a sharded run costs over one process on this machine.

    python experiments/cluster_overhead.py sweeps [--trials 50 2500] [--reps 3] [--extra KEY=V ...]
    python experiments/cluster_overhead.py shards [--n 200]

`sweeps`: the default sweep (prey_mass=3,4.5 x recruit=on,off) at each --trials, run as
the user runs it - `python -m swarmvec.sweep ... quiet=true out=DIR` - in one process and
with cluster=local (2 workers here), the modes interleaved so they share the machine's
load; medians and ranges of the wall time of the command (start-up, a LocalCluster's
start, the canary, the trials, the writes) and of the run as its manifest times it.

`shards`: the scheduler's cost per shard: N shards of one one-step trial each through
cluster=local (every piece but the simulation: the task's round trip, the worker's batch
and tables, the driver's three durable writes), against the same trials as one shard per
grid point; and a no-op Dask task alone.

The figures go to stdout as JSON lines and a table; the load average before each run is
in the JSON (the machine is shared).
"""

from __future__ import annotations

import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
GRID = ["prey_mass=3,4.5", "recruit=on,off"]


def load() -> float:
    return os.getloadavg()[0]


def command(args: list[str], out: Path) -> dict:
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    la = load()
    t0 = time.perf_counter()
    p = subprocess.run(
        [sys.executable, "-m", "swarmvec.sweep", *args, "quiet=true", f"out={out}"],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
    )
    wall = time.perf_counter() - t0
    if p.returncode != 0:  # one line, the script's own: how the sweep ended
        from swarmvec.bench_job import ended

        raise SystemExit(f"cluster_overhead: error: the sweep {ended(p.returncode, p.stderr)}")
    m = json.loads((out / "manifest.json").read_text())
    return {"wall_s": round(wall, 2), "run_s": m["wall_time_s"], "load": round(la, 2)}


def sweeps(trials: list[int], reps: int, extra: list[str]) -> None:
    modes = {"one process": [], "cluster=local": ["cluster=local"]}
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for n in trials:
            got = {m: [] for m in modes}
            for r in range(reps):
                order = list(modes) if r % 2 == 0 else list(reversed(modes))
                for m in order:
                    out = Path(tmp) / f"{n}-{m.split()[0].replace('=', '')}-{r}"
                    res = command([*GRID, *extra, f"trials={n}", *modes[m]], out)
                    res.update(mode=m, trials_per_point=n, rep=r)
                    print(json.dumps(res), flush=True)
                    got[m].append(res)
                    shutil.rmtree(out)
            base = statistics.median(x["wall_s"] for x in got["one process"])
            base_run = statistics.median(x["run_s"] for x in got["one process"])
            for m, xs in got.items():
                w = [x["wall_s"] for x in xs]
                rr = [x["run_s"] for x in xs]
                rows.append(
                    (
                        4 * n,
                        m,
                        statistics.median(w),
                        min(w),
                        max(w),
                        statistics.median(w) / base,
                        statistics.median(rr),
                        statistics.median(rr) / base_run,
                        statistics.median(x["load"] for x in xs),
                    )
                )
    print(
        f"\n{'trials':>7} {'mode':<14} {'wall median':>11} {'[min, max]':>16} {'ratio':>6} "
        f"{'run median':>10} {'ratio':>6} {'load':>5}"
    )
    for n, m, med, lo, hi, ratio, run, rratio, la in rows:
        print(
            f"{n:>7} {m:<14} {med:>10.1f}s [{lo:>6.1f}, {hi:>6.1f}] {ratio:>6.3f} {run:>9.1f}s "
            f"{rratio:>6.3f} {la:>5.1f}"
        )


def shards(n: int) -> None:
    sys.path.insert(0, str(ROOT))
    import swarmvec
    from swarmvec import cluster

    c = cluster.connect("local", workers=2)
    try:
        over = ["sim.max_steps=1", "prey_mass=3,4.5"]
        with tempfile.TemporaryDirectory() as tmp:
            # warm: the workers' canary and caches
            swarmvec.run(over, trials=2, cluster=c.client, out=Path(tmp) / "warm")
            res = {}
            for label, size in (("one shard per point", n // 2), ("one trial per shard", 1)):
                walls = []
                for r in range(3):
                    t0 = time.perf_counter()
                    swarmvec.run(
                        over,
                        trials=n // 2,
                        cluster=c.client,
                        shard_trials=size,
                        out=Path(tmp) / f"{size}-{r}",
                    )
                    walls.append(time.perf_counter() - t0)
                res[label] = statistics.median(walls)
                print(
                    json.dumps(
                        {
                            "shards": label,
                            "n_trials": n,
                            "walls_s": [round(w, 3) for w in walls],
                            "load": round(load(), 2),
                        }
                    ),
                    flush=True,
                )
            per = (res["one trial per shard"] - res["one shard per point"]) / (n - 2)
            # a no-op task's round trip alone
            walls = []
            for r in range(3):
                t0 = time.perf_counter()
                futs = c.client.map(lambda x: x, range(n), key=[f"noop-{r}-{i}" for i in range(n)])
                c.client.gather(futs)
                walls.append((time.perf_counter() - t0) / n)
            print(
                f"\nper shard, beyond its trials' simulation: {1000 * per:.1f} ms "
                f"({n} shards of 1 one-step trial vs 2 shards of {n // 2}; medians of 3)"
            )
            print(
                f"a no-op Dask task (submit, run, gather; {n} at once): "
                f"{1000 * statistics.median(walls):.2f} ms each"
            )
    finally:
        c.close()


def main(argv=None) -> int:
    sys.path.insert(0, str(ROOT))
    from swarmvec import cli
    from swarmvec.errors import ConfigError
    from swarmvec.plans import plan_of

    ap = cli.ScriptParser(__file__, description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="what", required=True)
    s = sub.add_parser("sweeps")
    s.add_argument("--trials", type=cli.whole(1), nargs="+", default=[50])
    s.add_argument("--reps", type=cli.whole(1), default=3)
    s.add_argument("--extra", nargs="*", default=[], help="more overrides, e.g. sim.max_steps=3000")
    sh = sub.add_parser("shards")
    sh.add_argument("--n", type=cli.whole(1), default=200)
    args = ap.parse_args(argv)
    if args.what == "sweeps":
        try:  # checked here, before the first run: the sweep's refusal was its stderr, exit 1
            plan_of([*GRID, *args.extra])
        except ConfigError as e:
            return s.fail(f"--extra {' '.join(args.extra)}: {e}")
        sweeps(args.trials, args.reps, args.extra)
    else:
        shards(args.n)
    return 0


if __name__ == "__main__":
    sys.exit(main())
