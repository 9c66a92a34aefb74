from pydantic import Field

from pipeline.config import StageConfig


class Config(StageConfig):
    """Analysis of the CARS and Van der Laan questionnaires (METHOD.md section 8)."""

    questionnaires: str = Field("data/raw/questionnaires.csv", description="long-format questionnaire answers, one row per participant and condition")
