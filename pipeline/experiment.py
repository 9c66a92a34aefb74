"""The experiment being analysed: where its data are (``experiment``) and its design (``design``).

These two params.yaml sections describe the study, not a stage: every stage that needs to know
the groups, the within factors and their levels, or which ``day`` of the manifest is the manual
and which the haptic session reads them from here, so that nothing about the thesis's design is
fixed in code. Level names are compared with :func:`same_level`: numerically where both sides
parse as numbers (``0.5`` = ``"0.50"``), else as text.
"""

from __future__ import annotations

import math
from typing import Literal

from pydantic import Field, field_validator, model_validator

from pipeline._config_base import StageConfig

Level = str | float


class ExperimentConfig(StageConfig):
    """Where the experiment's data are: the demo's synthetic logs or a lab's own manifest."""

    source: Literal["manifest", "synthetic"] = Field(
        "manifest", description="manifest = a lab's own logs listed in `manifest`; synthetic = the demo (hsc synth generates the logs and their manifest first)")
    manifest: str = Field("data/raw/runs.csv", description="manifest of runs (file, participant, day, the within factors, trial, training); participants.csv beside it. With source: synthetic, where hsc synth writes it")
    questionnaires: str | None = Field("data/raw/questionnaires.csv", description="long-format questionnaire answers (participant, group, the within factors, items); null = no subjective stage")


class SessionsConfig(StageConfig):
    """Which `day` values of the manifest are the manual and the haptic session."""

    manual: int | None = Field(1, description="the manifest's `day` of the manual-driving session (classification and reference trajectories); null = no manual session")
    haptic: int = Field(2, description="the manifest's `day` of the haptic session (the within factors' conditions)")

    @model_validator(mode="after")
    def _distinct(self):
        if self.manual is not None and self.manual == self.haptic:
            raise ValueError(f"manual and haptic are both day {self.haptic}: give the sessions different `day` values")
        return self


def _as_number(value) -> float | None:
    if isinstance(value, bool):
        return None
    if isinstance(value, (int, float)):
        return float(value)
    try:
        number = float(str(value).strip())
    except ValueError:
        return None
    return number if math.isfinite(number) else None


def same_level(a, b) -> bool:
    """Whether two level names are the same level: numerically if both are numbers, else as text."""
    na, nb = _as_number(a), _as_number(b)
    if na is not None and nb is not None:
        return math.isclose(na, nb, rel_tol=1e-9, abs_tol=1e-12)
    return str(a).strip() == str(b).strip()


#: Columns of the pipeline's tables that are not within factors: a factor of one of these names
#: would give a table two columns of one name, so :class:`DesignConfig` refuses it.
RESERVED_COLUMNS = (
    "participant", "group", "day", "trial", "training", "file", "direction", "phase", "run_id", "synthetic",
    "curve", "kind", "status", "class", "label", "manual_class", "condition", "measure", "effect", "source",
    "level", "level_a", "level_b", "contrast", "estimate", "n", "mean", "sd", "median", "by", "spec", "family",
    "value", "session", "group_label", "reading", "quantity", "subset", "hypothesis", "verdict", "reference_file",
    # per-curve and questionnaire columns beside the factors
    "n_curves", "complete", "run_key", "entry_side", "transitions", "reason", "station_start", "t_start",
    "conflict_definition", "cars", "confidence", "usefulness", "satisfaction", "iqr", "n_missing",
    *(f"q{i}" for i in range(1, 10)),
    # the metrics of the condition table (pipeline.metrics.phase_metrics.METRIC_COLUMNS)
    "driver_torque_nm", "hsc_torque_nm", "feedback_torque_nm", "feedforward_torque_nm", "conflict_time_pct",
    "conflict_torque_nm", "conflict_torque_all_nm", "srr_per_min", "tlc_min_s", "sdlp_m", "lat_acc_max_mps2",
    "lane_exceedances", "lane_exceedance_s", "steering_entropy",
)


class RolesConfig(StageConfig):
    """Which within factor plays which part in haptic shared control (null = no factor does).

    What needs a role uses it and nothing else: the reference-trajectory checks, labels and
    class-average references of the hcr stage need ``reference``; the gain-change table and the
    hypotheses' gain tests need ``gain``; the Friedman tests default to ``reference``.
    """

    reference: str | None = Field(None, description="the within factor whose levels are the reference trajectories the controller follows (e.g. hcr); null = none")
    gain: str | None = Field(None, description="the within factor whose levels are the controller's feedforward gains (e.g. ff); null = none")


class DesignConfig(StageConfig):
    """The experiment's design: between-subject groups, within factors of the haptic session, sessions."""

    groups: list[str] = Field(
        default_factory=lambda: ["R3L5", "curve_cutters"], min_length=1,
        description="between-subject groups, 1 or more (values of participants.csv `group`), in table and figure order; 1 group = within-only analyses")
    within: dict[str, list[Level]] = Field(
        default_factory=lambda: {"hcr": ["R4L4", "R3L5", "R2L1", "Personalised"], "ff": [0.5, 0.92]},
        description="within factors of the haptic session (1 to 3, any names) -> their levels, in order: the order of tables, figures and interactions (manifest and questionnaire columns of these names)")
    roles: RolesConfig = Field(default_factory=RolesConfig, description="which within factor is the reference trajectory and which the feedforward gain (null = none)")
    sessions: SessionsConfig = Field(default_factory=SessionsConfig, description="the manifest's `day` values of the sessions")
    training: list[dict[str, Level]] = Field(
        default_factory=lambda: [{"hcr": "R4L4", "ff": 0.92}],
        description="training conditions of the haptic session (run first by hsc schedule; excluded from the analyses)")

    @field_validator("groups")
    @classmethod
    def _groups_unique(cls, groups):
        if len(set(groups)) != len(groups):
            raise ValueError(f"repeated group names: {groups}")
        return groups

    @model_validator(mode="after")
    def _consistent(self):
        if not self.within:
            raise ValueError("declare at least one within factor, e.g. within: {reference: [A, B]}")
        if len(self.within) > 3:
            raise ValueError(f"{len(self.within)} within factors ({', '.join(self.within)}): the analyses support 1 to 3")
        for factor, levels in self.within.items():
            if not factor.isidentifier():
                raise ValueError(f"within factor {factor!r} is not an identifier: use letters, digits and _ (e.g. {'_'.join(factor.split()) or 'gain'!r})")
            if factor in RESERVED_COLUMNS:
                raise ValueError(f"within factor {factor!r} is the name of a column of the pipeline's tables; "
                                 f"choose another name (reserved: {', '.join(RESERVED_COLUMNS)})")
            if len(levels) < 2:
                raise ValueError(f"within factor {factor!r} needs at least 2 levels (got {levels})")
            for i, a in enumerate(levels):
                for b in levels[i + 1:]:
                    if same_level(a, b):
                        raise ValueError(f"within factor {factor!r} lists the level {a!r} twice")
        for role in ("reference", "gain"):
            factor = getattr(self.roles, role)
            if factor is not None and factor not in self.within:
                raise ValueError(f"design.roles.{role} names {factor!r}, not a within factor of design.within "
                                 f"({', '.join(self.within)}); name one of them or null")
        if self.roles.reference is not None and self.roles.reference == self.roles.gain:
            raise ValueError(f"design.roles: {self.roles.reference!r} is both the reference and the gain; give each its own factor")
        for condition in self.training:
            unknown = sorted(set(condition) - set(self.within))
            if unknown:
                raise ValueError(f"training condition {condition} names {unknown}, not within factors {list(self.within)}")
        return self

    # -- helpers for the stages ------------------------------------------------------------
    @property
    def factors(self) -> list[str]:
        return list(self.within)

    @property
    def reference_factor(self) -> str | None:
        """The within factor of the reference trajectories (``roles.reference``), or None."""
        return self.roles.reference

    @property
    def gain_factor(self) -> str | None:
        """The within factor of the feedforward gains (``roles.gain``), or None."""
        return self.roles.gain

    def is_numeric(self, factor: str) -> bool:
        """Whether every level of ``factor`` is a number (a gain 0.5 / 0.92): then it is numeric in the tables."""
        return all(_as_number(v) is not None for v in self.within[factor])

    def level(self, factor: str, value) -> Level | None:
        """The declared level of ``factor`` that ``value`` names, or None."""
        for level in self.within[factor]:
            if same_level(level, value):
                return level
        return None

    def level_names(self, factor: str) -> list[str]:
        """The levels of ``factor`` as text, in order (how they appear in tables)."""
        return [level_text(v) for v in self.within[factor]]

    def group(self, value) -> str | None:
        for g in self.groups:
            if same_level(g, value):
                return g
        return None

    def is_training(self, condition: dict) -> bool:
        return any(all(same_level(condition.get(k), v) for k, v in t.items()) for t in self.training)


def level_text(value) -> str:
    """A level as it is written in tables: 0.5 -> '0.5', 'R4L4' -> 'R4L4'."""
    if isinstance(value, float) and value.is_integer():
        return str(int(value)) if abs(value) >= 1 else str(value)
    return str(value)
