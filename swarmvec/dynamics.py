"""Differential-drive body dynamics (thesis eq. 2.5) and Euler integration (eq. 2.6)."""

from numba import njit

from . import jitflags  # noqa: F401  (Numba's cache saved under a lock: cachelock.py)
from .motors import output_torque, wheel_speeds


@njit(cache=True)
def advance_velocity(
    speed_mps,
    yaw_rate,
    u_l,
    u_r,
    dt,
    mass,
    inertia,
    lin_damp,
    rot_damp,
    half_base,
    wheel_r,
    c_t,
    c_e,
    r_ohm,
    c_c,
    c_v,
    gear,
):
    """One Euler step of the body's forward speed (m/s) and yaw rate (rad/s).

    A = 1/r_w and B = R/r_w (ARSim [31]): a wheel torque tau pushes with tau/r_w at the
    rim, half a wheel base R from the centre.
    """
    v_l, v_r = wheel_speeds(speed_mps, yaw_rate, half_base)
    tau_l = output_torque(u_l, gear * v_l / wheel_r, c_t, c_e, r_ohm, c_c, c_v, gear)
    tau_r = output_torque(u_r, gear * v_r / wheel_r, c_t, c_e, r_ohm, c_c, c_v, gear)
    accel = ((tau_l + tau_r) / wheel_r - lin_damp * speed_mps) / mass  # eq. 2.5a
    yaw_accel = (half_base * (tau_r - tau_l) / wheel_r - rot_damp * yaw_rate) / inertia  # eq. 2.5b
    return speed_mps + accel * dt, yaw_rate + yaw_accel * dt  # eq. 2.6a, b


def steady_speed(volt_v, mass, lin_damp, wheel_r, c_t, c_e, r_ohm, c_c, c_v, gear):
    """Closed-form steady forward speed under equal voltage U on both wheels (eq. 2.2 + 2.5a
    with V' = 0, omega > 0): 2 G tau(V)/r_w = alpha V, linear in V."""
    k = 2.0 * gear / wheel_r
    drive = k * ((c_t / r_ohm) * volt_v - c_c)
    slope = k * (c_e * c_t / r_ohm + c_v) * gear / wheel_r + lin_damp
    return drive / slope
