"""Linear single-track (bicycle) model of the car in road-relative coordinates (METHOD.md s. 10).

States ``[beta, r, psi_L, y_L]``: side-slip angle [rad], yaw rate [rad/s], heading relative to
the road tangent [rad], lateral offset from the centreline at the look-ahead distance l_s
[m] (positive left). Inputs: steering-WHEEL angle delta_s [rad] and road curvature kappa
[1/m] at the car's station. With per-tyre cornering stiffnesses c_f, c_r (axle = 2 c):

    beta'  = a11 beta + a12 r + a15 delta_s
    r'     = a21 beta + a22 r + a25 delta_s
    psi_L' = r - V kappa
    y_L'   = V beta + l_s r + V psi_L - l_s V kappa

    a11 = -2(c_f + c_r)/(M V)          a12 = 2(c_r l_r - c_f l_f)/(M V^2) - 1
    a21 = 2(c_r l_r - c_f l_f)/J       a22 = -2(c_r l_r^2 + c_f l_f^2)/(J V)
    a15 = 2 c_f/(M V R_s)              a25 = 2 c_f l_f/(J R_s)

so y_L = lateral + l_s psi_L, and the COG's offset is ``lateral = y_L - l_s psi_L``.
"""

from __future__ import annotations

import numpy as np

from pipeline.sim.config import VehicleConfig
from pipeline.sim.lti import LinearBlock

VEHICLE_STATES = ("beta", "r", "psi_L", "y_L")


def vehicle_coefficients(vehicle: VehicleConfig) -> dict[str, float]:
    """The a-coefficients of METHOD.md section 10 (standard signs)."""
    v = vehicle
    return {
        "a11": -2 * (v.c_f + v.c_r) / (v.M * v.V),
        "a12": 2 * (v.c_r * v.l_r - v.c_f * v.l_f) / (v.M * v.V**2) - 1,
        "a15": 2 * v.c_f / (v.M * v.V * v.R_s),
        "a21": 2 * (v.c_r * v.l_r - v.c_f * v.l_f) / v.J,
        "a22": -2 * (v.c_r * v.l_r**2 + v.c_f * v.l_f**2) / (v.J * v.V),
        "a25": 2 * v.c_f * v.l_f / (v.J * v.R_s),
    }


def vehicle_matrices(vehicle: VehicleConfig) -> tuple[np.ndarray, np.ndarray]:
    """Continuous-time (A, B) of the states [beta, r, psi_L, y_L], inputs [delta_s, kappa]."""
    a = vehicle_coefficients(vehicle)
    V, l_s = vehicle.V, vehicle.l_s
    A = np.array([
        [a["a11"], a["a12"], 0.0, 0.0],
        [a["a21"], a["a22"], 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0],
        [V, l_s, V, 0.0],
    ])
    B = np.array([
        [a["a15"], 0.0],
        [a["a25"], 0.0],
        [0.0, -V],
        [0.0, -l_s * V],
    ])
    return A, B


def vehicle_block(vehicle: VehicleConfig) -> LinearBlock:
    """The car as a block: reads ``steer`` and ``curvature``; outputs its states and ``lateral``."""
    A, B = vehicle_matrices(vehicle)
    C = np.vstack([np.eye(4), [0.0, 0.0, -vehicle.l_s, 1.0]])
    D = np.zeros((5, 2))
    return LinearBlock("vehicle", A, B, C, D, inputs=("steer", "curvature"), outputs=(*VEHICLE_STATES, "lateral"))


def understeer_gradient(vehicle: VehicleConfig) -> float:
    """K_us = M/L (l_r/(2 c_f) - l_f/(2 c_r)) [rad/(m/s^2)], L = l_f + l_r; > 0 understeer."""
    v = vehicle
    L = v.l_f + v.l_r
    return v.M / L * (v.l_r / (2 * v.c_f) - v.l_f / (2 * v.c_r))


def steady_state_steering_wheel_angle(curvature: np.ndarray | float, vehicle: VehicleConfig) -> np.ndarray:
    """Steering-wheel angle [rad] that holds the car on a path of ``curvature`` in steady state.

    Steady state of the linear bicycle model (beta' = r' = 0, r = V kappa):

        delta_s = R_s (L + K_us V^2) kappa,   L = l_f + l_r,
        K_us = M/L (l_r/(2 c_f) - l_f/(2 c_r))   (understeer gradient, c per tyre)

    Positive curvature (left) gives a positive (left) angle.

    Parameters
    ----------
    curvature : path curvature [1/m], positive left (scalar or array).
    vehicle : the car's parameters.

    Returns
    -------
    ndarray of steering-wheel angles [rad], the shape of ``curvature``.

    Examples
    --------
    >>> from pipeline.sim.config import VehicleConfig
    >>> round(float(steady_state_steering_wheel_angle(1 / 204, VehicleConfig())), 4)
    0.2385
    """
    kappa = np.asarray(curvature, dtype=float)
    L = vehicle.l_f + vehicle.l_r
    return vehicle.R_s * (L + understeer_gradient(vehicle) * vehicle.V**2) * kappa


def steady_state_sideslip(curvature: np.ndarray | float, vehicle: VehicleConfig) -> np.ndarray:
    """Side-slip angle beta [rad] on a steady circle: kappa (l_r - M l_f V^2 / (2 c_r L))."""
    v = vehicle
    L = v.l_f + v.l_r
    return np.asarray(curvature, dtype=float) * (v.l_r - v.M * v.l_f * v.V**2 / (2 * v.c_r * L))
