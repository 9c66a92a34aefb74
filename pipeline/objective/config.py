"""Stage: objective."""
from typing import Literal

from pydantic import Field

from pipeline._config_base import StageConfig


class Config(StageConfig):
    """Mixed ANOVAs of the objective measures of the haptic session (METHOD.md section 8)."""

    measures: list[str] = Field(
        default_factory=lambda: ["driver_torque_nm", "conflict_time_pct", "conflict_torque_nm", "feedback_torque_nm"],
        description="columns of condition_metrics.csv analysed, each per direction and phase",
    )
    figure_participant: str | None = Field(None, description="participant of the per-driver time-series and trajectory figures; null = the first participant of the data")
    subgroups: list[str] = Field(default_factory=lambda: ["R2L1", "R2L2"], description="driver labels (driver_labels.csv) compared in the conflict sub-group figure")
    pairwise: list[str] | None = Field(
        None,
        description="pairwise comparisons after each ANOVA (objective_pairwise.csv, objective_emmeans.csv): SPEC 'A' (levels of A averaged over the other factors) or 'A|B' (at each level of B), A and B within factors of design.within or group; specs naming group are left out with one group; null = the first within factor overall, at each level of every other within factor and at each group (thesis design: [hcr, hcr|ff, hcr|group])",
    )
    padjust: Literal["holm", "bonferroni", "none"] = Field("holm", description="p-value adjustment of the pairwise comparisons; each spec and each level of its B factor is one family (as emmeans)")
    figure_pairwise: list[str] | None = Field(None, description="specs of objective.pairwise whose significant comparisons are marked in the interaction figures ([] = no marks; null = the first within factor, e.g. [hcr])")
