from pydantic import Field

from pipeline._config_base import StageConfig


class Config(StageConfig):
    """Statistics engine: mixed ANOVA and sphericity corrections (METHOD.md section 8)."""

    correction: str = Field("auto", pattern="^(auto|none|gg|hf)$", description="sphericity correction reported as applied: auto = GG where Mauchly p < alpha")
    alpha: float = Field(0.05, gt=0, lt=1, description="significance level for Mauchly's test under the auto policy")
