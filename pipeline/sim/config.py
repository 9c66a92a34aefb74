from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field

from pipeline._config_base import StageConfig

TUNING_NAMES = ("centreline", "curve_cutting", "counter_curve_cutting")


class VehicleConfig(StageConfig):
    """Linear single-track (bicycle) model of the car (METHOD.md section 10).

    ``c_f`` and ``c_r`` are per tyre: the model's coefficients carry a factor 2 (two tyres per
    axle), so the axle cornering stiffnesses are ``2 c_f`` and ``2 c_r``.
    """

    l_f: float = Field(1.127, gt=0, description="distance centre of gravity -> front axle [m]")
    l_r: float = Field(1.485, gt=0, description="distance centre of gravity -> rear axle [m]")
    M: float = Field(1476.0, gt=0, description="vehicle mass [kg]")
    J: float = Field(1810.0, gt=0, description="yaw moment of inertia [kg m^2]")
    c_f: float = Field(65000.0, gt=0, description="cornering stiffness of one front tyre [N/rad]")
    c_r: float = Field(57000.0, gt=0, description="cornering stiffness of one rear tyre [N/rad] (choice: the thesis prints 5700 once, which makes the car unstable)")
    R_s: float = Field(16.0, gt=0, description="steering ratio: steering-wheel angle / road-wheel angle [-]")
    l_s: float = Field(5.0, gt=0, description="look-ahead distance of the lateral error y_L (driver's near point) [m]")
    V: float = Field(22.22, gt=0, description="constant forward speed V_x [m/s] (80 km/h)")


class DriverTuningConfig(StageConfig):
    """Gains of the Saleh et al. (2011) two-point driver model."""

    K_p: float = Field(description="far-point (anticipatory) gain [-]")
    K_c: float = Field(description="near-point (compensatory) gain [m/s]; enters as K_c / V")
    T_L: float = Field(3.0, gt=0, description="lead time constant of the compensatory lead-lag [s]")
    T_l: float = Field(1.0, gt=0, description="lag time constant of the compensatory lead-lag [s]")


class DriverConfig(StageConfig):
    """Saleh et al. (2011) driver model: near/far angles, lead-lag, delay, neuromuscular lag."""

    tau_p_s: float = Field(0.04, ge=0, description="driver's processing delay tau_p, first-order Pade approximation [s]")
    neuromuscular_s: float = Field(0.1, gt=0, description="time constant of the neuromuscular lag 1/(T_N s + 1) [s]")
    far_point_delta_m: float = Field(1.8, gt=0, description="delta: distance COG -> road edge used for the tangent-point distance D_far = sqrt(delta^2 + 2 delta R) [m] (choice)")
    far_point_radius_m: float = Field(204.0, gt=0, description="R in D_far: the curve radius of the road (a constant, so that theta_far = kappa D_far is linear in kappa) [m]")
    tunings: dict[str, DriverTuningConfig] = Field(
        default_factory=lambda: {
            "centreline": DriverTuningConfig(K_p=1.5, K_c=18.0),
            "curve_cutting": DriverTuningConfig(K_p=2.7, K_c=15.0),
            "counter_curve_cutting": DriverTuningConfig(K_p=1.4, K_c=5.0),
        },
        description="named driver tunings (K_p, K_c, T_L, T_l); the grid's driver and HCR tunings refer to these names",
    )


class WheelConfig(StageConfig):
    """Steering-wheel dynamics J_w s^2 + B_w s + K_w."""

    J_w: float = Field(gt=0, description="steering-wheel inertia [kg m^2]")
    B_w: float = Field(ge=0, description="steering-wheel damping [Nm s/rad]")
    K_w: float = Field(gt=0, description="steering-wheel stiffness [Nm/rad]")


class ControllerConfig(StageConfig):
    """Four-Design-Choice-Architecture haptic controller (METHOD.md section 6)."""

    K_s: float = Field(0.08, description="lateral-error gain of the feedback [Nm/m]")
    K_psi_per_deg: float = Field(0.03, description="heading-error gain of the feedback [Nm/deg]: the heading error enters in degrees")
    K_SoHF: float = Field(1.5, ge=0, description="strength of haptic feedback K_SoHF [-]")
    K_LoHS: float = Field(0.92, ge=0, le=1, description="level of haptic support (feedforward gain) of a single simulation [-]; the grid uses grid_k_lohs")
    K_LoHA: float = Field(0.0, ge=0, description="level of haptic authority: extra stiffness T_LoHA = K_LoHA (delta_R - delta) [Nm/rad] (choice of form; 0 = off, the default)")
    feedforward: Literal["identity", "inverse_wheel"] = Field("identity", description="F(s) of T_ff = K_LoHS F(s) delta_R: identity [Nm/rad, gain 1] (thesis simulation) or the inverse wheel dynamics J_w s^2 + B_w s + K_w behind a low-pass (thesis experiment)")
    ff_lowpass_rad_s: float = Field(20.0, gt=0, description="corner frequency of the second-order low-pass 1/(s/w_c + 1)^2 behind the inverse wheel dynamics of the feedforward [rad/s] (choice)")
    sharing: Literal["complement", "thesis"] = Field("complement", description="wheel torque sharing: complement = K_co_fdc 1, K_co_dr 1 - K_LoHS (choice); thesis = thesis_k_co_dr / thesis_k_co_fdc")
    thesis_k_co_dr: float = Field(0.37, ge=0, le=1, description="driver share K_co_dr of the `thesis` sharing [-]")
    thesis_k_co_fdc: float = Field(0.63, ge=0, le=1, description="controller share K_co_fdc of the `thesis` sharing [-]")


class Config(StageConfig):
    """Offline simulation of driver + FDCA controller + steering wheel (METHOD.md section 10)."""

    enabled: bool = Field(True, description="run the offline simulation stage (hsc simulate) as part of hsc run / dvc repro")
    dt_s: float = Field(0.01, gt=0, description="simulation time step [s] (100 Hz)")
    input_hold: Literal["zoh", "foh"] = Field("zoh", description="how exogenous inputs (curvature, reference) vary within a step of the exact discretisation: zero-order hold (constant) or first-order hold (linear, exact for the piecewise-linear clothoid curvature)")
    vehicle: VehicleConfig = Field(default_factory=VehicleConfig, description="linear bicycle model parameters")
    driver: DriverConfig = Field(default_factory=DriverConfig, description="Saleh et al. (2011) driver model and its tunings")
    wheel_sets: dict[str, WheelConfig] = Field(
        default_factory=lambda: {
            "thesis_simulation": WheelConfig(J_w=0.005, B_w=0.03, K_w=1.0),
            "experiment": WheelConfig(J_w=0.0258, B_w=0.1114, K_w=0.4984),
        },
        description="named steering-wheel parameter sets: thesis simulation and re-identified for the experiment",
    )
    wheel: str = Field("thesis_simulation", description="name of the wheel parameter set (a key of wheel_sets) used by the simulation")
    derivative_filter_rad_s: float = Field(20.0, gt=0, description="corner of the filter s/(s/w + 1) on each derivative of the angle -> torque wheel dynamics [rad/s]")
    controller: ControllerConfig = Field(default_factory=ControllerConfig, description="FDCA controller and torque sharing")
    curve_direction: Literal["left", "right"] = Field("left", description="direction of the single curve of the scenario grid")
    curve_radius_m: float = Field(204.0, gt=0, description="radius of the scenario curve's arc [m] (as the road section's radius_m)")
    curve_clothoid_m: float = Field(40.0, ge=0, description="length of the scenario curve's entry and exit clothoids [m]")
    curve_arc_m: float = Field(53.3, gt=0, description="length of the scenario curve's arc [m] (40 + 53.3 + 40 m = 6 s at 80 km/h)")
    pre_straight_s: float = Field(1.0, ge=0, description="straight driven before the scenario curve [s] (choice)")
    post_straight_s: float = Field(3.0, ge=0, description="straight driven after the scenario curve [s] (choice)")
    hcr_reference: Literal["recorded", "derived"] = Field("recorded", description="HCR of the grid from the driver-alone run: its recorded lateral, heading and wheel angle (recorded), or its lateral only with heading and wheel angle derived from the path (derived, as METHOD section 5)")
    derived_steer_model: Literal["steady_state", "dynamic"] = Field("steady_state", description="wheel angle of a reference without a steer column (e.g. hcr_reference: derived), from its path curvature: steady_state = the steady-state bicycle model (METHOD section 5), dynamic = the inverse bicycle dynamics applied non-causally behind a zero-phase low-pass (as hcr.steer_model)")
    derived_steer_lowpass_hz: float = Field(2.0, gt=0, description="corner frequency of the zero-phase low-pass 1/(1 + (f/f_c)^4) of derived_steer_model: dynamic [Hz] (as hcr.steer_lowpass_hz)")
    grid_drivers: list[str] = Field(default_factory=lambda: list(TUNING_NAMES), description="driver tunings of the grid (names of driver.tunings)")
    grid_hcrs: list[str] = Field(default_factory=lambda: list(TUNING_NAMES), description="HCR tunings of the grid: the driver-alone run of these tunings")
    grid_k_lohs: list[Annotated[float, Field(ge=0, le=1)]] = Field(default_factory=lambda: [0.5, 0.92], min_length=1, description="feedforward gains K_LoHS of the grid")
    weber_fraction: float = Field(0.1, ge=0, lt=1, description="w of the thesis conflict definition, max |T_hsc| over the whole scenario window")
    divergence_lateral_m: float = Field(20.0, gt=0, description="|lateral| beyond which a simulation counts as diverged (unstable configuration) and raises an error [m]")
