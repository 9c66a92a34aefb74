"""Section ``figures``: file formats, print widths and the journal mode of every figure."""

from __future__ import annotations

from typing import Literal

from pydantic import Field, field_validator

from pipeline._config_base import StageConfig

FigureFormat = Literal["png", "pdf", "svg"]


class WidthConfig(StageConfig):
    """Print widths a figure is drawn at (a journal's column widths)."""

    single: float = Field(88.0, gt=20, description="single-column figure width [mm]; fonts are >= 7 pt at this width")
    double: float = Field(180.0, gt=20, description="double-column (full page) figure width [mm]")


class Config(StageConfig):
    """How every figure of the pipeline is drawn and saved (a params dependency of every figure-making stage)."""

    formats: list[FigureFormat] = Field(
        default_factory=lambda: ["png"], min_length=1,
        description="file formats of every figure: png (default; what the report embeds), pdf and/or svg (vector, for a journal) on request")
    width_mm: WidthConfig = Field(default_factory=WidthConfig, description="figure widths [mm]: every figure is drawn at the single or the double column width")
    journal: bool = Field(False, description="true = no figure titles and no stamps (the caption says what a title would; figures of synthetic data keep 'synthetic' in their file names)")
    dpi: int = Field(200, ge=72, le=1200, description="resolution of PNG files [dots per inch] at the declared width")
    factor_labels: dict[str, str] = Field(
        default_factory=dict,
        description="axis and legend label of each within factor (matplotlib mathtext allowed), e.g. {hcr: HCR, ff: 'K$_{LoHS}$'}; a factor not listed is labelled by its name")

    @field_validator("formats")
    @classmethod
    def _unique(cls, formats):
        if len(set(formats)) != len(formats):
            raise ValueError(f"repeated formats: {formats}")
        if "png" not in formats:
            # the report embeds PNGs; vector formats come in addition
            raise ValueError(f"formats must include png (the report shows PNGs); got {formats}")
        return formats
