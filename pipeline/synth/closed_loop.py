"""Closed loop of the synthetic experiment: the preview driver as blocks of the sim's LTI loop.

The car, steering wheel, FDCA controller (feedforward, feedback, authority, their sum) and the
torque sharing are the simulation stage's blocks (:mod:`pipeline.sim.vehicle`,
:mod:`pipeline.sim.blocks`), connected by signal name with :func:`pipeline.sim.lti.assemble`
and run with the sim's exact discretisation and doubling scan (no per-sample Python). This module adds only the driver (see :mod:`pipeline.synth.driver`):

``preview_driver`` block (1 state: the desired wheel angle ``delta_d``)
    inputs ``y_preview`` (the desired path's target at the look-ahead time), ``delta_ff``
    (steady-state angle of the previewed path curvature), ``driver_noise``, and the car's
    ``lateral``, ``beta``, ``psi_L``::

        u = K_ff delta_ff + K_p (y_preview - lateral - T_p V (beta + psi_L)) + noise
        delta_d' = (u - delta_d) / T_nm

    outputs ``steer_desired`` = delta_d and ``steer_desired_rate`` = delta_d'.
``arm`` block (static)
    ``torque_driver = K_hold steer_desired + K_arm (steer_desired - steer)
    + B_arm (steer_desired_rate - steer_rate)``.

Exogenous signals of a run: :data:`EXOGENOUS`. A manual run has the controller's reference
inputs at zero and a controller share of 0 in the sharing block.
"""

from __future__ import annotations

import numpy as np

from pipeline.sim.blocks import Sharing, controller_blocks, sharing_block, wheel_block
from pipeline.sim.lti import ClosedLoop, LinearBlock, assemble, discretize, propagate, static_block
from pipeline.sim.vehicle import vehicle_block
from pipeline.synth.driver import SteeringParams

EXOGENOUS = ("curvature", "y_preview", "delta_ff", "driver_noise", "reference_lateral", "reference_psi", "reference_steer")


def preview_driver_block(steering: SteeringParams, speed_mps: float) -> LinearBlock:
    """The preview steering law and neuromuscular lag (state ``delta_d``)."""
    kp, tp, tn = steering.feedback_gain_rad_per_m, steering.preview_s, steering.neuromuscular_s
    inputs = ("y_preview", "delta_ff", "driver_noise", "lateral", "beta", "psi_L")
    # u as a row over the inputs
    u = np.array([kp, steering.feedforward_gain, 1.0, -kp, -kp * tp * speed_mps, -kp * tp * speed_mps])
    A = np.array([[-1.0 / tn]])
    B = (u / tn)[None, :]
    C = np.array([[1.0], [-1.0 / tn]])
    D = np.vstack([np.zeros(len(inputs)), u / tn])
    return LinearBlock("preview_driver", A, B, C, D, inputs=inputs, outputs=("steer_desired", "steer_desired_rate"))


def arm_block(steering: SteeringParams, wheel_stiffness_nm_per_rad: float) -> LinearBlock:
    """Driver torque through the arm's stiffness and damping around the desired wheel angle."""
    k_hold = steering.hold_fraction * wheel_stiffness_nm_per_rad
    ka, ba = steering.arm_stiffness_nm_per_rad, steering.arm_damping_nms_per_rad
    return static_block(
        "arm",
        {"torque_driver": {"steer_desired": k_hold + ka, "steer": -ka, "steer_desired_rate": ba, "steer_rate": -ba}},
        inputs=("steer_desired", "steer", "steer_desired_rate", "steer_rate"),
    )


def closed_loop(sim_cfg, wheel: str, steering: SteeringParams, k_lohs: float | None,
                feedforward: str, sharing: Sharing) -> ClosedLoop:
    """The assembled LTI loop of one run; ``k_lohs`` None = manual run (controller share 0).

    ``feedforward`` (``identity``/``inverse_wheel``) overrides the sim section's choice, the
    wheel set is ``sim_cfg.wheel_sets[wheel]``.
    """
    from pipeline.errors import PipelineError

    if wheel not in sim_cfg.wheel_sets:
        raise PipelineError(f"unknown wheel set {wheel!r}", column="synth.wheel", hint=f"one of {sorted(sim_cfg.wheel_sets)}")
    wheel_cfg = sim_cfg.wheel_sets[wheel]
    ctrl = sim_cfg.controller.model_copy(update={"feedforward": feedforward})
    share = sharing if k_lohs is not None else Sharing(k_co_dr=sharing.k_co_dr, k_co_fdc=0.0)
    blocks = [
        vehicle_block(sim_cfg.vehicle),
        wheel_block(wheel_cfg),
        preview_driver_block(steering, sim_cfg.vehicle.V),
        arm_block(steering, wheel_cfg.K_w),
        *controller_blocks(ctrl, wheel_cfg, 0.0 if k_lohs is None else k_lohs),
        sharing_block(share),
    ]
    return assemble(blocks, EXOGENOUS)


def simulate_loop(system: ClosedLoop, exogenous: np.ndarray, dt_s: float, hold: str = "zoh",
                  outputs: tuple[str, ...] | None = None) -> dict[str, np.ndarray]:
    """Block outputs of one run (name -> (N,)) from the exogenous samples (N, 7); all by default.

    The sim's exact discretisation and doubling scan (:mod:`pipeline.sim.lti`); only the
    requested outputs are formed (the loop has about 25 block outputs, a log needs 7).
    """
    w = np.asarray(exogenous, dtype=float)
    Phi, G0, G1 = discretize(system.A, system.B, dt_s, hold)
    forcing = w[:-1] @ G0.T
    if hold == "foh":
        forcing += (np.diff(w, axis=0) / dt_s) @ G1.T
    x = propagate(Phi, forcing, np.zeros(system.A.shape[0]))
    names = system.outputs if outputs is None else outputs
    rows = [system.outputs.index(name) for name in names]
    y = x @ system.C[rows].T + w @ system.D[rows].T
    return {name: y[:, i] for i, name in enumerate(names)}
