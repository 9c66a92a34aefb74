from pydantic import Field

from pipeline.config import StageConfig


class Config(StageConfig):
    """Offline simulation of driver + FDCA controller + steering wheel (METHOD.md section 10)."""

    dt_s: float = Field(0.01, gt=0, description="simulation time step [s]")
