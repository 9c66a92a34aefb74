"""Stage: metrics."""
from pydantic import Field

from pipeline._config_base import StageConfig


class Config(StageConfig):
    """Torque, conflict and driving metrics per curve and phase (METHOD.md section 7)."""

    conflict_definition: str = Field("thesis", description="name of the conflict definition in pipeline.metrics.conflict.DEFINITIONS")
    weber_fraction: float = Field(0.1, ge=0, lt=1, description="w: driver torque must exceed w * max|T_hsc| of the window to count as conflict")
    aggregate: str = Field("median", pattern="^(median|mean)$", description="aggregation of curves per participant x condition x direction x phase")
    curve_threshold_fraction: float = Field(0.2, ge=0, description="appendix_e_threshold: in the curve phase |T_driver| must exceed (1 + this) * mean |T_driver| of the prepositioning phase")
    srr_gap_deg: float = Field(2.0, gt=0, description="steering reversal rate: smallest steering-wheel angle change that counts as a reversal [deg]")
    srr_cutoff_hz: float = Field(0.6, gt=0, description="steering reversal rate: cut-off of the 2nd-order zero-phase Butterworth low-pass [Hz]")
    tlc_cap_s: float = Field(20.0, gt=0, description="time-to-line-crossing values above this (or no crossing at all) are reported as this value [s]")
    workers: int = Field(0, ge=0, description="parallel worker processes over runs; 0 = number of cores, 1 = no parallelism")
