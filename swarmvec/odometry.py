"""Wheel encoders and odometry (thesis 2.2.3): a pose estimate integrated from the
measured wheel speeds; each wheel's reading carries multiplicative noise for slip.
`update` is the engine's odometry stage."""

import numpy as np
from numba import njit

from .jitflags import INTERNAL
from .motors import wheel_speeds
from .rng import STREAM_ODO, normal_pair


@njit(cache=True)
def integrate(x_est, y_est, phi_est, v_l, v_r, half_base, dt, noise_l, noise_r, sigma):
    """New estimated pose from wheel speeds (m/s) and two N(0,1) draws."""
    ml = v_l * (1.0 + sigma * noise_l)
    mr = v_r * (1.0 + sigma * noise_r)
    v = 0.5 * (ml + mr)  # eq. 2.3a
    w = (mr - ml) / (2.0 * half_base)  # eq. 2.3b
    phi_new = phi_est + w * dt  # eq. 2.6c
    return x_est + v * np.cos(phi_est) * dt, y_est + v * np.sin(phi_est) * dt, phi_new


@njit(cache=True, inline="always", **INTERNAL)
def update(s, n, keys, rb, p):
    """The odometry stage: robots 0..n-1 (state.Robots `rb`) integrate the wheels'
    rotation of step s (their speed and yaw rate after the physics step)."""
    rr = p.robot.radius_m
    dt = p.sim.dt_s
    sigma = p.sensors.odometry.wheel_noise_sigma
    speed, yaw, x_est, y_est, phi_est = rb.speed, rb.yaw_rate, rb.x_est, rb.y_est, rb.phi_est
    for i in range(n):
        v_l, v_r = wheel_speeds(speed[i], yaw[i], rr)
        n_l, n_r = normal_pair(keys[i], s, STREAM_ODO, 0)
        x_est[i], y_est[i], phi_est[i] = integrate(
            x_est[i], y_est[i], phi_est[i], v_l, v_r, rr, dt, n_l, n_r, sigma
        )
