"""Stage: subjective."""
from typing import Annotated

from pydantic import Field, model_validator

from pipeline._config_base import StageConfig


class Config(StageConfig):
    """Analysis of the CARS and Van der Laan questionnaires (METHOD.md section 8).

    Groups, within factors and levels come from the ``design`` section; the participants per
    group from participants.csv (or the questionnaire file).
    """

    usefulness_items: list[str] = Field(["q1", "q3", "q5", "q7", "q9"], min_length=2, description="Van der Laan items averaged into usefulness (only complete item sets are scored)")
    satisfaction_items: list[str] = Field(["q2", "q4", "q6", "q8"], min_length=2, description="Van der Laan items averaged into satisfaction (only complete item sets are scored)")
    quantile_method: str = Field("linear", pattern="^(linear|lower|higher|midpoint|nearest|hazen|weibull|median_unbiased|normal_unbiased)$", description="numpy quantile method of the quartiles and IQR ('linear' = R type 7, the R/pandas default)")
    significance_strong: float = Field(0.01, gt=0, lt=1, description="p below this is marked '**'")
    significance_weak: float = Field(0.05, gt=0, lt=1, description="p up to and including this is marked '*'")
    jitter_width: float = Field(0.15, ge=0, le=0.2, description="CARS figure: equal ratings of a group and condition are spread side by side over at most this half-width (condition spacing = 1)")

    @model_validator(mode="after")
    def _consistent(self):
        if not self.significance_strong < self.significance_weak:
            raise ValueError("significance_strong must be below significance_weak")
        if set(self.usefulness_items) & set(self.satisfaction_items):
            raise ValueError("an item cannot belong to both usefulness and satisfaction")
        return self
