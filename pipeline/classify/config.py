from pydantic import Field

from pipeline.config import StageConfig


class Config(StageConfig):
    """Rule-based 7-class trajectory classifier (METHOD.md section 4)."""

    band_m: float = Field(0.1, gt=0, description="half-width of the centreline band [m]")
