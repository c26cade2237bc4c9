"""Honest limits: what a batch will hold in memory, and what memory this process can have.

The estimate counts everything that scales with the number of trials:
  * the engine's State, every field, at its real dtype (state.allocate for one trial);
  * the Records, allocated whole at the start for every trial (state.allocate_records);
  * the tables built from them: one trajectories row per sample (one robots row per robot
    and sample with record=robots), counted at the step cap (a trial may end sooner);
and the pipeline's copies of them: while the engine runs, the chunk writer takes the
finished trials' State and Records as a subset (a second copy at worst) and builds their
tables (pandas builds each twice: the columns, then the frame); merging the parts holds
the concatenated table, its sorted copy and the DataFrame (three copies), after the batch
has been freed. The peak is the larger of the two phases.

Available memory is the least of MemAvailable (/proc/meminfo: free plus reclaimable, not
total RAM) and the room left under this process's cgroup memory limit (v2 memory.max -
memory.current, or v1 memory.limit_in_bytes - memory.usage_in_bytes, the tightest over the
cgroup and its ancestors).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from .errors import ConfigError

# a batch may use at most this share of the available memory (the rest: Python, Numba,
# the interpreter's other objects, the page cache the Parquet writer needs)
SHARE = 0.8
_STR_BYTES = 16  # a short string cell in a table (pointer or arrow offset + bytes)


@dataclass
class Estimate:
    n_trials: int
    n_samples: int  # per trial, at the step cap
    state: int  # bytes, all trials
    records: int
    tables: int

    @property
    def peak(self) -> int:
        engine_phase = 2 * self.state + 2 * self.records + 2 * self.tables
        merge_phase = 3 * self.tables
        return max(engine_phase, merge_phase)


def estimate(cfgs: list[dict], trials: int, record: str, n_grid_columns: int) -> Estimate:
    """Bytes a batch of `trials` per point of `cfgs` needs (see the module docstring)."""
    from . import state as S

    n_trials = trials * len(cfgs)
    n_rob = max((int(c["n_robots"]) for c in cfgs), default=0)
    n_rec = (
        max(
            (
                int(c["sim"]["max_steps"] / max(1, round(c["record_every_s"] / c["sim"]["dt_s"])))
                for c in cfgs
            ),
            default=0,
        )
        + 1
    )
    robots = record == "robots"
    n_states = max((len(c["strategy"]["states"]) for c in cfgs), default=1)
    st = sum(a.nbytes for a in S.allocate(1, n_rob, n_states))
    # records of one trial: allocate one sample and scale (the arrays are per sample)
    rec1 = sum(a.nbytes for a in S.allocate_records(1, 1, n_rob, robots))
    grid = n_grid_columns * _STR_BYTES
    traj_row = 2 * 8 + grid + 5 * 8  # point, trial, grid, t_s .. pushers
    robot_row = 7 * 8 + 2 * _STR_BYTES if robots else 0  # ids, t_s, robot, pose; state, led
    trial_row = 64 * 8 + grid  # ~60 metric and occupancy columns
    tables = n_rec * (traj_row + n_rob * robot_row) + trial_row
    return Estimate(n_trials, n_rec, n_trials * st, n_trials * n_rec * rec1, n_trials * tables)


def check_engine(cfgs: list[dict], trials: int, batches: int = 2, have=None) -> int:
    """For a benchmark's batches (bench, bench sidebyside), which make no tables: raise
    ConfigError (one line) if `batches` batches' State and Records at once exceed SHARE of
    the memory available (the bench: 2, a repetition's batch is built before the one before
    it is freed; sidebyside: 4, an old and a new engine's); the bytes counted. `have` as
    check's."""
    est = estimate(cfgs, trials, "none", 0)
    need = batches * (est.state + est.records)
    have = available() if have is None else have
    if have is not None and need > SHARE * have[0]:
        raise ConfigError(
            f"trials={trials}: {batches} batches of {est.n_trials} trials need ~{_gb(need)} (state "
            f"{_gb(est.state)}, records {_gb(est.records)} each), more than the {_gb(have[0])} "
            f"available ({have[1]}); lower trials"
        )
    return need


def _read_int(path: Path) -> int | None:
    try:
        text = path.read_text().strip()
    except OSError:
        return None
    if text in ("", "max"):
        return None
    try:
        v = int(text)
    except ValueError:
        return None
    return v if 0 < v < 2**62 else None  # v1 reports "no limit" as ~2**63


def mem_available(proc: Path | str = "/proc") -> int | None:
    try:
        for line in (Path(proc) / "meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        return None
    return None


def cgroup_room(proc: Path | str = "/proc", sys_fs: Path | str = "/sys/fs/cgroup") -> int | None:
    """Bytes left under this process's tightest cgroup memory limit; None if unlimited."""
    try:
        lines = (Path(proc) / "self" / "cgroup").read_text().splitlines()
    except OSError:
        return None
    sys_fs = Path(sys_fs)
    rooms = []
    for line in lines:
        parts = line.split(":", 2)
        if len(parts) != 3:
            continue
        _, controllers, rel = parts
        if controllers == "":  # v2 unified hierarchy
            base, limit_f, usage_f = sys_fs, "memory.max", "memory.current"
        elif "memory" in controllers.split(","):  # v1 memory controller
            base, limit_f, usage_f = sys_fs / "memory", "memory.limit_in_bytes", "memory.usage_in_bytes"
        else:
            continue
        # inside a container the cgroup path may not exist under the mount: then the mount's
        # root is this cgroup
        d = base / rel.lstrip("/")
        if not d.is_dir():
            d = base
        while True:
            limit = _read_int(d / limit_f)
            if limit is not None:
                used = _read_int(d / usage_f) or 0
                rooms.append(max(0, limit - used))
            if d == base or base not in d.parents:
                break
            d = d.parent
    return min(rooms) if rooms else None


def available(proc: Path | str = "/proc", sys_fs: Path | str = "/sys/fs/cgroup") -> tuple[int, str] | None:
    """(bytes, where the figure comes from), or None when neither can be read."""
    found = [
        (v, name)
        for v, name in (
            (mem_available(proc), "MemAvailable"),
            (cgroup_room(proc, sys_fs), "the cgroup memory limit"),
        )
        if v is not None
    ]
    return min(found) if found else None


def _gb(n: float) -> str:
    return f"{n / 2**30:.1f} GB" if n >= 2**27 else f"{n / 2**20:.0f} MB"


def check(cfgs: list[dict], trials: int, record: str, n_grid_columns: int, have=None) -> Estimate:
    """Raise ConfigError (one line) if the batch's estimate exceeds SHARE of the memory
    available; `have` = (bytes, source) overrides the measurement (tests)."""
    est = estimate(cfgs, trials, record, n_grid_columns)
    have = available() if have is None else have
    if have is not None and est.peak > SHARE * have[0]:
        raise ConfigError(
            f"trials={trials}: {est.n_trials} trials need ~{_gb(est.peak)} at peak (state "
            f"{_gb(est.state)}, records {_gb(est.records)}, tables {_gb(est.tables)} for "
            f"{est.n_samples} samples per trial), more than the {_gb(have[0])} available "
            f"({have[1]}); lower trials or sim.max_steps, raise record_every_s, or split the grid"
        )
    return est
