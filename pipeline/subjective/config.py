"""Stage: subjective (its params section and the choice of the Friedman factor)."""
from __future__ import annotations

from dataclasses import dataclass

from pydantic import Field, model_validator

from pipeline._config_base import StageConfig
from pipeline.errors import PipelineError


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
    friedman_across: str | None = Field(None, description="within factor the Friedman tests (and their Wilcoxon follow-ups and the figures' colours) run across, at each level of the others; null = design.roles.reference when declared, else the first factor of design.within")

    @model_validator(mode="after")
    def _consistent(self):
        if not self.significance_strong < self.significance_weak:
            raise ValueError("significance_strong must be below significance_weak")
        if set(self.usefulness_items) & set(self.satisfaction_items):
            raise ValueError("an item cannot belong to both usefulness and satisfaction")
        return self


#: Why the Friedman factor was chosen (the ``across_reason`` column of subjective_friedman.csv).
ACROSS_REASONS = {
    "option": "named by subjective.friedman_across",
    "role": "the reference factor (design.roles.reference)",
    "first_factor": "the first within factor of design.within (subjective.friedman_across and design.roles.reference are null)",
}


@dataclass(frozen=True)
class FriedmanAcross:
    """The within factor the Friedman tests run across, and why it is that one.

    Attributes
    ----------
    factor : a factor of ``design.within``.
    reason : a key of :data:`ACROSS_REASONS`: ``"option"`` (``subjective.friedman_across``),
        ``"role"`` (``design.roles.reference``) or ``"first_factor"`` (neither is set).
    """

    factor: str
    reason: str

    @property
    def sentence(self) -> str:
        """One sentence for a methods paragraph, e.g. 'Friedman tests ran across hcr, the reference factor (design.roles.reference).'"""
        return f"Friedman tests ran across {self.factor}, {ACROSS_REASONS[self.reason]}."


def friedman_across(cfg, design) -> FriedmanAcross:
    """The factor of the Friedman tests: the option, else the reference role, else the first factor.

    Parameters
    ----------
    cfg : the ``subjective`` section (:class:`Config`).
    design : the ``design`` section (:class:`~pipeline.experiment.DesignConfig`).

    Returns
    -------
    FriedmanAcross

    Raises
    ------
    PipelineError
        ``subjective.friedman_across`` names a factor that ``design.within`` does not declare.

    Examples
    --------
    ``within: {ff: [0.5, 0.92], hcr: [...]}`` with ``roles: {reference: hcr}`` gives ``hcr``
    (``"role"``), although ``ff`` is written first: the order a YAML writer chose does not
    decide the analysis.
    """
    chosen = cfg.friedman_across
    if chosen is not None:
        if chosen not in design.within:
            raise PipelineError(
                f"subjective.friedman_across names {chosen!r}, not a within factor of design.within "
                f"({', '.join(design.factors)})",
                hint="name one of the design's within factors, or null (the reference factor, else the first factor)")
        return FriedmanAcross(chosen, "option")
    if design.reference_factor is not None:
        return FriedmanAcross(design.reference_factor, "role")
    return FriedmanAcross(design.factors[0], "first_factor")
