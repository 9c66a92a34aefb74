"""Aggregation of curve metrics per participant x condition x direction x phase (METHOD.md section 7).

A condition is a level of each within factor of the design (``design.within``); the factor
columns of a per-run table are those :func:`pipeline.schema.run_row` lays out between ``day``
and ``trial`` (:func:`pipeline.schema.table_factors`), unless ``factors`` is given.
"""

from __future__ import annotations

import pandas as pd

from pipeline.errors import PipelineError
from pipeline.metrics.phase_metrics import METRIC_COLUMNS
from pipeline.schema import table_factors


def condition_keys(factors: list[str]) -> list[str]:
    """Keys of one row of the condition table: participant, group, the ``factors``, direction, phase."""
    return ["participant", "group", *factors, "direction", "phase"]


def measured_haptic_curves(curves: pd.DataFrame, factors: list[str] | None = None) -> pd.DataFrame:
    """The curves the objective analysis uses: haptic session (a condition is set), not training, complete."""
    factors = table_factors(curves) if factors is None else factors
    if not factors:
        raise PipelineError("the table has no within-factor columns", hint="give the design's factors (design.within)")
    keep = curves[factors].notna().any(axis=1) & ~curves["training"].astype(bool)
    if "complete" in curves:
        keep &= curves["complete"].astype(bool)
    return curves.loc[keep]


DAY2_RUNS = ("all", "first", "last")


def condition_runs(curves: pd.DataFrame, which: str = "all", keys: list[str] | None = None) -> pd.DataFrame:
    """The rows of the runs that count per participant and condition (``metrics.day2_runs``).

    ``all``: every run (the repeated trials of a condition pooled); ``first`` / ``last``: only
    the run with the lowest / highest ``trial`` of each participant x condition (``keys``,
    default participant and the table's factor columns), as the thesis analysed one run per
    condition.

    Examples
    --------
    >>> import pandas as pd
    >>> c = pd.DataFrame(dict(participant="1", hcr="R4L4", ff=0.5, trial=[1, 1, 2, 3], value=[1, 2, 3, 4]))
    >>> keys = ["participant", "hcr", "ff"]
    >>> condition_runs(c, "last", keys)["value"].tolist(), condition_runs(c, "first", keys)["value"].tolist()
    ([4], [1, 2])
    """
    if which not in DAY2_RUNS:
        raise PipelineError(f"unknown day2_runs {which!r}", column="metrics.day2_runs", hint=f"use one of {', '.join(DAY2_RUNS)}")
    if which == "all" or curves.empty:
        return curves
    keys = keys or ["participant", *table_factors(curves)]
    trial = pd.to_numeric(curves["trial"])
    chosen = trial.groupby([curves[k] for k in keys], dropna=False).transform("min" if which == "first" else "max")
    return curves.loc[trial == chosen]


def aggregate_conditions(curves: pd.DataFrame, how: str = "median", metrics: list[str] | None = None,
                         day2_runs: str = "all", factors: list[str] | None = None) -> pd.DataFrame:
    """One value per participant x condition (a level of each within factor) x direction x phase.

    Parameters
    ----------
    curves : DataFrame
        The curve table of ``hsc metrics`` (one row per run x curve x phase).
    how : {'median', 'mean'}
        Statistic over the participant's measured curves of that cell (``metrics.aggregate``).
        The median (default) is robust to a single badly driven curve.
    metrics : list of str, optional
        Metric columns to aggregate (default: all of :data:`METRIC_COLUMNS` present).
    day2_runs : {'all', 'first', 'last'}
        Runs of a participant's condition that count (``metrics.day2_runs``,
        :func:`condition_runs`).
    factors : list of str, optional
        The within-factor columns (default: :func:`pipeline.schema.table_factors` of ``curves``).

    Returns
    -------
    DataFrame with ``participant, group``, the factors, ``direction, phase, n_curves``, the aggregated
    metrics, ``synthetic`` (any of the cell's runs synthetic) and ``conflict_definition``. Only day-2, non-training, complete haptic curves count
    (:func:`measured_haptic_curves`); by default all trials of a condition are pooled.

    Examples
    --------
    >>> import pandas as pd
    >>> c = pd.DataFrame(dict(participant="1", group="R3L5", hcr="R4L4", ff=0.5, day=2,
    ...     training=False, direction="left", phase="curve", driver_torque_nm=[1.0, 2.0, 9.0]))
    >>> float(aggregate_conditions(c, "median", factors=["hcr", "ff"])["driver_torque_nm"].iloc[0])
    2.0
    """
    if how not in ("median", "mean"):
        raise PipelineError(f"unknown aggregate {how!r}", column="metrics.aggregate", hint="use median or mean")
    metrics = [m for m in (metrics or METRIC_COLUMNS) if m in curves.columns]
    factors = table_factors(curves) if factors is None else factors
    data = condition_runs(measured_haptic_curves(curves, factors), day2_runs, keys=["participant", *factors])
    if data.empty:
        raise PipelineError("no measured haptic-session curves to aggregate",
                            hint="check that the runs have the haptic session's day, a level of each within factor and training = false")
    data = data.assign(group=data["group"].fillna("unknown") if "group" in data else "unknown")
    grouped = data.groupby(condition_keys(factors), sort=True, dropna=False)
    out = grouped[metrics].agg(how)
    out.insert(0, "n_curves", grouped.size())
    if "synthetic" in data:
        out["synthetic"] = grouped["synthetic"].any()
    out = out.reset_index()
    if "conflict_definition" in data:
        defs = data["conflict_definition"].unique()
        if len(defs) > 1:
            raise PipelineError(f"curve table mixes conflict definitions {list(defs)}", column="conflict_definition",
                                hint="recompute with one --definition")
        out["conflict_definition"] = defs[0]
    return out
