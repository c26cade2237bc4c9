"""Wheel encoders and odometry (thesis 2.2.3): a pose estimate integrated from the
measured wheel speeds; each wheel's reading carries multiplicative noise for slip."""
import numpy as np
from numba import njit


@njit(cache=True, inline="always")
def integrate(x_est, y_est, phi_est, v_l, v_r, half_base, dt, noise_l, noise_r, sigma):
    """New estimated pose from wheel speeds (m/s) and two N(0,1) draws."""
    ml = v_l * (1.0 + sigma * noise_l)
    mr = v_r * (1.0 + sigma * noise_r)
    v = 0.5 * (ml + mr)                      # eq. 2.3a
    w = (mr - ml) / (2.0 * half_base)        # eq. 2.3b
    phi_new = phi_est + w * dt               # eq. 2.6c
    return x_est + v * np.cos(phi_est) * dt, y_est + v * np.sin(phi_est) * dt, phi_new
