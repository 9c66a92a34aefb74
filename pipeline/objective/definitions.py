"""Comparison of the conflict definitions on the same data.

The metrics stage computes the conflict columns under every definition of
``pipeline.metrics.conflict.DEFINITIONS`` in one pass (``curve_conflict_definitions.parquet``).
Here each definition's curves are aggregated exactly like the main analysis (per participant x
condition x direction x phase, ``metrics.aggregate``), averaged over participants, directions
and phases, and the conditions (the cells of the design's within factors; eight in the demo)
ranked by conflict time: which condition does each definition call the most conflicting, and
does it order the conditions like the thesis definition?
"""

from __future__ import annotations

import pandas as pd
from scipy import stats

from pipeline.errors import PipelineError

VALUES = ["conflict_time_pct", "conflict_torque_nm", "rank", "worst", "worst_condition", "spearman_rho_vs_thesis",
          "n_participants"]


def columns(factors: list[str]) -> list[str]:
    """The table's columns: ``conflict_definition``, the within factors (``hcr, ff`` in the demo), then :data:`VALUES`."""
    return ["conflict_definition", *factors, *VALUES]


def compare_definitions(conflicts: pd.DataFrame, how: str = "median", reference: str = "thesis",
                        factors: list[str] | None = None) -> pd.DataFrame:
    """Conditions ranked by conflict time under each definition.

    Parameters
    ----------
    conflicts : DataFrame
        Long conflict table of ``hsc metrics`` (run metadata, curve, direction, phase,
        ``conflict_definition``, conflict columns).
    how : {'median', 'mean'}
        Aggregation over a participant's curves of a cell (as ``metrics.aggregate``).
    reference : str
        Definition the others' rankings are correlated with.
    factors : list of str, optional
        The within factors (``design.factors``, in the order written); None = the table's
        factor columns (:func:`pipeline.schema.table_factors`).

    Returns
    -------
    DataFrame, one row per definition x condition (columns :func:`columns`): mean over
    participants, directions and phases of the aggregated ``conflict_time_pct`` and
    ``conflict_torque_nm``; ``rank`` (1 = most conflict time; ties share the lower rank);
    ``worst`` (rank 1); ``worst_condition`` (the levels of rank 1 joined by ``-`` in factor
    order, e.g. ``R4L4-0.92``; ties joined by `` / ``); ``spearman_rho_vs_thesis``: Spearman correlation of the
    definition's condition means with those of ``reference`` (NaN when either is constant).
    """
    from pipeline.experiment import level_text
    from pipeline.metrics.aggregate import measured_haptic_curves
    from pipeline.schema import table_factors

    factors = table_factors(conflicts) if factors is None else list(factors)
    data = measured_haptic_curves(conflicts, factors)
    if data.empty:
        raise PipelineError("no measured day-2 haptic curves in the conflict table", hint="re-run `hsc metrics`")
    keys = ["conflict_definition", "participant", *factors, "direction", "phase"]
    cells = data.groupby(keys, dropna=False)[["conflict_time_pct", "conflict_torque_nm"]].agg(how)
    per_condition = cells.groupby(["conflict_definition", *factors]).mean()
    per_condition["n_participants"] = cells.reset_index().groupby(["conflict_definition", *factors])["participant"].nunique()
    table = per_condition.reset_index()
    table["rank"] = table.groupby("conflict_definition")["conflict_time_pct"].rank(ascending=False, method="min").astype(int)
    table["worst"] = table["rank"] == 1
    label = table[factors].apply(lambda row: "-".join(level_text(v) for v in row), axis=1)
    worst = label.where(table["worst"]).groupby(table["conflict_definition"]).agg(lambda s: " / ".join(s.dropna()))
    table["worst_condition"] = table["conflict_definition"].map(worst)
    wide = table.pivot(index=factors, columns="conflict_definition", values="conflict_time_pct")
    rho = {}
    for name in wide.columns:
        if reference in wide and wide[name].nunique() > 1 and wide[reference].nunique() > 1:
            rho[name] = float(stats.spearmanr(wide[name], wide[reference]).statistic)
        else:
            rho[name] = float("nan")
    table["spearman_rho_vs_thesis"] = table["conflict_definition"].map(rho)
    return table.sort_values(["conflict_definition", "rank", *factors], ignore_index=True)[columns(factors)]
