"""Compile options shared by the engine's kernels.

The engine (`engine._work`) is compiled without Numba's reference counting (NRT): it
allocates nothing and every array it touches is one of its arguments', alive for the
whole call. The functions it compiles inherit that (Numba passes `nrt` down to the callees
it compiles), so an allocation in one of them is a compile error; one compiled before by
other code keeps its reference counting, and an allocation there would never be freed
(tests/test_engine.py counts the engine's allocations). A function the engine calls must
not return an array: a caller with reference counting would release one never taken.
"""

from . import cachelock

# options of jitted functions that only jitted code calls: no Python entry point (whose
# unboxing code, for the State's 33 arrays, takes longer to compile than the function)
INTERNAL = {"no_cpython_wrapper": True, "no_cfunc_wrapper": True}

# Numba's on-disk cache saved under a lock (cachelock.py): every module with cached kernels
# imports this one, so the lock is in place before anything compiles
cachelock.install()
