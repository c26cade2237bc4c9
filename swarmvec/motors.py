"""DC motor (thesis eq. 2.2): electrical and mechanical motor dynamics neglected."""

import numpy as np
from numba import njit

from . import jitflags  # noqa: F401  (Numba's cache saved under a lock: cachelock.py)


@njit(cache=True)
def output_torque(volt_v, shaft_w, c_t, c_e, r_ohm, c_c, c_v, gear):
    """Wheel torque (N m) for applied voltage (V) and motor shaft speed (rad/s)."""
    tau_g = (c_t / r_ohm) * volt_v - (c_e * c_t / r_ohm) * shaft_w  # eq. 2.2a
    tau = tau_g - c_c * np.sign(shaft_w) - c_v * shaft_w  # eq. 2.2b
    return gear * tau  # eq. 2.2c


@njit(cache=True)
def wheel_speeds(speed_mps, yaw_rate, half_base_m):
    """(v_L, v_R) in m/s from body speed and yaw rate: eq. 2.3 inverted."""
    return speed_mps - half_base_m * yaw_rate, speed_mps + half_base_m * yaw_rate


@njit(cache=True)
def voltages(forward, turn, volt_max):
    """Motor voltages from a normalised (forward, turn) command, each wheel clipped to +-volt_max."""
    u_l = min(max(forward - turn, -1.0), 1.0) * volt_max
    u_r = min(max(forward + turn, -1.0), 1.0) * volt_max
    return u_l, u_r
