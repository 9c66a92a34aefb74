"""Stage: metrics."""
from typing import Literal

from pydantic import Field

from pipeline._config_base import StageConfig


class Config(StageConfig):
    """Torque, conflict and driving metrics per curve and phase (METHOD.md section 7)."""

    conflict_definition: str = Field("thesis", description="name of the conflict definition in pipeline.metrics.conflict.DEFINITIONS")
    weber_fraction: float = Field(0.1, ge=0, lt=1, description="w: driver torque must exceed w * max|T_hsc| of the window to count as conflict")
    conflict_max_window: Literal["curve_window", "run"] = Field("curve_window", description="choice (METHOD.md section 7): where max|T_hsc| of the Weber threshold is taken: curve_window = the curve's prepositioning + curve window, run = the whole run (the thesis: 'percentage of time of the trial')")
    conflict_torque: Literal["mean_in_conflict", "time_weighted"] = Field("mean_in_conflict", description="choice (METHOD.md section 7): conflict_torque_nm = mean |T_hsc - T_dr| over the conflict samples, 0 when none (mean_in_conflict), or mean of O(t) |T_hsc - T_dr| over the phase (time_weighted)")
    aggregate: str = Field("median", pattern="^(median|mean)$", description="aggregation of curves per participant x condition x direction x phase")
    day2_runs: Literal["all", "first", "last"] = Field("all", description="choice (METHOD.md section 7): measured haptic runs of a condition that count, per participant and condition: all (pooled), first or last (lowest / highest trial; the thesis analysed one run per condition); the day-2 reclassification follows it")
    curve_threshold_fraction: float = Field(0.2, ge=0, description="appendix_e_threshold: in the curve phase |T_driver| must exceed (1 + this) * mean |T_driver| of the prepositioning phase")
    srr_gap_deg: float = Field(2.0, gt=0, description="steering reversal rate: smallest steering-wheel angle change that counts as a reversal [deg]")
    srr_cutoff_hz: float = Field(0.6, gt=0, description="steering reversal rate: cut-off of the 2nd-order zero-phase Butterworth low-pass [Hz]")
    srr_window: Literal["whole_run", "window"] = Field("whole_run", description="steering reversal rate of a phase: reversals found on the whole run's filtered signal and counted in the phase where they complete (whole_run), or the phase filtered and walked alone as the reference MATLAB code does, whose first sample is then a stationary point (window)")
    entropy_interval_s: float = Field(0.15, gt=0, description="steering entropy: resampling interval of the 2nd-order Taylor prediction (Nakayama et al. 1999: 150 ms) [s]")
    entropy_alpha_percentile: float = Field(90.0, gt=0, lt=100, description="steering entropy: alpha = this percentile of |prediction error| of the baseline [%]")
    entropy_baseline: Literal["manual", "own_run"] = Field("manual", description="steering entropy: baseline of alpha: manual = the participant's measured runs without controller, pooled (NaN without any), own_run = each run's own whole signal")
    tlc_cap_s: float = Field(20.0, gt=0, description="time-to-line-crossing values above this (or no crossing at all) are reported as this value [s]")
    workers: int = Field(0, ge=0, description="parallel worker processes over runs; 0 = number of cores, 1 = no parallelism")
