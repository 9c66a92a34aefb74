"""A driver model with preview that prepositions: the driver block of the synthetic experiment.

The Saleh et al. (2011) model of METHOD.md section 10 has no preview and cannot preposition
before a curve. This model tracks a *personal desired lateral profile* through every curve:

Desired path
    Per curve, a lateral-offset profile ``u(t)`` in *inner-positive* coordinates (positive =
    towards the inside of the curve; ``lateral = sign(direction) * u`` with left = +1), as a
    function of the time relative to curve start (station / V). It is a C2 chain of quintic
    "smootherstep" segments through the knots

    ====================  =====================  ==========================================
    time [s]              offset [m]             meaning
    ====================  =====================  ==========================================
    ``-onset_s``          0                      prepositioning starts (3 to 7 s before)
    ``-pre_hold_s``       ``pre_m``              prepositioning offset reached, held to entry
    ``apex_s``            ``apex_m``             offset at the apex
    ``exit_s``            ``exit_m``             offset at the exit
    ``exit_s + return_s`` 0                      back on the centreline
    ====================  =====================  ==========================================

    Each segment has zero slope and zero second derivative at its knots, so the path is
    monotone between knots (no overshoot creates extra band crossings) and its curvature is
    continuous. The 7 trajectory classes of METHOD.md section 4 differ only in the signs and
    sizes of ``pre_m``, ``apex_m`` and ``exit_m`` and in the exit time (:data:`CLASS_SHAPES`).

Steering law (linear, so the driver is a block of the LTI closed loop)
    desired wheel angle before the neuromuscular lag, with COG lateral offset ``y``, heading
    relative to the road ``psi_L``, side slip ``beta``::

        u_cmd(t) = K_ff * delta_ss(kappa_des(s + V T_ff))                    (feedforward)
                 + K_p  * [y_des(s + V T_p) - (y + V T_p (beta + psi_L))]     (preview feedback)
                 + n(t)                                                       (driver noise)

    ``delta_ss`` is the steady-state steering-wheel angle of the vehicle model for a curvature
    (:func:`pipeline.sim.vehicle.steady_state_steering_wheel_angle`), ``kappa_des`` the curvature
    of the desired path (road curvature + d^2 y_des / ds^2, linearised), the feedback term is
    the lateral error predicted ``T_p`` seconds ahead from the current lateral velocity. A
    first-order neuromuscular lag ``T_nm`` turns ``u_cmd`` into the desired wheel angle
    ``delta_d``. The noise ``n`` is white noise through a 2nd-order Butterworth low-pass
    (band-limited), from a seed.

Arm (how the steering becomes a torque)
    ``T_driver = K_hold delta_d + K_arm (delta_d - delta) + B_arm (d delta_d - d delta)``.
    ``K_hold`` is the driver's internal model of the wheel's centring stiffness (the torque
    that holds the wheel at ``delta_d`` when nothing else acts; ``hold_fraction`` times K_w);
    ``K_arm``/``B_arm`` are the arm's stiffness and damping around the desired angle, so a
    controller torque that disagrees is resisted physically, and one that agrees is yielded to.

Adaptation (day 2)
    ``adaptation`` a in [0, 1] moves the desired path towards the controller's reference:
    ``y_des = (1 - a) y_personal + a y_reference``.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
import pandas as pd

from pipeline.road.geometry import DIRECTION_SIGN, Road

#: Class shapes (inner-positive offsets in metres, times in s relative to curve start).
#: Entry side = sign of ``pre_m``; a transition happens wherever consecutive knots inside the
#: 6-s curve phase lie on different sides of the +-0.1 m band (METHOD.md section 4).
CLASS_SHAPES: pd.DataFrame = pd.DataFrame(
    [
        # class, name,                          pre_m, apex_m, exit_m, apex_s, exit_s
        (1, "severe curve cutting",            -0.45, +0.45, -0.40, 2.4, 5.0),
        (2, "curve cutting",                   -0.45, +0.45, +0.30, 3.0, 6.5),
        (3, "biased inner",                    +0.40, +0.45, +0.30, 3.0, 6.5),
        (4, "centreline",                       0.00,  0.00,  0.00, 3.0, 6.5),
        (5, "biased outer",                    -0.40, -0.40, -0.30, 3.0, 6.5),
        (6, "counter curve cutting",           +0.40, -0.40, -0.30, 3.0, 6.5),
        (7, "severe counter curve cutting",    +0.40, -0.40, +0.35, 2.4, 5.0),
    ],
    columns=["cls", "name", "pre_m", "apex_m", "exit_m", "apex_s", "exit_s"],
).set_index("cls")

#: Classes a curve of a driver of a class may fall into instead (curve-to-curve variation).
NEIGHBOUR_CLASSES: dict[int, tuple[int, ...]] = {
    1: (2,), 2: (1, 3, 5), 3: (2, 4), 4: (3, 5), 5: (2, 4, 6), 6: (5, 7), 7: (6,),
}


@dataclass(frozen=True)
class CurveShape:
    """Shape parameters of one curve's desired lateral profile (inner-positive, METHOD sec. 4)."""

    pre_m: float
    apex_m: float
    exit_m: float
    onset_s: float = 5.0
    pre_hold_s: float = 0.5
    apex_s: float = 3.0
    exit_s: float = 6.5
    return_s: float = 3.0

    def knots(self) -> tuple[np.ndarray, np.ndarray]:
        """Knot times [s from curve start] and inner-positive offsets [m]."""
        t = np.array([-self.onset_s, -self.pre_hold_s, self.apex_s, self.exit_s, self.exit_s + self.return_s])
        u = np.array([0.0, self.pre_m, self.apex_m, self.exit_m, 0.0])
        return t, u


def class_shape(cls: int, **overrides: float) -> CurveShape:
    """The :data:`CLASS_SHAPES` row of a class as a :class:`CurveShape` (fields overridable)."""
    row = CLASS_SHAPES.loc[int(cls)]
    values = dict(pre_m=row.pre_m, apex_m=row.apex_m, exit_m=row.exit_m, apex_s=row.apex_s, exit_s=row.exit_s)
    values.update(overrides)
    return CurveShape(**{k: float(v) for k, v in values.items()})


@dataclass(frozen=True)
class SteeringParams:
    """Gains of the linear preview steering law, the neuromuscular lag and the arm."""

    preview_s: float = 1.2  # T_p: look-ahead time of the lateral-error feedback [s]
    feedback_gain_rad_per_m: float = 0.15  # K_p: wheel angle per metre of previewed error
    feedforward_gain: float = 1.0  # K_ff: share of the steady-state angle of the previewed curvature
    feedforward_preview_s: float = 0.25  # T_ff: how far ahead the feedforward looks [s]
    neuromuscular_s: float = 0.1  # T_nm: first-order lag from command to desired wheel angle [s]
    arm_stiffness_nm_per_rad: float = 3.0  # K_arm
    arm_damping_nms_per_rad: float = 0.3  # B_arm
    hold_fraction: float = 1.0  # K_hold = hold_fraction * K_w (driver's model of the wheel)
    noise_rad: float = 0.0025  # sd of the band-limited steering-command noise [rad of wheel]
    noise_cutoff_hz: float = 0.5  # band limit of the noise (2nd-order Butterworth) [Hz]


@dataclass(frozen=True)
class DriverParams:
    """One synthetic driver: a shape per curve direction, steering gains, adaptation, seed."""

    right: CurveShape
    left: CurveShape
    steering: SteeringParams = field(default_factory=SteeringParams)
    adaptation: float = 0.0
    #: Per-curve shapes overriding ``right``/``left`` (curve number -> shape), for curve-to-curve variation.
    curve_shapes: dict[int, CurveShape] = field(default_factory=dict)

    def shape_for(self, curve: int, direction: str) -> CurveShape:
        if curve in self.curve_shapes:
            return self.curve_shapes[curve]
        return self.left if direction == "left" else self.right

    def with_adaptation(self, adaptation: float) -> DriverParams:
        return replace(self, adaptation=float(np.clip(adaptation, 0.0, 1.0)))


def class_driver(right_class: int, left_class: int, steering: SteeringParams | None = None) -> DriverParams:
    """A driver of the class pair ``R<right>L<left>`` with the class-table shapes."""
    return DriverParams(right=class_shape(right_class), left=class_shape(left_class),
                        steering=steering or SteeringParams())


# -- desired path along the road -----------------------------------------------------------

def smootherstep(x: np.ndarray) -> np.ndarray:
    """Quintic 6x^5 - 15x^4 + 10x^3 on [0, 1] (clipped): zero 1st and 2nd derivative at both ends."""
    x = np.clip(x, 0.0, 1.0)
    return x * x * x * (x * (6.0 * x - 15.0) + 10.0)


def knot_profile(t_rel_s: np.ndarray, knot_t_s: np.ndarray, knot_u_m: np.ndarray) -> np.ndarray:
    """Offset at times ``t_rel_s`` of the smootherstep chain through the knots (0 outside)."""
    t_rel_s = np.asarray(t_rel_s, dtype=float)
    order = np.argsort(knot_t_s, kind="stable")
    kt, ku = np.asarray(knot_t_s, float)[order], np.asarray(knot_u_m, float)[order]
    seg = np.clip(np.searchsorted(kt, t_rel_s, side="right") - 1, 0, kt.size - 2)
    span = np.maximum(kt[seg + 1] - kt[seg], 1e-9)
    u = ku[seg] + (ku[seg + 1] - ku[seg]) * smootherstep((t_rel_s - kt[seg]) / span)
    return np.where((t_rel_s < kt[0]) | (t_rel_s > kt[-1]), 0.0, u)


def desired_lateral(station_m: np.ndarray, road: Road, driver: DriverParams, speed_mps: float) -> np.ndarray:
    """The driver's personal desired lateral offset [m, positive left] at each station.

    The per-curve profiles are summed (their windows do not overlap on the default road: the
    longest window reaches 7 s before and ~10 s after a curve start, the curves are 17 s apart).
    """
    station_m = np.asarray(station_m, dtype=float)
    out = np.zeros_like(station_m)
    for row in road.curves.itertuples():  # one iteration per curve (12), vectorised inside
        shape = driver.shape_for(int(row.curve), row.direction)
        kt, ku = shape.knots()
        t_rel = (station_m - row.station_start) / speed_mps
        out += DIRECTION_SIGN[row.direction] * knot_profile(t_rel, kt, ku)
    return out


def second_derivative(values: np.ndarray, step: float) -> np.ndarray:
    """d^2 values / dx^2 on a uniform grid (central differences, one-sided at the ends)."""
    return np.gradient(np.gradient(values, step), step)


def band_limited_noise(n_samples: int, dt_s: float, sd: float, cutoff_hz: float, rng: np.random.Generator) -> np.ndarray:
    """White noise through a 2nd-order Butterworth low-pass, scaled to standard deviation ``sd``.

    The filter is run forward only (causal, like a human's slow wandering) after a burn-in of
    ``5 / cutoff`` seconds so the series starts stationary.
    """
    from scipy.signal import butter, lfilter

    if sd <= 0 or n_samples == 0:
        return np.zeros(n_samples)
    burn = int(np.ceil(5.0 / (cutoff_hz * dt_s)))
    b, a = butter(2, cutoff_hz, fs=1.0 / dt_s)
    white = rng.standard_normal(n_samples + burn)
    coloured = lfilter(b, a, white)[burn:]
    # scale by the filter's exact stationary gain (not the sample sd), so the noise level does
    # not depend on the run length
    from scipy.integrate import trapezoid
    from scipy.signal import freqz

    w, h = freqz(b, a, worN=8192)
    gain = np.sqrt(trapezoid(np.abs(h) ** 2, w) / np.pi)
    return sd * coloured / gain
