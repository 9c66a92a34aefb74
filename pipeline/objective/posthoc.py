"""Follow-ups of the objective ANOVAs: pairwise contrasts, marginal means, descriptives, FF change.

Per measure x direction x phase (as :func:`pipeline.objective.anova.objective_anovas`):

* :func:`objective_posthoc`: the pairwise comparisons of ``objective.pairwise`` (SPECs ``A`` or
  ``A|B``, :func:`pipeline.stats.posthoc.posthoc`, emmeans on the afex multivariate model) with
  an APA column, and the estimated marginal means.
* :func:`objective_descriptives`: n, mean, SD, median, IQR per group x within cell.
* :func:`ff_change`: the change of a measure from the first to the last FF level, in percent
  of the first, per group and for all groups together.

With one group in ``design.groups`` there is no between factor: SPECs naming ``group`` are
left out (:func:`effective_specs`) and no table has group effects.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd

from pipeline.errors import PipelineError
from pipeline.objective.anova import ANALYSIS_KEYS, BETWEEN, DIRECTIONS, PHASES, SUBJECT, WITHIN, _ordered
from pipeline.objective.specs import _design, default_specs, effective_specs, figure_specs, pairwise_specs  # noqa: F401 (re-exported)

DESCRIPTIVE_COLUMNS = ["n", "mean", "sd", "median", "q1", "q3", "iqr"]
FF_CHANGE_COLUMNS = ["measure", "direction", "phase", "group", "ff_low", "ff_high", "mean_low", "mean_high", "change_pct"]
ALL_GROUPS = "all"


def analysis_subsets(conditions: pd.DataFrame, measures: list[str], design: Any = None) -> list[tuple[dict, pd.DataFrame, str | None]]:
    """(label, subset with ordered levels, between factor or None) per measure x direction x phase,
    each checked for balance (:func:`pipeline.objective.anova.check_balanced`)."""
    return list(_analyses(conditions, measures, design))


def _given(analyses: list | None, conditions: pd.DataFrame, measures: list[str], design: Any):
    return analyses if analyses is not None else _analyses(conditions, measures, design)


def _analyses(conditions: pd.DataFrame, measures: list[str], design: Any):
    """(label, subset with ordered levels, between factor or None) per measure x direction x phase."""
    from pipeline.objective.anova import check_balanced

    design = _design(design)
    between = BETWEEN if len(design.groups) > 1 else None
    for measure in measures:
        if measure not in conditions.columns:
            raise PipelineError("measure column not in the condition table", column=measure,
                                hint="check objective.measures against the columns of condition_metrics.csv")
        for direction in DIRECTIONS:
            for phase in PHASES:
                subset = conditions[(conditions["direction"] == direction) & (conditions["phase"] == phase)]
                if subset.empty:
                    raise PipelineError(f"no {direction} curves in the {phase} phase", column="direction",
                                        hint="the condition table must have both directions and both phases")
                check_balanced(subset, measure)
                subset = subset.assign(hcr=_ordered(subset["hcr"], design, "hcr"), ff=_ordered(subset["ff"], design, "ff"))
                if between is not None:
                    subset = subset.assign(group=pd.Categorical(subset[BETWEEN], categories=[
                        g for g in design.groups if g in set(subset[BETWEEN].astype(str))]))
                yield dict(measure=measure, direction=direction, phase=phase), subset, between


def objective_posthoc(conditions: pd.DataFrame, measures: list[str], specs: list[str], padjust: str = "holm",
                      design: Any = None, analyses: list | None = None) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Pairwise comparisons and marginal means of every measure x direction x phase.

    Returns ``(pairwise, emmeans)``: ``measure, direction, phase`` then the columns of
    :func:`pipeline.stats.posthoc.pairwise_contrasts` (``spec, by, level_a, level_b, estimate,
    se, df, t, p, p_adj``) and ``apa`` (:func:`pipeline.stats.apa.apa_t` of t, df and p_adj,
    e.g. ``t(83) = -4.12, p < .001``); and the columns of
    :func:`pipeline.stats.posthoc.marginal_means`. Each SPEC, and each ``by`` level of it, is
    one family of ``padjust`` within one analysis (as emmeans). No SPEC (empty list): two empty
    tables with these columns. ``analyses``: :func:`analysis_subsets` of the same arguments, when
    the caller has them (the stage makes them once for its three tables).
    """
    from pipeline.stats.apa import apa_t
    from pipeline.stats.posthoc import EMMEANS_COLUMNS, PAIRWISE_COLUMNS, posthoc

    specs = effective_specs(specs, design)
    pairs, means = [], []
    if specs:
        for label, subset, between in _given(analyses, conditions, measures, design):
            p, m = posthoc(subset, label["measure"], SUBJECT, WITHIN, between, specs, padjust)
            pairs.append(p.assign(**label))
            means.append(m.assign(**label))
    pairwise = pd.concat(pairs, ignore_index=True) if pairs else pd.DataFrame(columns=ANALYSIS_KEYS + PAIRWISE_COLUMNS)
    emmeans = pd.concat(means, ignore_index=True) if means else pd.DataFrame(columns=ANALYSIS_KEYS + EMMEANS_COLUMNS)
    pairwise["apa"] = [apa_t(t, df, p) for t, df, p in zip(pairwise["t"], pairwise["df"], pairwise["p_adj"])]
    front = lambda df: df[ANALYSIS_KEYS + [c for c in df.columns if c not in ANALYSIS_KEYS]]  # noqa: E731
    return front(pairwise), front(emmeans)


def _describe(values: np.ndarray) -> dict:
    """n, mean, SD (n - 1), median, quartiles (R type 7) and IQR of the finite values."""
    v = values[np.isfinite(values)]
    if v.size == 0:
        return dict(n=0, **dict.fromkeys(DESCRIPTIVE_COLUMNS[1:], np.nan))
    q1, median, q3 = np.quantile(v, [0.25, 0.5, 0.75])
    return dict(n=int(v.size), mean=float(v.mean()), sd=float(v.std(ddof=1)) if v.size > 1 else np.nan,
                median=float(median), q1=float(q1), q3=float(q3), iqr=float(q3 - q1))


def objective_descriptives(conditions: pd.DataFrame, measures: list[str], design: Any = None,
                           analyses: list | None = None) -> pd.DataFrame:
    """Per measure x direction x phase x group x HCR x FF: n, mean, SD, median, Q1, Q3, IQR.

    SD with n - 1; quartiles by linear interpolation (R type 7, numpy's default); groups in
    ``design.groups`` order, levels in ``design.within`` order. Columns ``measure, direction,
    phase, group, hcr, ff, n, mean, sd, median, q1, q3, iqr``.
    """
    design = _design(design)
    rows = []
    for label, subset, _ in _given(analyses, conditions, measures, design):
        groups = [g for g in design.groups if g in set(subset[BETWEEN].astype(str))]
        for group in groups:
            in_group = subset[subset[BETWEEN].astype(str) == group]
            for hcr in subset["hcr"].cat.categories:
                for ff in subset["ff"].cat.categories:
                    cell = in_group[(in_group["hcr"] == hcr) & (in_group["ff"] == ff)]
                    rows.append({**label, "group": group, "hcr": hcr, "ff": ff,
                                 **_describe(cell[label["measure"]].to_numpy(float))})
    return pd.DataFrame(rows, columns=[*ANALYSIS_KEYS, BETWEEN, *WITHIN, *DESCRIPTIVE_COLUMNS])


def ff_change(conditions: pd.DataFrame, measures: list[str], design: Any = None, analyses: list | None = None) -> pd.DataFrame:
    """Change of each measure from the first to the last FF level of the design, in percent.

    For group g: mean_low = (1/H) sum_h mean_{i in g}(y_i(h, ff_low)), the mean over the H HCR
    levels of the group's cell means at the first FF level of ``design.within['ff']``;
    mean_high likewise at the last level; change_pct = 100 (mean_high - mean_low) / mean_low
    (NaN where mean_low is 0). Row ``all``: the equal-weight mean of the group means (each
    group counts once whatever its size, as the marginal means); with one group only ``all``.

    Example: one group with cell means 10 (ff 0.5) and 4 (ff 0.92) at one HCR and 6 / 3 at the
    other: mean_low = 8, mean_high = 3.5, change_pct = -56.25.
    """
    design = _design(design)
    if "ff" not in design.within:
        raise PipelineError("the design has no within factor 'ff': no feedforward change to compute",
                            column="design.within", hint="declare ff in design.within")
    low, high = design.within["ff"][0], design.within["ff"][-1]
    rows = []
    for label, subset, _ in _given(analyses, conditions, measures, design):
        measure = label["measure"]
        means = {}
        for level, key in ((low, "low"), (high, "high")):
            from pipeline.experiment import same_level

            at = subset[[same_level(v, level) for v in subset["ff"]]]
            cells = at.groupby([BETWEEN, "hcr"], observed=True)[measure].mean()
            means[key] = cells.groupby(level=0).mean()  # per group: mean over the HCR levels
        groups = [g for g in design.groups if g in means["low"].index]
        per_group = [(g, float(means["low"][g]), float(means["high"][g])) for g in groups]
        everyone = (ALL_GROUPS, float(np.mean([m for _, m, _ in per_group])), float(np.mean([m for _, _, m in per_group])))
        for group, m_low, m_high in ([*per_group, everyone] if len(groups) > 1 else [everyone]):
            change = 100.0 * (m_high - m_low) / m_low if m_low != 0 else np.nan
            rows.append({**label, "group": group, "ff_low": low, "ff_high": high, "mean_low": m_low,
                         "mean_high": m_high, "change_pct": change})
    return pd.DataFrame(rows, columns=FF_CHANGE_COLUMNS)


def figure_pairwise(pairwise: pd.DataFrame | None, specs: list[str] | None = None) -> pd.DataFrame | None:
    """The pairwise table in the form of the interaction figures' marks (spec ``measure/direction/phase/SPEC``).

    :func:`pipeline.objective.figures.interaction` finds a panel's rows by the words of
    ``spec``; only the rows of ``specs`` (default: all) are kept, so a figure is not buried
    under brackets.
    """
    if pairwise is None or pairwise.empty:
        return None
    rows = pairwise if specs is None else pairwise[pairwise["spec"].isin(specs)]
    spec = rows["measure"] + "/" + rows["direction"] + "/" + rows["phase"] + "/" + rows["spec"].astype(str)
    return rows.assign(spec=spec, by=rows["by"].fillna(""))[["spec", "by", "level_a", "level_b", "p_adj"]].reset_index(drop=True)
