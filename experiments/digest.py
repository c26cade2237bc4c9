"""A digest of the default sweep's results, to show that an engine change left every bit
alone (or, for a deliberate physics change, to record the new one).

    python experiments/digest.py [--trials 50] [--seed 0] [override ...]

Runs `prey_mass=3,4.5 recruit=on,off` (plus any overrides) in-process and prints the
SHA-256 of (a) the trials and trajectories tables, (b) every State and Records array of
the finished batch (robots cut to each trial's own), each over the raw bytes of every
column or array with its name, dtype and shape. Equal digests: equal results, bit for bit.
"""

from __future__ import annotations

import hashlib
import sys

import numpy as np

import swarmvec
from swarmvec import batch, cli, config
from swarmvec.errors import ConfigError

GRID = ["prey_mass=3,4.5", "recruit=on,off"]


def frame_digest(df) -> str:
    h = hashlib.sha256()
    for name in df.columns:
        col = df[name]
        a = col.to_numpy()
        h.update(f"{name}:{col.dtype}:{a.shape}".encode())
        h.update(a.tobytes() if a.dtype.kind != "O" else "\x00".join(map(str, a)).encode())
    return h.hexdigest()


def arrays_digest(b) -> str:
    h = hashlib.sha256()
    for group in (b.state, b.rec):
        for name, a in zip(type(group)._fields, group):
            a = np.ascontiguousarray(a)
            h.update(f"{name}:{a.dtype}:{a.shape}".encode())
            h.update(a.tobytes())
    return h.hexdigest()


def digests(trials: int = 50, seed: int = 0, extra: list[str] | None = None) -> dict:
    extra = list(extra or [])
    tr, traj = swarmvec.run(GRID + extra, trials=trials, seed=seed)
    plan = config.expand(GRID + extra)
    b = batch.make_batch([p.config for p in plan.points], trials, seed)
    batch.run(b)
    return {
        "trials": frame_digest(tr),
        "trajectories": frame_digest(traj),
        "arrays": arrays_digest(b),
        "robot_steps": int((b.state.step * b.state.n_active).sum()),
    }


def main(argv=None) -> int:
    ap = cli.ScriptParser(__file__, description=__doc__.split("\n\n")[0])
    ap.add_argument("--trials", type=cli.whole(1), default=50)
    ap.add_argument("--seed", type=cli.SEED, default=0)
    ap.add_argument("overrides", nargs="*")
    a = ap.parse_args(argv)
    try:
        found = digests(a.trials, a.seed, a.overrides)
    except ConfigError as e:  # an override the simulator refuses, before any trial runs
        return ap.fail(e)
    for k, v in found.items():
        print(f"{k}: {v}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
