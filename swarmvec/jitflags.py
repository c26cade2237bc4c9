"""Compile options shared by the engine's kernels.

The engine (`engine._work`) is compiled without Numba's reference counting (NRT): it
allocates nothing and every array it touches is one of its arguments', alive for the
whole call. The functions it compiles inherit that (Numba passes `nrt` down to the callees
it compiles), so an allocation in one of them is a compile error; one compiled before by
other code keeps its reference counting, and an allocation there would never be freed
(tests/test_engine.py counts the engine's allocations). A function the engine calls must
not return an array: a caller with reference counting would release one never taken.

The kernels the engine calls every step (camera.look_nb, fsm.events, behaviours.command,
sensors.ir_pair, ir_distance_nb, bumpers_nb, contacts.solve and _gather) are
`forceinline=True`: LLVM inlines them (the alwaysinline attribute), after Numba has typed
each once. Too large for LLVM's own inlining, they were calls, and a call passes every array
as its seven fields, so `solve` took some 170 arguments a step and `look_nb` 60 a robot:
inlined, the search phase runs 1.16x and pushing 1.02-1.06x as fast (`bench sidebyside`,
2026-12-16), results bit for bit the same and the cold compile unchanged. Numba's
inline="always" would do the same at its IR level, at the price of typing the function
again at each call site. sensors.proximal_call stays a call: it runs only on a state change.
"""

from . import cachelock

# options of jitted functions that only jitted code calls: no Python entry point (whose
# unboxing code, for the State's 33 arrays, takes longer to compile than the function)
INTERNAL = {"no_cpython_wrapper": True, "no_cfunc_wrapper": True}

# Numba's on-disk cache saved under a lock (cachelock.py): every module with cached kernels
# imports this one, so the lock is in place before anything compiles
cachelock.install()
