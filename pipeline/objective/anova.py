"""The objective-measure ANOVAs of the haptic session (METHOD.md section 8).

For every measure (``objective.measures``), direction (left/right) and phase
(prepositioning/curve): a mixed ANOVA of the per-participant condition values with the within
factors of ``design.within`` (1 to 3, in the order written; the demo: HCR (4 levels) x FF (2
levels)) and the between factor driver group (none with one group) -- 16 analyses with the
default four measures. The statistics are those of :func:`pipeline.stats.anova.mixed_anova`
(Type III, as R ``afex::aov_ez``); the normality of every cell is tested beside them
(:func:`pipeline.stats.normality.cell_normality`).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd

from pipeline.errors import PipelineError
from pipeline.objective.specs import BETWEEN, _design

DIRECTIONS = ("left", "right")
PHASES = ("prepositioning", "curve")
SUBJECT = "participant"
ANALYSIS_KEYS = ["measure", "direction", "phase"]


def within_factors(design: Any = None) -> list[str]:
    """The within factors of the analyses: ``design.factors`` in the order written (None: the default design's).

    >>> from pipeline.experiment import DesignConfig
    >>> within_factors(DesignConfig(within={"reference": ["a", "b"], "gain": [0.2, 0.8]}, training=[]))
    ['reference', 'gain']
    """
    return list(_design(design).factors)


def factor_label(factor: str) -> str:
    """A factor's label in the thesis-layout table: ``group`` -> ``Group``; a name of at most three
    letters is an abbreviation and written in capitals (``hcr`` -> ``HCR``, ``ff`` -> ``FF``); a
    longer one as written, ``_`` as a space (``visibility`` -> ``visibility``)."""
    if factor == BETWEEN:
        return "Group"
    return factor.upper() if len(factor) <= 3 else factor.replace("_", " ")


def _condition_text(factors: list[str], values) -> str:
    """``HCR R2L1, FF 0.92``: a condition in an error message."""
    from pipeline.experiment import level_text

    return ", ".join(f"{factor_label(f)} {level_text(v)}" for f, v in zip(factors, values))


def check_balanced(data: pd.DataFrame, measure: str, source: str = "condition_metrics.csv",
                   factors: list[str] | None = None) -> None:
    """Every participant has exactly one finite value of ``measure`` in every within cell.

    ``factors``: the within factors (``design.factors``; None = the default design's). Raises
    :class:`PipelineError` naming the first participant and condition that is missing,
    duplicated or not a number, with the direction and phase of the analysis.
    """
    factors = within_factors() if factors is None else list(factors)
    where = ""
    if {"direction", "phase"} <= set(data.columns) and len(data):
        where = f" ({data['direction'].iloc[0]} curves, {data['phase'].iloc[0]} phase)"
    for col in [SUBJECT, *factors, BETWEEN, measure]:
        if col not in data.columns:
            raise PipelineError(f"column not found{where}", file=source, column=col, hint="re-run `hsc metrics`")
    # every level found, sorted only to make the first reported cell deterministic
    levels = [sorted(data[f].dropna().unique(), key=lambda v: (isinstance(v, str), v if not isinstance(v, str) else 0, str(v)))
              for f in factors]
    counts = data.groupby([SUBJECT, *factors]).size()
    full = pd.MultiIndex.from_product([sorted(data[SUBJECT].unique(), key=str), *levels], names=[SUBJECT, *factors])
    counts = counts.reindex(full, fill_value=0)
    bad = counts[counts != 1]
    if len(bad):
        (p, *cell), n = bad.index[0], int(bad.iloc[0])
        what = "has no value" if n == 0 else f"has {n} rows"
        raise PipelineError(
            f"unbalanced design{where}: participant {p} {what} for condition {_condition_text(factors, cell)} "
            f"({len(bad)} participant-condition cell(s) affected)",
            file=source, column=measure,
            hint="the mixed ANOVA needs every participant in all conditions: drive the missing condition, "
                 "or leave the participant out of the runs",
        )
    values = pd.to_numeric(data[measure], errors="coerce")
    if not np.isfinite(values).all():
        row = data.loc[~np.isfinite(values)].iloc[0]
        raise PipelineError(
            f"{measure} is not a finite number{where} for participant {row[SUBJECT]}, condition "
            f"{_condition_text(factors, [row[f] for f in factors])}",
            file=source, column=measure, hint="check that the participant's runs of that condition have the controller torques",
        )
    groups = data.groupby(SUBJECT)[BETWEEN].nunique()
    if (groups > 1).any():
        raise PipelineError(f"participant {groups[groups > 1].index[0]} is in two groups", file=source, column=BETWEEN)


def ordered_levels(subset: pd.DataFrame, design: Any, factors: list[str]) -> pd.DataFrame:
    """``subset`` with each within factor a categorical in ``design.within`` order (tables and contrasts follow it)."""
    return subset.assign(**{f: _ordered(subset[f], design, f) for f in factors})


def objective_anovas(conditions: pd.DataFrame, measures: list[str], correction: str = "auto", alpha: float = 0.05,
                     source: str = "condition_metrics.csv", design=None) -> tuple[pd.DataFrame, pd.DataFrame]:
    """All ANOVAs (measure x direction x phase) and the normality of every cell.

    Parameters
    ----------
    conditions : DataFrame
        The condition table of ``hsc metrics``: one row per participant x within cell x
        direction x phase with ``group``, the within factors' columns and the measure columns.
    measures : list of str
        Dependent variables (``objective.measures``).
    correction, alpha : see :func:`pipeline.stats.anova.mixed_anova` (``stats`` section).
    design : params.design, optional
        The within factors (``design.factors``, in the order written: the order of the effects)
        and their level order, and whether there is a between factor (one group: within-only
        ANOVAs). Without it: the default design's factors, groups from the data.

    Returns
    -------
    anova : DataFrame
        ``measure, direction, phase`` then the columns of ``mixed_anova``, one row per effect.
    normality : DataFrame
        ``measure, direction, phase`` then the columns of ``cell_normality``.
    """
    from pipeline.stats.anova import mixed_anova
    from pipeline.stats.normality import cell_normality

    missing = [m for m in measures if m not in conditions.columns]
    if missing:
        raise PipelineError(f"measure column(s) {missing} not in the condition table", file=source,
                            hint="check objective.measures against the columns of condition_metrics.csv")
    factors = within_factors(design)
    between = BETWEEN
    if design is not None and len(design.groups) == 1:
        between = None
    elif design is None and conditions[BETWEEN].nunique() < 2:
        between = None
    anovas, normality = [], []
    for measure in measures:
        for direction in DIRECTIONS:
            for phase in PHASES:
                subset = conditions[(conditions["direction"] == direction) & (conditions["phase"] == phase)]
                if subset.empty:
                    raise PipelineError(f"no {direction} curves in the {phase} phase", file=source,
                                        hint="the condition table must have both directions and both phases")
                check_balanced(subset, measure, source, factors)
                subset = ordered_levels(subset, design, factors)
                label = dict(measure=measure, direction=direction, phase=phase)
                res = mixed_anova(subset, dv=measure, subject=SUBJECT, within=factors, between=between,
                                  correction=correction, alpha=alpha)
                anovas.append(res.assign(**label))
                norm = cell_normality(subset, dv=measure, subject=SUBJECT, within=factors, between=between)
                normality.append(norm.assign(**label))
    anova = pd.concat(anovas, ignore_index=True)
    norm = pd.concat(normality, ignore_index=True)
    return _front(anova), _front(norm)


def _ordered(col: pd.Series, design=None, factor: str | None = None) -> pd.Categorical:
    """``col`` as a categorical: the levels of ``design.within[factor]`` first, in their declared order
    (a value matched as :func:`pipeline.experiment.same_level`), then any other value found, sorted."""
    from pipeline.experiment import same_level

    levels = list(pd.unique(col))
    declared = list(_design(design).within.get(factor, [])) if factor is not None else []
    order = {}
    for v in levels:
        for i, d in enumerate(declared):
            if same_level(v, d):
                order[v] = i
    levels.sort(key=lambda v: (order.get(v, len(declared)), str(v) if isinstance(v, str) else f"{v:020.6f}"))
    return pd.Categorical(col, categories=levels)


def _front(df: pd.DataFrame) -> pd.DataFrame:
    return df[ANALYSIS_KEYS + [c for c in df.columns if c not in ANALYSIS_KEYS]]


def effect_label(effect: str) -> str:
    """afex effect name -> the thesis-layout label (:func:`factor_label` of each part), e.g. ``group:hcr`` -> ``Group x HCR``."""
    return " x ".join(factor_label(part) for part in effect.split(":"))


def _format_df(row: pd.Series) -> str:
    if row["correction"] == "gg":
        return f"{row['df1_gg']:.2f}, {row['df2_gg']:.2f} {{gg}}"
    if row["correction"] == "hf":
        return f"{row['eps_hf'] * row['df1']:.2f}, {row['eps_hf'] * row['df2']:.2f} {{hf}}"
    return f"{row['df1']:g}, {row['df2']:g}"


def applied_p(anova: pd.DataFrame) -> pd.Series:
    """The p-value to quote per row: GG- or HF-corrected where that correction applied."""
    return anova["p"].where(anova["correction"] == "none",
                            anova["p_gg"].where(anova["correction"] == "gg", anova["p_hf"]))


def thesis_table(anova: pd.DataFrame) -> pd.DataFrame:
    """The ANOVA results in the thesis's layout: per analysis and effect, df, F and stars.

    ``df`` is ``"df1, df2"``; where the GG correction applied (Mauchly p < alpha) it is the
    corrected ``"df1_gg, df2_gg {gg}"``. ``sig`` is ``**`` (p < .01), ``*`` (.01 <= p <= .05)
    or ``-`` for the applied p.
    """
    from pipeline.stats.nonparametric import significance_mark

    p = applied_p(anova)
    return pd.DataFrame({
        "measure": anova["measure"],
        "direction": anova["direction"],
        "phase": anova["phase"],
        "effect": anova["effect"].map(effect_label),
        "df": anova.apply(_format_df, axis=1),
        "F": anova["F"].round(2),
        "p": p,
        "sig": p.map(significance_mark),
    })


MEASURE_TITLE = {
    "driver_torque_nm": "Driver torque [Nm]",
    "conflict_time_pct": "Conflict time [%]",
    "conflict_torque_nm": "Conflict torque [Nm]",
    "feedback_torque_nm": "Feedback torque [Nm]",
    "hsc_torque_nm": "HSC torque [Nm]",
    "feedforward_torque_nm": "Feedforward torque [Nm]",
}


def design_text(design: Any = None) -> str:
    """The design in one phrase: ``Within factors HCR (4) and FF (2), between factor driver group``.

    Factors in the order written, each with its number of levels (:func:`factor_label`); with
    one group ``no between factor``.
    """
    design = _design(design)
    parts = [f"{factor_label(f)} ({len(design.within[f])})" for f in design.factors]
    within = parts[0] if len(parts) == 1 else ", ".join(parts[:-1]) + " and " + parts[-1]
    between = "between factor driver group" if len(design.groups) > 1 else "no between factor (one group)"
    return f"Within factor{'s' if len(parts) > 1 else ''} {within}, {between}"


def thesis_markdown(table: pd.DataFrame, synthetic: bool = False, design: Any = None) -> str:
    """Markdown of :func:`thesis_table`: one table per measure, effects as rows, one
    ``df | F | sig`` block per direction x phase; the design named as :func:`design_text`
    (``design``: params.design; None = the default design)."""
    lines = ["# Mixed ANOVAs of the objective measures", ""]
    if synthetic:
        lines += ["**SYNTHETIC DATA** -- these numbers come from generated logs, not from participants.", ""]
    lines += [f"{design_text(design)}; Type III. "
              "df `{gg}`: Greenhouse-Geisser corrected (Mauchly p < alpha). "
              "`**` p < .01, `*` .01 <= p <= .05, `-` otherwise.", ""]
    blocks = [(d, ph) for d in DIRECTIONS for ph in PHASES]
    for measure, part in table.groupby("measure", sort=False):
        lines += [f"## {MEASURE_TITLE.get(measure, measure)}", ""]
        header = "| Effect | " + " | ".join(f"{d} {ph}: df | F | sig" for d, ph in blocks) + " |"
        lines += [header, "|---|" + "---|---|---|" * len(blocks)]
        for effect in pd.unique(part["effect"]):
            cells = []
            for d, ph in blocks:
                r = part[(part["effect"] == effect) & (part["direction"] == d) & (part["phase"] == ph)]
                cells += [r["df"].iloc[0], f"{r['F'].iloc[0]:.2f}", r["sig"].iloc[0]] if len(r) else ["", "", ""]
            lines.append(f"| {effect} | " + " | ".join(cells) + " |")
        lines.append("")
    return "\n".join(lines)
