"""Stage: sensitivity."""

from __future__ import annotations

from pydantic import Field, field_validator

from pipeline._config_base import StageConfig

#: The alternative analysis readings of the thesis (METHOD.md, the options marked "choice"; issue 16).
DEFAULT_READINGS = (
    "metrics.conflict_max_window=run",
    "metrics.conflict_torque=time_weighted",
    "classify.band_entry=literal_table",
    "classify.many_transitions=unclassified",
    "segment.curve_start=arc_start",
    "segment.curve_window=to_curve_end",
    "classify.dominant_tie=unresolved",
    "metrics.day2_runs=first",
    "metrics.day2_runs=last",
    "metrics.srr_window=window",
)
#: Sections a reading may change: those of the analysis (not hcr: it shapes references, not the analysis).
READING_SECTIONS = ("classify", "segment", "metrics")
#: Keys that do not change what is computed.
NOT_ANALYSIS_KEYS = ("workers",)


def parse_reading(text: str) -> tuple[str, str, object]:
    """``"section.key=value"`` -> (section, key, value validated by the section's model).

    Example: ``parse_reading("metrics.day2_runs=first")`` gives ``("metrics", "day2_runs", "first")``;
    ``parse_reading("segment.curve_s=8")`` gives ``("segment", "curve_s", 8.0)``.
    """
    import yaml
    from pydantic import ValidationError

    # the reading sections' own models, not pipeline.config.section_models: that module loads
    # this one (every section's model), so importing it back would close a circle
    from pipeline.classify.config import Config as ClassifyConfig
    from pipeline.metrics.config import Config as MetricsConfig
    from pipeline.segment.config import Config as SegmentConfig

    head, sep, raw = str(text).partition("=")
    section, dot, key = head.strip().partition(".")
    if not sep or not dot or not key or not raw.strip():
        raise ValueError(f"reading {text!r} is not 'section.key=value' (e.g. metrics.day2_runs=first)")
    if section not in READING_SECTIONS:
        raise ValueError(f"reading {text!r}: section {section!r} is not an analysis section ({', '.join(READING_SECTIONS)})")
    model = {"classify": ClassifyConfig, "segment": SegmentConfig, "metrics": MetricsConfig}[section]
    if key not in model.model_fields or key in NOT_ANALYSIS_KEYS:
        raise ValueError(f"reading {text!r}: {section}.{key} is not an analysis option of {section}")
    try:
        value = yaml.safe_load(raw.strip())
    except yaml.YAMLError:
        value = raw.strip()
    try:
        validated = model.model_validate({key: value})
    except ValidationError as err:
        raise ValueError(f"reading {text!r}: {err.errors()[0]['msg']}") from None
    return section, key, getattr(validated, key)


class Config(StageConfig):
    """Sensitivity of the headline quantities to the analysis choices, one alternative reading at a time (docs/sensitivity.md)."""

    enabled: bool = Field(False, description="run the sensitivity stage (hsc sensitivity): recompute the headline quantities under each reading (the demo: true; a new project: false)")
    readings: list[str] = Field(default_factory=lambda: list(DEFAULT_READINGS), description="alternative readings tried one at a time, each 'section.key=value' of the classify, segment or metrics section (default: every alternative analysis reading of METHOD.md's choices)")
    labels: list[str] = Field(default_factory=lambda: ["R3L5", "R4L4", "R2L1"], description="day-1 driver labels whose share and count are headline quantities (H.I: the R3L5 share, the count of R4L4 drivers)")
    measures: list[str] = Field(default_factory=lambda: ["conflict_time_pct", "conflict_torque_nm", "srr_per_min"], description="condition_metrics.csv columns whose mean per within cell (design.within), gain change (design.roles.gain) and ANOVA main effects are headline quantities")
    workers: int = Field(0, ge=0, description="parallel worker processes over runs; 0 = number of cores, 1 = no parallelism")

    @field_validator("readings")
    @classmethod
    def _readings_parse(cls, readings: list[str]) -> list[str]:
        for text in readings:
            parse_reading(text)
        if len(set(readings)) != len(readings):
            raise ValueError("a reading is listed twice")
        return readings
