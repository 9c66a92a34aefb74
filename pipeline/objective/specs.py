"""The SPECs of the objective stage's pairwise comparisons (``objective.pairwise``), checked against the design.

Kept apart from the computation (no pandas) because loading params.yaml checks them.
"""

from __future__ import annotations

from typing import Any

from pipeline.errors import PipelineError

#: The between factor of the objective ANOVAs (the participants.csv column).
BETWEEN = "group"


def _design(design: Any):
    if design is None:
        from pipeline.experiment import DesignConfig

        return DesignConfig()
    return design


def default_specs(design: Any) -> list[str]:
    """``objective.pairwise: null``: the first within factor overall, at each other within factor and at each group.

    >>> from pipeline.experiment import DesignConfig
    >>> default_specs(DesignConfig())
    ['hcr', 'hcr|ff', 'hcr|group']
    """
    first, *others = list(_design(design).within)
    return [first, *(f"{first}|{f}" for f in others), f"{first}|{BETWEEN}"]


def pairwise_specs(cfg: Any, design: Any) -> list[str]:
    """The SPECs the stage computes: ``objective.pairwise`` (or :func:`default_specs`), checked by :func:`effective_specs`."""
    return effective_specs(default_specs(design) if cfg.pairwise is None else list(cfg.pairwise), design)


def figure_specs(cfg: Any, design: Any) -> list[str]:
    """The SPECs marked in the figures: ``objective.figure_pairwise`` (null: the first within factor)."""
    specs = [list(_design(design).within)[0]] if cfg.figure_pairwise is None else list(cfg.figure_pairwise)
    return effective_specs(specs, design)


def effective_specs(specs: list[str], design: Any) -> list[str]:
    """The SPECs of ``objective.pairwise`` that apply to ``design``; an unknown factor is an error.

    Each factor of a SPEC must be a within factor of ``design.within`` or ``group``. With one
    group (no between factor) SPECs naming ``group`` are dropped: there is nothing to compare
    and no group to condition on.

    >>> from pipeline.experiment import DesignConfig
    >>> effective_specs(["hcr", "hcr|group"], DesignConfig(groups=["all_drivers"]))
    ['hcr']
    """
    design = _design(design)
    factors = [*design.within, BETWEEN]
    out = []
    for spec in specs:
        parts = [p.strip() for p in str(spec).split("|")]
        if len(parts) > 2 or not all(parts) or len(set(parts)) != len(parts):
            raise PipelineError(f"pairwise spec {spec!r} is not 'A' or 'A|B' with A != B", column="objective.pairwise",
                                file="params.yaml", hint=f"name one factor, or two separated by '|', of: {', '.join(factors)}")
        unknown = [p for p in parts if p not in factors]
        if unknown:
            raise PipelineError(f"pairwise spec {spec!r}: {', '.join(map(repr, unknown))} is not a factor of the design "
                                f"(within: {', '.join(design.within)}; between: group)", column="objective.pairwise",
                                file="params.yaml", hint="use the within factors of design.within, or group")
        if BETWEEN in parts and len(design.groups) < 2:
            continue
        out.append("|".join(parts))
    return out
