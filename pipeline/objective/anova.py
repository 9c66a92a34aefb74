"""The objective-measure ANOVAs of the haptic session (METHOD.md section 8).

For every measure (``objective.measures``), direction (left/right) and phase
(prepositioning/curve): a mixed ANOVA of the per-participant condition values with within
factors HCR (4 levels) and FF (2 levels) and the between factor driver group -- 16 analyses
with the default four measures. The statistics are those of
:func:`pipeline.stats.anova.mixed_anova` (Type III, as R ``afex::aov_ez``); the normality of
every cell is tested beside them (:func:`pipeline.stats.normality.cell_normality`).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from pipeline.errors import PipelineError
from pipeline.objective.specs import BETWEEN

DIRECTIONS = ("left", "right")
PHASES = ("prepositioning", "curve")
SUBJECT, WITHIN = "participant", ["hcr", "ff"]
ANALYSIS_KEYS = ["measure", "direction", "phase"]

EFFECT_LABEL = {"group": "Group", "hcr": "HCR", "ff": "FF"}


def check_balanced(data: pd.DataFrame, measure: str, source: str = "condition_metrics.csv") -> None:
    """Every participant has exactly one finite value of ``measure`` in every HCR x FF cell.

    Raises :class:`PipelineError` naming the first participant and condition that is missing,
    duplicated or not a number, with the direction and phase of the analysis.
    """
    where = ""
    if {"direction", "phase"} <= set(data.columns) and len(data):
        where = f" ({data['direction'].iloc[0]} curves, {data['phase'].iloc[0]} phase)"
    for col in [SUBJECT, *WITHIN, BETWEEN, measure]:
        if col not in data.columns:
            raise PipelineError(f"column not found{where}", file=source, column=col, hint="re-run `hsc metrics`")
    hcrs = sorted(data["hcr"].dropna().unique(), key=str)
    ffs = sorted(data["ff"].dropna().unique())
    counts = data.groupby([SUBJECT, "hcr", "ff"]).size()
    full = pd.MultiIndex.from_product([sorted(data[SUBJECT].unique(), key=str), hcrs, ffs], names=[SUBJECT, "hcr", "ff"])
    counts = counts.reindex(full, fill_value=0)
    bad = counts[counts != 1]
    if len(bad):
        (p, hcr, ff), n = bad.index[0], int(bad.iloc[0])
        what = "has no value" if n == 0 else f"has {n} rows"
        raise PipelineError(
            f"unbalanced design{where}: participant {p} {what} for condition HCR {hcr}, FF {ff:g} "
            f"({len(bad)} participant-condition cell(s) affected)",
            file=source, column=measure,
            hint="the mixed ANOVA needs every participant in all conditions: drive the missing condition, "
                 "or leave the participant out of the runs",
        )
    values = pd.to_numeric(data[measure], errors="coerce")
    if not np.isfinite(values).all():
        row = data.loc[~np.isfinite(values)].iloc[0]
        raise PipelineError(
            f"{measure} is not a finite number{where} for participant {row[SUBJECT]}, condition HCR {row['hcr']}, FF {row['ff']:g}",
            file=source, column=measure, hint="check that the participant's runs of that condition have the controller torques",
        )
    groups = data.groupby(SUBJECT)[BETWEEN].nunique()
    if (groups > 1).any():
        raise PipelineError(f"participant {groups[groups > 1].index[0]} is in two groups", file=source, column=BETWEEN)


def objective_anovas(conditions: pd.DataFrame, measures: list[str], correction: str = "auto", alpha: float = 0.05,
                     source: str = "condition_metrics.csv", design=None) -> tuple[pd.DataFrame, pd.DataFrame]:
    """All ANOVAs (measure x direction x phase) and the normality of every cell.

    Parameters
    ----------
    conditions : DataFrame
        The condition table of ``hsc metrics``: one row per participant x HCR x FF x direction
        x phase with ``group`` and the measure columns.
    measures : list of str
        Dependent variables (``objective.measures``).
    correction, alpha : see :func:`pipeline.stats.anova.mixed_anova` (``stats`` section).
    design : params.design, optional
        Level order of the within factors, and whether there is a between factor (one group:
        within-only ANOVAs). Without it: the levels as found, groups from the data.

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
                check_balanced(subset, measure, source)
                subset = subset.assign(hcr=_ordered(subset["hcr"], design, "hcr"), ff=_ordered(subset["ff"], design, "ff"))
                label = dict(measure=measure, direction=direction, phase=phase)
                res = mixed_anova(subset, dv=measure, subject=SUBJECT, within=WITHIN, between=between,
                                  correction=correction, alpha=alpha)
                anovas.append(res.assign(**label))
                norm = cell_normality(subset, dv=measure, subject=SUBJECT, within=WITHIN, between=between)
                normality.append(norm.assign(**label))
    anova = pd.concat(anovas, ignore_index=True)
    norm = pd.concat(normality, ignore_index=True)
    return _front(anova), _front(norm)


def _ordered(col: pd.Series, design=None, factor: str = "hcr") -> pd.Categorical:
    from pipeline.figures.style import HCR_ORDER

    levels = list(pd.unique(col))
    declared = list(design.within.get(factor, [])) if design is not None else (HCR_ORDER if factor == "hcr" else [])
    order = {}
    for v in levels:
        for i, d in enumerate(declared):
            from pipeline.experiment import same_level

            if same_level(v, d):
                order[v] = i
    levels.sort(key=lambda v: (order.get(v, len(declared)), str(v) if isinstance(v, str) else f"{v:020.6f}"))
    return pd.Categorical(col, categories=levels)


def _front(df: pd.DataFrame) -> pd.DataFrame:
    return df[ANALYSIS_KEYS + [c for c in df.columns if c not in ANALYSIS_KEYS]]


def effect_label(effect: str) -> str:
    """afex effect name -> the thesis's label, e.g. ``group:hcr`` -> ``Group x HCR``."""
    return " x ".join(EFFECT_LABEL.get(part, part) for part in effect.split(":"))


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


def thesis_markdown(table: pd.DataFrame, synthetic: bool = False) -> str:
    """Markdown of :func:`thesis_table`: one table per measure, effects as rows, one
    ``df | F | sig`` block per direction x phase."""
    lines = ["# Mixed ANOVAs of the objective measures", ""]
    if synthetic:
        lines += ["**SYNTHETIC DATA** -- these numbers come from generated logs, not from participants.", ""]
    lines += ["Within factors HCR (4) and FF (2), between factor driver group; Type III. "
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
