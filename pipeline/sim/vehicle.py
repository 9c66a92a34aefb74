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


def path_curvature_transfer(vehicle: VehicleConfig) -> tuple[np.ndarray, np.ndarray]:
    """Transfer G(s) = kappa_path(s) / delta_s(s) of the bicycle model, as (num, den) in s.

    The path (course) curvature of the centre of gravity is kappa_path = (beta' + r) / V
    (small angles: the course angle is psi + beta). From the a-coefficient model,

        G(s) = [a15 s^2 + (a25 (1 + a12) - a22 a15) s + (a21 a15 - a11 a25)]
               / (V [s^2 - (a11 + a22) s + (a11 a22 - a12 a21)])

    which reduces to G(s) = a15/V (s^2 + 2 zeta_z w_z s + w_z^2) / (s^2 + ...) with
    w_z^2 = 2 c_r L / J and 2 zeta_z w_z = 2 c_r l_r L / (J V) (L = l_f + l_r): numerator
    and denominator have the same degree (biproper) and the zeros are in the left half plane
    for every V > 0 and positive parameters (minimum phase). Coefficients highest power first
    (``numpy.polyval`` order); G(0) = 1 / (R_s (L + K_us V^2)).
    """
    a = vehicle_coefficients(vehicle)
    V = vehicle.V
    num = np.array([a["a15"], a["a25"] * (1 + a["a12"]) - a["a22"] * a["a15"], a["a21"] * a["a15"] - a["a11"] * a["a25"]])
    den = V * np.array([1.0, -(a["a11"] + a["a22"]), a["a11"] * a["a22"] - a["a12"] * a["a21"]])
    return num, den


def dynamic_steering_wheel_angle(curvature: np.ndarray, station: np.ndarray, vehicle: VehicleConfig,
                                 lowpass_hz: float | None = 2.0) -> np.ndarray:
    """Steering-wheel angle [rad] that makes the bicycle model drive a given path-curvature profile.

    The inverse of the transfer G(s) = kappa_path / delta_s (:func:`path_curvature_transfer`),
    applied along time t = station / V behind a zero-phase low-pass L:

        delta_s = F^-1[ L(f) G(j 2 pi f)^-1 F[kappa] ],   L(f) = 1 / (1 + (f / f_c)^4)

    (F the discrete Fourier transform). L is the squared magnitude of a second-order
    Butterworth low-pass (what a forward-backward Butterworth filter applies), so it adds no
    lag: the reference is known in advance, and the angle anticipates the curvature instead
    of following it, which is what the steady-state angle cannot do.

    Properties that make this exact and simple:

    * G is biproper and minimum phase for every V > 0 (zeros at
      s^2 + 2 c_r l_r L/(J V) s + 2 c_r L/J = 0; at the default car and V = 22.22 m/s
      -5.50 +- 11.59j rad/s, w_z = 12.8 rad/s, zeta_z = 0.43; poles -8.90 +- 3.17j). So G^-1
      is proper and stable without the low-pass; L only removes the high-frequency content
      (|G^-1| rises from 48.7 rad m at DC to V/a15 = 89.7 rad m, with a peak near w_z) that
      kinks of the curvature, or noise of a measured HCR, would excite.
    * At f = 0 the factor is G(0)^-1 = R_s (L + K_us V^2): on a constant curvature the result
      equals :func:`steady_state_steering_wheel_angle`.
    * On a curvature ramp of slope k' [1/(m s)] (a clothoid driven at V) it settles to the
      steady-state angle plus R_s (L + K_us V^2) tau k', tau = den'(0)/den(0) - num'(0)/num(0)
      (the lead that compensates the car's yaw / side-slip lag; 0.133 s at the defaults).

    The profile is put on a uniform station grid (its own when uniform, else linear
    interpolation at the median step), padded at both ends with its end values for
    30 / (slowest decay rate of G^-1 and L) seconds, so that the periodic wrap-around of the
    transform has decayed to < 1e-12 of its size before it reaches the data.

    Parameters
    ----------
    curvature : path curvature [1/m] at ``station`` (positive left).
    station : stations [m], strictly increasing, same length as ``curvature``.
    vehicle : the car (its a-coefficients and V, as the simulation).
    lowpass_hz : corner f_c of the zero-phase low-pass [Hz] (L(f_c) = 1/2); None = no low-pass
        (the plain inverse).

    Returns
    -------
    ndarray of steering-wheel angles [rad] at ``station``.

    Examples
    --------
    >>> import numpy as np
    >>> from pipeline.sim.config import VehicleConfig
    >>> s = np.arange(0.0, 200.0, 0.5)
    >>> delta = dynamic_steering_wheel_angle(np.full(s.size, 1 / 204), s, VehicleConfig())
    >>> round(float(delta[0]), 4)  # constant curvature: the steady-state angle
    0.2385
    """
    from scipy.fft import irfft, next_fast_len, rfft, rfftfreq

    from pipeline.errors import PipelineError

    kappa = np.asarray(curvature, dtype=float)
    s = np.asarray(station, dtype=float)
    if kappa.ndim != 1 or kappa.shape != s.shape:
        raise PipelineError(f"curvature ({kappa.shape}) and station ({s.shape}) must be 1-D arrays of the same length")
    if s.size < 2:
        raise PipelineError(f"a curvature profile needs at least 2 samples, got {s.size}", column="station")
    steps = np.diff(s)
    if np.any(steps <= 0):
        raise PipelineError("stations must be strictly increasing", row=int(np.flatnonzero(steps <= 0)[0]) + 2, column="station")
    if not (np.all(np.isfinite(kappa)) and np.all(np.isfinite(s))):
        raise PipelineError("the curvature profile has a missing or infinite value", column="curvature")
    if lowpass_hz is not None and not (np.isfinite(lowpass_hz) and lowpass_hz > 0):
        raise PipelineError(f"lowpass_hz = {lowpass_hz} must be a positive frequency or None", column="steer_lowpass_hz")

    step_m = float(np.median(steps))
    uniform = bool(np.allclose(steps, step_m, rtol=1e-6, atol=0.0))
    grid = s if uniform else s[0] + step_m * np.arange(int(np.floor((s[-1] - s[0]) / step_m + 1e-9)) + 1)
    k_grid = kappa if uniform else np.interp(grid, s, kappa)
    dt = step_m / vehicle.V

    num, den = path_curvature_transfer(vehicle)
    # padding: long enough that the slowest mode of G^-1 (its poles = the zeros of G) and of L
    # has decayed by e^-30 across it
    rates = [float(-np.max(np.roots(num).real))]
    if lowpass_hz is not None:
        rates.append(2 * np.pi * lowpass_hz / np.sqrt(2))  # poles of 1/(1 + (s/w_c)^4): (+-1 +- j) w_c/sqrt(2)
    n_pad = int(np.ceil(30.0 / min(rates) / dt))
    n_fft = next_fast_len(grid.size + 2 * n_pad, real=True)
    padded = np.concatenate([np.full(n_pad, k_grid[0]), k_grid, np.full(n_fft - n_pad - grid.size, k_grid[-1])])

    freq = rfftfreq(n_fft, dt)
    jw = 2j * np.pi * freq
    inverse = np.polyval(den, jw) / np.polyval(num, jw)
    if lowpass_hz is not None:
        inverse = inverse / (1 + (freq / lowpass_hz) ** 4)
    delta = irfft(inverse * rfft(padded), n_fft)[n_pad:n_pad + grid.size]
    return delta if uniform else np.interp(s, grid, delta)
