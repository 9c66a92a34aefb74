from pydantic import Field

from pipeline.config import StageConfig


class Config(StageConfig):
    """Reference trajectories (HCR) from day-1 driving (METHOD.md section 5)."""

    grid_step_m: float = Field(0.5, gt=0, description="station step of the resampled lateral profile [m]")
    steering_ratio: float = Field(16.0, gt=0, description="steering ratio R_s from road-wheel to steering-wheel angle")
