from pydantic import Field

from pipeline.config import StageConfig


class Config(StageConfig):
    """The HTML report."""

    title: str = Field("hsc-pipeline report", description="title of reports/index.html")
