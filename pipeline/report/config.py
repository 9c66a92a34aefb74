"""Stage: report. The report's options and the hypotheses it decides (``report.hypotheses``)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from pipeline._config_base import StageConfig

Level = str | float


class ContrastConfig(StageConfig):
    """A pairwise contrast ``a - b`` of one factor's levels (a row of a pairwise table)."""

    factor: str = Field(description="the factor whose levels are contrasted (a within factor of design.within, or group; @reference / @gain = the factor of design.roles.reference / design.roles.gain)")
    a: Level = Field(description="first level: the contrast's estimate is a - b")
    b: Level = Field(description="second level")


class SubsetConfig(StageConfig):
    """Which rows of the table a test reads; a key left out selects every value (all must pass)."""

    group: str | None = Field(None, description="driver group (design.groups): the contrast within this group, or the share among its drivers; null = all")
    direction: Literal["left", "right"] | None = Field(None, description="curve direction; null = every direction (each must pass)")
    phase: Literal["prepositioning", "curve"] | None = Field(None, description="phase; null = every phase (each must pass)")
    at: dict[str, Level] = Field(default_factory=dict, description="levels of other within factors the contrast is taken at (pairwise spec `factor|other`, e.g. {ff: 0.92}); empty = the main-effect contrast")


class HypothesisTestConfig(StageConfig):
    """One test that bears on a hypothesis, decided from the tables on disk (pipeline.report.hypotheses)."""

    kind: Literal["anova_effect", "contrast", "equivalence", "share"] = Field(
        description="anova_effect: an effect of reports/tables/objective_anova.csv; contrast: a row of a pairwise table; equivalence: TOST on that row; share: share or count of drivers with a manual-session label/class")
    measure: str = Field(description="anova_effect/contrast/equivalence: the measure column (e.g. conflict_time_pct); share: label (driver_labels.csv) or dominant_class (driver_classes.csv, per direction)")
    effect: str | None = Field(None, description="anova_effect: the effect as named in the ANOVA table (hcr, ff, group:hcr, ...; @reference / @gain stand for the roles' factors, e.g. group:@gain)")
    contrast: ContrastConfig | None = Field(None, description="contrast/equivalence: the two levels compared")
    subset: SubsetConfig = Field(default_factory=SubsetConfig, description="rows the test reads")
    predicted: Literal["greater", "less", "significant", "most_frequent"] = Field(
        "significant", description="contrast: a - b greater/less than 0 and significant (p_adj < alpha), or significant either way; anova_effect: significant; share: share (or count) greater/less than threshold, or most_frequent (the value is the most frequent one and its share > threshold)")
    value: Level | None = Field(None, description="share: the label (e.g. R3L5) or class number (e.g. 4) counted")
    statistic: Literal["share", "count"] = Field("share", description="share: compare the share (0-1) or the count of drivers with the threshold")
    bounds: tuple[float, float] | None = Field(None, description="equivalence: lower and upper equivalence bounds of a - b, in the measure's unit")
    threshold: float | None = Field(None, description="share: the share (0-1) or count the prediction is compared with (strictly)")
    table: str = Field("objective_pairwise", description="contrast/equivalence: stem of the pairwise table in reports/tables (columns measure, direction, phase, spec, by, level_a, level_b, estimate, se, df, t, p, p_adj)")
    alpha: float = Field(0.05, gt=0, lt=1, description="significance level of this test")

    @model_validator(mode="after")
    def _complete(self):
        if self.kind == "anova_effect" and not self.effect:
            raise ValueError("an anova_effect test needs `effect` (e.g. hcr, ff, group:hcr)")
        if self.kind in ("contrast", "equivalence") and self.contrast is None:
            raise ValueError(f"a {self.kind} test needs `contrast: {{factor, a, b}}`")
        if self.kind == "equivalence":
            if self.bounds is None or not self.bounds[0] < self.bounds[1]:
                raise ValueError("an equivalence test needs `bounds: [lo, hi]` with lo < hi")
        if self.kind == "share":
            if self.value is None or self.threshold is None:
                raise ValueError("a share test needs `value` (the label or class counted) and `threshold`")
            if self.predicted == "significant":
                raise ValueError("a share test predicts greater, less or most_frequent")
            if self.measure not in ("label", "dominant_class"):
                raise ValueError(f"a share test counts `label` or `dominant_class`, not {self.measure!r}")
        elif self.predicted == "most_frequent":
            raise ValueError("predicted: most_frequent is for share tests")
        if self.kind == "anova_effect" and self.predicted != "significant":
            raise ValueError("an anova_effect test predicts `significant` (F has no direction; use a contrast for one)")
        return self


class HypothesisConfig(StageConfig):
    """A hypothesis as the study states it and the tests that decide it."""

    id: str = Field(description="short label shown in the report, e.g. H.I")
    text: str = Field(description="the hypothesis as the study states it")
    tests: list[HypothesisTestConfig] = Field(min_length=1, description="the tests that decide it")
    combine: Literal["all", "any"] = Field("all", description="all: supported when every test is; any: when at least one is")


class Config(StageConfig):
    """The HTML report (reports/index.html): tables, figures, provenance, hypotheses."""

    title: str = Field("Haptic shared control experiment", description="title of reports/index.html")
    template: str | None = Field(None, description="jinja2 template of the report, relative to the project folder (copy pipeline/report/templates/report.html.j2 and edit it); null = the package's generic template")
    embed_figures: bool = Field(True, description="embed figures (downscaled for screen) so that index.html is one self-contained file; the full resolution is linked")
    figure_max_width_px: int = Field(1000, ge=200, description="embedded figures wider than this are downscaled to it [px]")
    max_table_rows: int = Field(200, gt=0, description="rows of a table shown in the report (the CSV keeps all)")
    hypotheses: list[HypothesisConfig] = Field(default_factory=list, description="the study's hypotheses as declared tests (docs/report.md); empty = no hypotheses section")
