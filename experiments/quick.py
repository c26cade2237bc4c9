"""Quick calibration look: run a small grid (prey_mass=3,4.5 x recruit=on,off) and print the
key statistics per point: successes, transport time, path efficiency, first sighting,
recruitments and the share of robot-steps in each state.

    python experiments/quick.py TRIALS SEED [KEY=VALUE ...]
"""

import sys
import time

import numpy as np

from swarmvec import cli

ap = cli.ScriptParser(__file__, description=__doc__.split("\n\n")[0])
ap.add_argument("trials", type=cli.whole(1), help="trials per grid point")
ap.add_argument("seed", type=cli.SEED, help="master seed")
ap.add_argument("overrides", nargs="*", default=[], metavar="KEY=VALUE", help="overrides for every point")
a = ap.parse_args()
trials, seed, extra = a.trials, a.seed, a.overrides

from swarmvec import batch, config  # noqa: E402  (after the arguments: --help imports no engine)
from swarmvec.errors import ConfigError  # noqa: E402

pts = [(m, r) for m in (3.0, 4.5) for r in (True, False)]
try:
    cfgs = [config.compose_one([f"prey_mass={m}", f"recruit={r}"] + extra) for m, r in pts]
except ConfigError as e:
    sys.exit(ap.fail(e))
t0 = time.time()
b = batch.make_batch(cfgs, trials, seed)
batch.run(b)
wall = time.time() - t0
st = b.state
for g, (m, r) in enumerate(pts):
    sel = b.point == g
    dt = cfgs[g]["sim"]["dt_s"]
    ts = np.where(st.transport_step[sel] >= 0, st.transport_step[sel] * dt, np.nan)
    lim = cfgs[g]["sim"]["time_limit_s_per_kg"] * m
    ok = ts <= lim
    path = st.path_m[sel][ok]
    fs = st.first_seen_step[sel] * dt
    strategy = b.strategies[g]  # the point's own states: their names, which of them recruit
    occ = st.occupancy[sel].sum(0) / st.occupancy[sel].sum()
    occs = " ".join(f"{name[:5]}={occ[k]:.2f}" for k, name in enumerate(strategy.names) if occ[k] > 0.005)
    recruitments = (st.entries[sel, : strategy.n_states] * strategy.recruiting).sum(axis=1)
    lo = np.nanmin(ts[ok]) if ok.any() else np.nan
    hi = np.nanmax(ts[ok]) if ok.any() else np.nan
    print(
        f"m={m} rec={r!s:5} succ={ok.sum()}/{sel.sum()} "
        f"time={np.nanmean(ts[ok]):6.1f}±{np.nanstd(ts[ok]):5.1f} [{lo:.0f},{hi:.0f}] "
        f"all-reached={np.isfinite(ts).sum()} eff={np.mean(path) / 11.27:.3f} first={np.mean(fs):.0f}s "
        f"recr={recruitments.mean():.2f}"
    )
    print("    ", occs)
print(f"wall {wall:.1f}s")
