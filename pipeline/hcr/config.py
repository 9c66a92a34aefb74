from typing import Literal

from pydantic import Field, field_validator

from pipeline._config_base import StageConfig


class Config(StageConfig):
    """Reference trajectories (HCR) from day-1 driving (METHOD.md section 5)."""

    grid_step_m: float = Field(0.5, gt=0, description="station step of the resampled lateral profile [m]")
    steering_ratio: float = Field(16.0, gt=0, description="steering ratio R_s from road-wheel to steering-wheel angle")
    class_pairs: list[str] | None = Field(None, description="class pairs R<right>L<left> whose class-average HCR is built; null (default) = the levels of the reference factor (design.roles.reference) that are class pairs, in design order (the demo's R4L4, R3L5, R2L1; none for levels such as inner/centre/outer)")
    centreline: Literal["zero", "driver_model"] = Field("zero", description="choice (METHOD.md section 5): the centreline HCR, also used for every class-4 direction of a class pair (R4L4 = the centreline): zero = exact zero offset, driver_model = the path of the sim section's Saleh driver model (centreline tuning) driving the curve alone, as the thesis generated it")
    class_average_source: str = Field("day1", min_length=1, description="choice (METHOD.md section 5): where the class-average HCRs come from: day1 = the current experiment's day-1 drivers, or PATH = a folder of earlier day-1 canonical runs (as hsc ingest writes them), classified with the classify section (the thesis built them from an earlier experiment); personalised HCRs always come from the current day 1")
    taper_m: float = Field(30.0, gt=0, description="length of the raised-cosine blend outside each curve window: the profile's edge value and slope are faded to zero over this distance on the straight [m]")
    derivative_window_m: float = Field(5.0, ge=0, description="length of the Savitzky-Golay window (cubic) for the lateral slope and second derivative used for heading and path curvature (0 = plain finite differences) [m]")
    steer_model: Literal["steady_state", "dynamic"] = Field("dynamic", description="how the reference steering-wheel angle delta_R follows from the path curvature (METHOD.md section 5): steady_state = the steady-state bicycle model R_s (L + K_us V^2) kappa_P (lags the car's yaw / side-slip response in the clothoids), dynamic (default: the only one whose centreline HCR the controller alone follows within 0.1 m) = the inverse of the bicycle model's steering-wheel angle -> path curvature dynamics applied along the whole road (non-causally: it anticipates the curvature) behind a zero-phase low-pass of steer_lowpass_hz (pipeline.sim.vehicle.dynamic_steering_wheel_angle)")
    steer_lowpass_hz: float = Field(2.0, gt=0, description="corner frequency f_c of the zero-phase low-pass 1/(1 + (f/f_c)^4) of steer_model: dynamic [Hz] (choice; for f_c >= 1 Hz it changes the controller-alone tracking of the centreline HCR by < 2 mm)")
    reference_heading: Literal["tangent", "yaw"] = Field("yaw", description="psi of the reference (METHOD.md section 5): the offset path's tangent (tangent) or the yaw angle a car holds on it in steady state, tangent minus the steady-state side-slip of the bicycle model (yaw, default; the FDCA heading feedback then does not fight the side-slip)")

    @field_validator("class_pairs")
    @classmethod
    def _pairs_are_labels(cls, pairs: list[str] | None) -> list[str] | None:
        import re

        if pairs is None:
            return None
        bad = [p for p in pairs if not re.fullmatch(r"R[1-7]L[1-7]", p)]
        if bad:
            raise ValueError(f"class pairs must look like R3L5 (classes 1..7), got {bad}")
        return pairs
