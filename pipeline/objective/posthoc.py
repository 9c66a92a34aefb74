"""Follow-ups of the objective ANOVAs: pairwise contrasts, marginal means, descriptives, gain change.

Per measure x direction x phase (as :func:`pipeline.objective.anova.objective_anovas`):

* :func:`objective_posthoc`: the pairwise comparisons of ``objective.pairwise`` (SPECs ``A`` or
  ``A|B``, :func:`pipeline.stats.posthoc.posthoc`, emmeans on the afex multivariate model) with
  an APA column, and the estimated marginal means.
* :func:`objective_descriptives`: n, mean, SD, median, IQR per group x within cell.
* :func:`gain_change`: the change of a measure from the first declared level of the gain
  factor (``design.roles.gain``) to each other level, in percent of the first, per group and
  for all groups together (:func:`ff_change`: the same table under its former column names).

The within factors are those of ``design.within`` (1 to 3, any names, in the order written).

With one group in ``design.groups`` there is no between factor: SPECs naming ``group`` are
left out (:func:`effective_specs`) and no table has group effects.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd

from pipeline.errors import PipelineError
from pipeline.objective.anova import ANALYSIS_KEYS, BETWEEN, DIRECTIONS, PHASES, SUBJECT, ordered_levels, within_factors
from pipeline.objective.specs import _design, default_specs, effective_specs, figure_specs, pairwise_specs  # noqa: F401 (re-exported)

DESCRIPTIVE_COLUMNS = ["n", "mean", "sd", "median", "q1", "q3", "iqr"]
#: Columns of objective_gain_change.csv: the change from gain level ``gain_from`` (the first declared)
#: to ``gain_to``; one row per group (and ``all``) and other gain level.
GAIN_CHANGE_COLUMNS = ["measure", "direction", "phase", "group", "gain_from", "gain_to", "mean_from", "mean_to", "change_pct"]
#: The same table's columns as objective_ff_change.csv had them (the legacy copy; one release).
LEGACY_COLUMNS = {"gain_from": "ff_low", "gain_to": "ff_high", "mean_from": "mean_low", "mean_to": "mean_high"}
FF_CHANGE_COLUMNS = [LEGACY_COLUMNS.get(c, c) for c in GAIN_CHANGE_COLUMNS]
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
    factors = within_factors(design)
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
                check_balanced(subset, measure, factors=factors)
                subset = ordered_levels(subset, design, factors)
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
            p, m = posthoc(subset, label["measure"], SUBJECT, within_factors(design), between, specs, padjust)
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
    """Per measure x direction x phase x group x within cell: n, mean, SD, median, Q1, Q3, IQR.

    SD with n - 1; quartiles by linear interpolation (R type 7, numpy's default); groups in
    ``design.groups`` order, cells in ``design.within`` order (the first factor slowest).
    Columns ``measure, direction, phase, group``, the within factors (``hcr, ff`` in the demo),
    ``n, mean, sd, median, q1, q3, iqr``.
    """
    import itertools

    design = _design(design)
    factors = within_factors(design)
    rows = []
    for label, subset, _ in _given(analyses, conditions, measures, design):
        groups = [g for g in design.groups if g in set(subset[BETWEEN].astype(str))]
        for group in groups:
            in_group = subset[subset[BETWEEN].astype(str) == group]
            for cell_levels in itertools.product(*(subset[f].cat.categories for f in factors)):
                sel = np.ones(len(in_group), bool)
                for f, level in zip(factors, cell_levels):
                    sel &= (in_group[f] == level).to_numpy()
                cell = in_group[sel]
                rows.append({**label, "group": group, **dict(zip(factors, cell_levels)),
                             **_describe(cell[label["measure"]].to_numpy(float))})
    return pd.DataFrame(rows, columns=[*ANALYSIS_KEYS, BETWEEN, *factors, *DESCRIPTIVE_COLUMNS])


#: Why the gain-change table is not made when the design has no gain role (stderr and the report).
NO_GAIN_ROLE = "no gain-change table: design.roles.gain is null"


def gain_change(conditions: pd.DataFrame, measures: list[str], design: Any = None, analyses: list | None = None) -> pd.DataFrame:
    """Change of each measure from the first declared gain level to each other one, in percent.

    The gain factor is ``design.roles.gain`` (the demo: ``ff``, levels 0.5 and 0.92). For group
    g and gain level L: mean_L = the mean over the cells of the other within factors (all their
    level combinations; the demo: the H HCR levels) of the group's cell means at L, i.e.
    (1/H) sum_h mean_{i in g}(y_i(h, L)). With L0 the first level of
    ``design.within[gain]``: change_pct = 100 (mean_L - mean_L0) / mean_L0 (NaN where mean_L0 is
    0), one row per other level L (``gain_from`` = L0, ``gain_to`` = L): with two levels one row,
    with more each level against the first. Row ``all``: the equal-weight mean of the group
    means (each group counts once whatever its size, as the marginal means); with one group only
    ``all``. Columns :data:`GAIN_CHANGE_COLUMNS`.

    Example: one group with cell means 10 (ff 0.5) and 4 (ff 0.92) at one HCR and 6 / 3 at the
    other: mean_from = 8, mean_to = 3.5, change_pct = -56.25.

    Raises
    ------
    PipelineError
        When the design has no gain role (:data:`NO_GAIN_ROLE`; the stage does not call it then).
    """
    from pipeline.experiment import same_level

    design = _design(design)
    gain = design.gain_factor
    if gain is None:
        raise PipelineError(NO_GAIN_ROLE, column="design.roles.gain",
                            hint="name the within factor of the feedforward gains in design.roles.gain")
    others = [f for f in within_factors(design) if f != gain]
    first, *rest = design.within[gain]
    rows = []
    for label, subset, _ in _given(analyses, conditions, measures, design):
        measure = label["measure"]

        def group_means(level):
            at = subset[[same_level(v, level) for v in subset[gain]]]
            cells = at.groupby([BETWEEN, *others], observed=True)[measure].mean()
            # per group: the mean over the other factors' cells (the cell means themselves without them)
            return cells.groupby(level=0).mean() if others else cells

        low = group_means(first)
        groups = [g for g in design.groups if g in low.index]
        for level in rest:
            high = group_means(level)
            per_group = [(g, float(low[g]), float(high[g])) for g in groups]
            everyone = (ALL_GROUPS, float(np.mean([m for _, m, _ in per_group])), float(np.mean([m for _, _, m in per_group])))
            for group, m_low, m_high in ([*per_group, everyone] if len(groups) > 1 else [everyone]):
                change = 100.0 * (m_high - m_low) / m_low if m_low != 0 else np.nan
                rows.append({**label, "group": group, "gain_from": first, "gain_to": level, "mean_from": m_low,
                             "mean_to": m_high, "change_pct": change})
    return pd.DataFrame(rows, columns=GAIN_CHANGE_COLUMNS)


def ff_change(conditions: pd.DataFrame, measures: list[str], design: Any = None, analyses: list | None = None) -> pd.DataFrame:
    """:func:`gain_change` under the former column names (``ff_low, ff_high, mean_low, mean_high``).

    Kept for one release, as the stage's legacy copy ``objective_ff_change.csv``; use
    :func:`gain_change`.
    """
    return gain_change(conditions, measures, design, analyses).rename(columns=LEGACY_COLUMNS)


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
