"""Counter-based random numbers: every draw is a pure function of
(trial seed, robot, step, stream), so a trial's noise does not depend on the
batch it runs in, on the thread that runs it, or on how many draws other
trials made (no global RNG, nothing shared between prange iterations).

The mixer is SplitMix64's finaliser (Steele, Lea & Flood 2014), a bijection on
uint64 with full avalanche; chaining it over the key words gives a cheap hash.
"""

import numpy as np
from numba import float64, int64, njit, uint64
from numba.types import UniTuple

from . import jitflags  # noqa: F401  (Numba's cache saved under a lock: cachelock.py)

# streams: one id per consumer, so adding draws to one never shifts another
STREAM_INIT = 1  # start poses
STREAM_IR = 2  # IR noise, eq. 2.1
STREAM_CAM = 3  # camera distance / bearing noise
STREAM_ODO = 4  # wheel-encoder slip noise
STREAM_WALK = 5  # correlated random walk
STREAM_FSM = 6  # behaviour timers and tie-breaks
STREAM_GOAL = 7  # goal beacon bearing noise (strategies with alpha: beacon)

_GOLDEN = uint64(0x9E3779B97F4A7C15)
_M1 = uint64(0xBF58476D1CE4E5B9)
_M2 = uint64(0x94D049BB133111EB)
_INV53 = 1.0 / 9007199254740992.0  # 2**-53
_INV32 = 1.0 / 4294967296.0  # 2**-32
_TWO_PI = 2.0 * np.pi
# one compiled version each (the call sites pass keys, steps and counters of several int
# types; without signatures each combination would be compiled anew)
_DRAW = (uint64, int64, int64, int64)


@njit(uint64(uint64), cache=True)
def mix64(z):
    """SplitMix64 finaliser (a bijection on uint64)."""
    z = uint64(z)
    z = (z ^ (z >> uint64(30))) * _M1
    z = (z ^ (z >> uint64(27))) * _M2
    return z ^ (z >> uint64(31))


@njit(uint64(uint64, int64), cache=True)
def robot_key(trial_seed, robot):
    """Per-(trial, robot) key; computed once per trial, reused every step."""
    return mix64(uint64(trial_seed) ^ mix64(uint64(robot) * _GOLDEN + uint64(0x5EED)))


@njit(uint64(*_DRAW), cache=True)
def draw_u64(key, step, stream, k):
    """The k-th uint64 of (key, step, stream); step < 2**32, stream < 256, k < 2**24."""
    c = (uint64(step) << uint64(32)) | (uint64(stream) << uint64(24)) | uint64(k)
    return mix64(uint64(key) + c * _GOLDEN)


@njit(float64(*_DRAW), cache=True)
def uniform(key, step, stream, k):
    """U[0, 1) with 53 random bits."""
    return float(draw_u64(key, step, stream, k) >> uint64(11)) * _INV53


@njit(float64(*_DRAW), cache=True)
def normal(key, step, stream, k):
    """N(0, 1) by Box-Muller from the two 32-bit halves of one draw."""
    x = draw_u64(key, step, stream, k)
    u1 = (float(x >> uint64(32)) + 0.5) * _INV32  # (0, 1): log is finite
    u2 = float(x & uint64(0xFFFFFFFF)) * _INV32
    return np.sqrt(-2.0 * np.log(u1)) * np.cos(_TWO_PI * u2)


@njit(UniTuple(float64, 2)(*_DRAW), cache=True)
def normal_pair(key, step, stream, k):
    """Two independent N(0, 1): both Box-Muller outputs of one draw (half the cost of
    two `normal` calls; used where a sensor needs two noises at once)."""
    x = draw_u64(key, step, stream, k)
    u1 = (float(x >> uint64(32)) + 0.5) * _INV32
    u2 = float(x & uint64(0xFFFFFFFF)) * _INV32
    r = np.sqrt(-2.0 * np.log(u1))
    return r * np.cos(_TWO_PI * u2), r * np.sin(_TWO_PI * u2)


def derive_trial_seed(master_seed: int, trial: int) -> int:
    """The seed of trial `trial` (index within its grid point) under `master_seed`.

    Grid points share trial seeds on purpose (common random numbers): trial k
    starts from the same poses and sees the same noise draws at every grid
    point, so differences between points are paired, not sampling noise.
    """
    if master_seed < 0 or trial < 0:
        raise ValueError(f"seed={master_seed}, trial={trial}: both must be >= 0")
    k = _mix_py((master_seed & 0xFFFFFFFFFFFFFFFF) ^ 0xA5A5A5A5DEADBEEF)
    return _mix_py((k + (trial + 1) * 0x9E3779B97F4A7C15) & 0xFFFFFFFFFFFFFFFF) & 0x7FFFFFFFFFFFFFFF


def _mix_py(z: int) -> int:
    """Pure-Python mix64 (for seeds, outside jitted code)."""
    m = 0xFFFFFFFFFFFFFFFF
    z &= m
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & m
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & m
    return z ^ (z >> 31)
