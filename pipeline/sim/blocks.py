"""The blocks of the closed loop (METHOD.md sections 6 and 10), each a :class:`LinearBlock`.

Signal names (units) used to wire them:

=====================  =======  ==============================================================
signal                 unit     produced by
=====================  =======  ==============================================================
beta, r, psi_L, y_L    rad ...  vehicle (states); ``lateral`` [m] = y_L - l_s psi_L
steer                  rad      steering wheel (angle); ``steer_rate`` [rad/s]
steer_desired          rad      Saleh driver: the wheel angle the driver wants
torque_driver          Nm       driver torque: wheel angle -> torque of ``steer_desired``
torque_ff, torque_fb   Nm       FDCA feedforward (LoHS) and feedback (SoHF)
torque_loha            Nm       FDCA level-of-haptic-authority term (0 by default)
torque_hsc             Nm       FDCA total = ff + fb + loha
torque_wheel           Nm       sharing: K_co_dr torque_driver + K_co_fdc torque_hsc
=====================  =======  ==============================================================

Exogenous: ``curvature`` [1/m] of the road at the car's station; ``reference_lateral`` [m],
``reference_psi`` [rad, relative to the road tangent], ``reference_steer`` [rad] of the HCR
point at the car's station; ``driver_noise`` [rad] added to the driver's steering command.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pipeline.errors import PipelineError
from pipeline.sim.config import ControllerConfig, DriverConfig, DriverTuningConfig, VehicleConfig, WheelConfig
from pipeline.sim.lti import LinearBlock, static_block


def far_point_distance_m(driver: DriverConfig) -> float:
    """Tangent-point distance D_far = sqrt(delta^2 + 2 delta R) [m]."""
    d, R = driver.far_point_delta_m, driver.far_point_radius_m
    return math.sqrt(d * d + 2 * d * R)


def lead_lag_block(name: str, T_L: float, T_l: float, signal_in: str, signal_out: str) -> LinearBlock:
    """(T_L s + 1)/(T_l s + 1): state x = in/(T_l s + 1), out = (T_L/T_l) in + (1 - T_L/T_l) x."""
    lead = T_L / T_l
    return LinearBlock(name, np.array([[-1.0 / T_l]]), np.array([[1.0 / T_l]]), np.array([[1.0 - lead]]),
                       np.array([[lead]]), inputs=(signal_in,), outputs=(signal_out,))


def pade_delay_block(name: str, tau_s: float, signal_in: str, signal_out: str) -> LinearBlock:
    """First-order Pade delay (1 - tau s/2)/(1 + tau s/2) = -1 + 2/(tau s/2 + 1); tau = 0: identity."""
    if tau_s == 0:
        return static_block(name, {signal_out: {signal_in: 1.0}}, inputs=(signal_in,))
    a = 2.0 / tau_s
    return LinearBlock(name, np.array([[-a]]), np.array([[a]]), np.array([[2.0]]), np.array([[-1.0]]),
                       inputs=(signal_in,), outputs=(signal_out,))


def first_order_lag_block(name: str, T_s: float, signal_in: str, signal_out: str) -> LinearBlock:
    """1/(T s + 1); its state is the output."""
    return LinearBlock(name, np.array([[-1.0 / T_s]]), np.array([[1.0 / T_s]]), np.array([[1.0]]), np.zeros((1, 1)),
                       inputs=(signal_in,), outputs=(signal_out,))


def saleh_driver_blocks(tuning: DriverTuningConfig, driver: DriverConfig, vehicle: VehicleConfig) -> list[LinearBlock]:
    """Saleh et al. (2011) two-point driver: ``y_L, psi_L, curvature, driver_noise -> steer_desired``.

    theta_near = y_L / l_s + psi_L, theta_far = D_far kappa,
    u = K_p theta_far - (K_c / V) (T_L s + 1)/(T_l s + 1) theta_near + noise,
    steer_desired = 1/(T_N s + 1) * (1 - tau_p s/2)/(1 + tau_p s/2) * u   [steering-wheel rad].
    """
    angles = static_block(
        "driver_angles",
        {"theta_near": {"y_L": 1.0 / vehicle.l_s, "psi_L": 1.0}, "theta_far": {"curvature": far_point_distance_m(driver)}},
        inputs=("y_L", "psi_L", "curvature"),
    )
    command = static_block(
        "driver_command",
        {"driver_u": {"theta_far": tuning.K_p, "theta_near_leadlag": -tuning.K_c / vehicle.V, "driver_noise": 1.0}},
        inputs=("theta_far", "theta_near_leadlag", "driver_noise"),
    )
    return [
        angles,
        lead_lag_block("driver_leadlag", tuning.T_L, tuning.T_l, "theta_near", "theta_near_leadlag"),
        command,
        pade_delay_block("driver_delay", driver.tau_p_s, "driver_u", "driver_u_delayed"),
        first_order_lag_block("driver_neuromuscular", driver.neuromuscular_s, "driver_u_delayed", "steer_desired"),
    ]


def _filtered_impedance(J: float, Bd: float, K: float, w_f: float) -> tuple[np.ndarray, ...]:
    """(A, B, C, D) of T = J Df^2 a + Bd Df a + K a, Df = s/(s/w_f + 1), input the angle a.

    States m1 = a/(s/w_f + 1), m2 = (Df a)/(s/w_f + 1): Df a = w_f (a - m1),
    Df^2 a = w_f (Df a - m2).
    """
    A = np.array([[-w_f, 0.0], [-w_f * w_f, -w_f]])
    B = np.array([[w_f], [w_f * w_f]])
    # Df a = -w_f m1 + w_f a ; Df^2 a = w_f(Df a - m2) = -w_f^2 m1 - w_f m2 + w_f^2 a
    C = np.array([[-J * w_f * w_f - Bd * w_f, -J * w_f]])
    D = np.array([[J * w_f * w_f + Bd * w_f + K]])
    return A, B, C, D


def driver_torque_block(wheel: WheelConfig, derivative_filter_rad_s: float) -> LinearBlock:
    """Driver torque from the desired angle through the wheel's angle -> torque dynamics.

    T_driver = (J_w Df^2 + B_w Df + K_w) steer_desired with Df = s/(s/w_f + 1): the torque
    that would hold the free wheel on the angle the driver wants.
    """
    A, B, C, D = _filtered_impedance(wheel.J_w, wheel.B_w, wheel.K_w, derivative_filter_rad_s)
    return LinearBlock("driver_torque", A, B, C, D, inputs=("steer_desired",), outputs=("torque_driver",))


def wheel_block(wheel: WheelConfig) -> LinearBlock:
    """Steering wheel: ``steer = torque_wheel / (J_w s^2 + B_w s + K_w)``; states [steer, steer_rate]."""
    A = np.array([[0.0, 1.0], [-wheel.K_w / wheel.J_w, -wheel.B_w / wheel.J_w]])
    B = np.array([[0.0], [1.0 / wheel.J_w]])
    return LinearBlock("wheel", A, B, np.eye(2), np.zeros((2, 1)), inputs=("torque_wheel",), outputs=("steer", "steer_rate"))


def feedback_block(ctrl: ControllerConfig) -> LinearBlock:
    """SoHF: T_fb = K_SoHF (K_s e_lat + K_psi e_psi[deg]).

    e_lat = reference_lateral - lateral (positive when the reference is left of the car),
    e_psi = reference_psi - psi_L (both relative to the road tangent at the same station,
    so their difference is psi_R - psi of the world frame; small angles need no wrapping).
    """
    k_lat = ctrl.K_SoHF * ctrl.K_s
    k_psi = ctrl.K_SoHF * ctrl.K_psi_per_deg * 180.0 / math.pi
    return static_block(
        "feedback",
        {"torque_fb": {"reference_lateral": k_lat, "lateral": -k_lat, "reference_psi": k_psi, "psi_L": -k_psi}},
        inputs=("reference_lateral", "lateral", "reference_psi", "psi_L"),
    )


def feedforward_block(ctrl: ControllerConfig, wheel: WheelConfig, k_lohs: float) -> LinearBlock:
    """LoHS: T_ff = K_LoHS F(s) reference_steer.

    ``identity``: F = 1 [Nm/rad]. ``inverse_wheel``: F = (J_w s^2 + B_w s + K_w)/(s/w_c + 1)^2.
    """
    if ctrl.feedforward == "identity":
        return static_block("feedforward", {"torque_ff": {"reference_steer": k_lohs}}, inputs=("reference_steer",))
    # Unlike the driver's filtered impedance, here the whole polynomial sits behind one
    # low-pass L(s) = 1/(s/w+1)^2, so its static gain and its s-terms are exactly the wheel's.
    w = ctrl.ff_lowpass_rad_s
    # L(s) as a 2-state chain l1 = a/(s/w+1), l2 = l1/(s/w+1); s l2 = w (l1 - l2),
    # s^2 l2 = w (s l1 - s l2) = w (w (a - l1) - w (l1 - l2)).
    A = np.array([[-w, 0.0], [w, -w]])
    B = np.array([[w], [0.0]])
    J, Bw, K = wheel.J_w, wheel.B_w, wheel.K_w
    # T = J s^2 l2 + Bw s l2 + K l2
    C = np.array([[J * (-2 * w * w) + Bw * w, J * w * w - Bw * w + K]])
    D = np.array([[J * w * w]])
    return LinearBlock("feedforward", A, B, k_lohs * C, k_lohs * D, inputs=("reference_steer",), outputs=("torque_ff",))


def authority_block(ctrl: ControllerConfig) -> LinearBlock:
    """LoHA: T_LoHA = K_LoHA (reference_steer - steer), a stiffness around the reference angle."""
    k = ctrl.K_LoHA
    return static_block("authority", {"torque_loha": {"reference_steer": k, "steer": -k}}, inputs=("reference_steer", "steer"))


def controller_sum_block() -> LinearBlock:
    return static_block("fdca", {"torque_hsc": {"torque_ff": 1.0, "torque_fb": 1.0, "torque_loha": 1.0}},
                        inputs=("torque_ff", "torque_fb", "torque_loha"))


@dataclass(frozen=True)
class Sharing:
    """Shares of the wheel torque: torque_wheel = k_co_dr T_driver + k_co_fdc T_fdca."""

    k_co_dr: float
    k_co_fdc: float


def sharing_gains(ctrl: ControllerConfig, k_lohs: float) -> Sharing:
    """``complement``: K_co_fdc = 1, K_co_dr = 1 - K_LoHS; ``thesis``: the fixed shares."""
    if ctrl.sharing == "complement":
        if k_lohs > 1:
            raise PipelineError(f"K_LoHS = {k_lohs} > 1 leaves a negative driver share with `complement` sharing",
                                column="sim.controller.K_LoHS", hint="use K_LoHS <= 1 or sharing: thesis")
        return Sharing(k_co_dr=1.0 - k_lohs, k_co_fdc=1.0)
    return Sharing(k_co_dr=ctrl.thesis_k_co_dr, k_co_fdc=ctrl.thesis_k_co_fdc)


def sharing_block(share: Sharing) -> LinearBlock:
    return static_block("sharing", {"torque_wheel": {"torque_driver": share.k_co_dr, "torque_hsc": share.k_co_fdc}},
                        inputs=("torque_driver", "torque_hsc"))


def controller_blocks(ctrl: ControllerConfig, wheel: WheelConfig, k_lohs: float) -> list[LinearBlock]:
    """Feedforward, feedback, authority and their sum ``torque_hsc``."""
    return [feedforward_block(ctrl, wheel, k_lohs), feedback_block(ctrl), authority_block(ctrl), controller_sum_block()]
