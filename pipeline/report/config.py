from pydantic import Field

from pipeline._config_base import StageConfig


class Config(StageConfig):
    """The HTML report (reports/index.html): tables, figures, provenance, hypotheses."""

    title: str = Field("Haptic shared control: driver acceptance of trajectory type", description="title of reports/index.html")
    embed_figures: bool = Field(True, description="embed figures as base64 PNG so that index.html is one self-contained file")
    max_table_rows: int = Field(200, gt=0, description="rows of a table shown in the report (the CSV keeps all)")
