from pydantic import Field

from pipeline.config import StageConfig


class Config(StageConfig):
    """Torque, conflict and driving metrics per curve and phase (METHOD.md section 7)."""

    conflict_definition: str = Field("thesis", description="name of the conflict definition in pipeline.metrics.conflict.DEFINITIONS")
    weber_fraction: float = Field(0.1, ge=0, lt=1, description="w: driver torque must exceed w * max|T_hsc| of the window to count as conflict")
    aggregate: str = Field("median", pattern="^(median|mean)$", description="aggregation of curves per participant x condition x direction x phase")
