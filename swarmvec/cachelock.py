"""Numba's on-disk cache, saved under a lock: processes that compile at once keep each
other's entries, and an entry never points at another signature's code.

A cache entry is an index per function (`<name>.nbi`: signature -> data file) and a data
file per compiled signature (`<name>.<k>.nbc`). Numba writes each file atomically, but it
saves an entry as load index, choose the first free k, save index, save data, with
nothing held across the four (numba.core.caching.IndexDataCacheFile.save; Numba issue
10128 asks for a file lock). Two processes saving two signatures of one function at once
both choose k = 1: one index entry is lost (compiled again next time), and when the
index of one and the data of the other are written last, the index sends the first
signature to the second's machine code, which is then called with arguments it was not
compiled for. The engine has such signatures (with or without obstacles, a polygon prey,
the neighbour grid, the profile), compiled by separate processes at once when two sweeps
start together after a kernel change, or a cluster's workers take shards of different
scenarios (measured on this 2-core machine, pairs of processes compiling a small function
at one moment: 1-20 % of pairs lost an entry, as the host's timing went; with the lock,
none; experiments/cache_race.py).

`install()` (jitflags.py calls it, and every module with cached kernels imports
jitflags) replaces that save by the same four steps under an exclusive flock on a lock
file in the cache directory, so that one save runs at a time, and with the data written
before the index names it: Numba's order lets a process that reads the index in between
load the file under that name, which after a source change is a stale one (data files
are numbered anew and overwritten). Saves take milliseconds; loads take no lock (each
file is replaced atomically, and an index names only data already written).
"""

from __future__ import annotations

import functools
import itertools
import os
import time

try:
    import fcntl
except ImportError:  # no flock (Windows): Numba's own save
    fcntl = None

LOCK_NAME = "swarmvec-index.lock"
# a save holds the lock for milliseconds; a holder stopped for longer than this (a process
# suspended mid-save) is waited for no longer, and the save goes on without the lock
WAIT_S = 60.0


def install() -> None:
    """Replace numba.core.caching.IndexDataCacheFile.save by the locked save (once per process)."""
    if fcntl is None:
        return
    from numba.core import caching

    cls = caching.IndexDataCacheFile
    if getattr(cls.save, "swarmvec_locked", False):
        return
    cls.save = _locked(cls.save)


def _locked(save):
    @functools.wraps(save)
    def locked_save(self, key, data):
        path = os.path.join(self._cache_path, LOCK_NAME)
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o666)
        except OSError:  # a directory Numba may write its entries in but not our lock
            return save(self, key, data)
        try:
            _acquire(fd)
            overloads = self._load_index()
            name = overloads.get(key)
            if name is not None:  # the same signature compiled again: its own file
                self._save_data(name, data)
                return
            taken = set(overloads.values())
            name = next(n for n in map(self._data_name, itertools.count(1)) if n not in taken)
            self._save_data(name, data)  # the data first, then the index that names it
            overloads[key] = name
            self._save_index(overloads)
        finally:
            os.close(fd)  # releases the lock

    locked_save.swarmvec_locked = True
    return locked_save


def _acquire(fd: int) -> bool:
    """Take the exclusive lock on fd; False if WAIT_S passed without it."""
    deadline = time.monotonic() + WAIT_S
    while True:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            return True
        except BlockingIOError:
            if time.monotonic() > deadline:
                return False
            time.sleep(0.002)
