from pydantic import Field

from pipeline.config import StageConfig


class Config(StageConfig):
    """Mixed ANOVAs of the objective measures of the haptic session (METHOD.md section 8)."""

    measures: list[str] = Field(
        default_factory=lambda: ["driver_torque_nm", "conflict_time_pct", "conflict_torque_nm", "feedback_torque_nm"],
        description="columns of condition_metrics.csv analysed, each per direction and phase",
    )
