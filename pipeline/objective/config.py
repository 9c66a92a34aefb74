"""Stage: objective."""
from pydantic import Field

from pipeline._config_base import StageConfig


class Config(StageConfig):
    """Mixed ANOVAs of the objective measures of the haptic session (METHOD.md section 8)."""

    measures: list[str] = Field(
        default_factory=lambda: ["driver_torque_nm", "conflict_time_pct", "conflict_torque_nm", "feedback_torque_nm"],
        description="columns of condition_metrics.csv analysed, each per direction and phase",
    )
    figure_participant: str | None = Field(None, description="participant of the per-driver time-series and trajectory figures; null = the first participant of the data")
    subgroups: list[str] = Field(default_factory=lambda: ["R2L1", "R2L2"], description="driver labels (driver_labels.csv) compared in the conflict sub-group figure")
