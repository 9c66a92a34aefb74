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


class DesignConfig(StageConfig):
    """The experiment's design: between-subject groups, within factors of the haptic session, sessions."""

    groups: list[str] = Field(
        default_factory=lambda: ["R3L5", "curve_cutters"], min_length=1,
        description="between-subject groups, 1 or more (values of participants.csv `group`), in table and figure order; 1 group = within-only analyses")
    within: dict[str, list[Level]] = Field(
        default_factory=lambda: {"hcr": ["R4L4", "R3L5", "R2L1", "Personalised"], "ff": [0.5, 0.92]},
        description="within factors of the haptic session -> their levels, in order (manifest and questionnaire columns of these names)")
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
            raise ValueError("declare at least one within factor, e.g. within: {hcr: [A, B]}")
        reserved = {"participant", "group", "day", "trial", "training", "file", "direction", "phase"}
        for factor, levels in self.within.items():
            if factor in reserved:
                raise ValueError(f"within factor {factor!r} is a reserved column name; choose another name")
            if len(levels) < 2:
                raise ValueError(f"within factor {factor!r} needs at least 2 levels (got {levels})")
            for i, a in enumerate(levels):
                for b in levels[i + 1:]:
                    if same_level(a, b):
                        raise ValueError(f"within factor {factor!r} lists the level {a!r} twice")
        for condition in self.training:
            unknown = sorted(set(condition) - set(self.within))
            if unknown:
                raise ValueError(f"training condition {condition} names {unknown}, not within factors {list(self.within)}")
        return self

    # -- helpers for the stages ------------------------------------------------------------
    @property
    def factors(self) -> list[str]:
        return list(self.within)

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
