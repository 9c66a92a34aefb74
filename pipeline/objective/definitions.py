"""Comparison of the conflict definitions on the same data.

The metrics stage computes the conflict columns under every definition of
``pipeline.metrics.conflict.DEFINITIONS`` in one pass (``curve_conflict_definitions.parquet``).
Here each definition's curves are aggregated exactly like the main analysis (per participant x
condition x direction x phase, ``metrics.aggregate``), averaged over participants, directions
and phases, and the eight conditions ranked by conflict time: which condition does each
definition call the most conflicting, and does it order the conditions like the thesis
definition?
"""

from __future__ import annotations

import pandas as pd
from scipy import stats

from pipeline.errors import PipelineError

KEYS = ["conflict_definition", "participant", "hcr", "ff", "direction", "phase"]
COLUMNS = ["conflict_definition", "hcr", "ff", "conflict_time_pct", "conflict_torque_nm", "rank", "worst",
           "worst_condition", "spearman_rho_vs_thesis", "n_participants"]


def compare_definitions(conflicts: pd.DataFrame, how: str = "median", reference: str = "thesis") -> pd.DataFrame:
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

    Returns
    -------
    DataFrame, one row per definition x condition: mean over participants, directions and
    phases of the aggregated ``conflict_time_pct`` and ``conflict_torque_nm``; ``rank`` (1 = most
    conflict time; ties share the lower rank); ``worst`` (rank 1); ``worst_condition``
    (``HCR-FF`` of rank 1); ``spearman_rho_vs_thesis``: Spearman correlation of the
    definition's condition means with those of ``reference`` (NaN when either is constant).
    """
    from pipeline.metrics.aggregate import measured_haptic_curves

    data = measured_haptic_curves(conflicts)
    if data.empty:
        raise PipelineError("no measured day-2 haptic curves in the conflict table", hint="re-run `hsc metrics`")
    cells = data.groupby(KEYS, dropna=False)[["conflict_time_pct", "conflict_torque_nm"]].agg(how)
    per_condition = cells.groupby(["conflict_definition", "hcr", "ff"]).mean()
    per_condition["n_participants"] = cells.reset_index().groupby(["conflict_definition", "hcr", "ff"])["participant"].nunique()
    table = per_condition.reset_index()
    table["rank"] = table.groupby("conflict_definition")["conflict_time_pct"].rank(ascending=False, method="min").astype(int)
    table["worst"] = table["rank"] == 1
    label = table["hcr"].astype(str) + "-" + table["ff"].map("{:g}".format)
    worst = label.where(table["worst"]).groupby(table["conflict_definition"]).agg(lambda s: " / ".join(s.dropna()))
    table["worst_condition"] = table["conflict_definition"].map(worst)
    wide = table.pivot(index=["hcr", "ff"], columns="conflict_definition", values="conflict_time_pct")
    rho = {}
    for name in wide.columns:
        if reference in wide and wide[name].nunique() > 1 and wide[reference].nunique() > 1:
            rho[name] = float(stats.spearmanr(wide[name], wide[reference]).statistic)
        else:
            rho[name] = float("nan")
    table["spearman_rho_vs_thesis"] = table["conflict_definition"].map(rho)
    return table.sort_values(["conflict_definition", "rank", "hcr", "ff"], ignore_index=True)[COLUMNS]
