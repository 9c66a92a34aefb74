"""Aggregation of curve metrics per participant x condition x direction x phase (METHOD.md section 7)."""

from __future__ import annotations

import pandas as pd

from pipeline.errors import PipelineError
from pipeline.metrics.curves import METRIC_COLUMNS

#: Keys of one row of the condition table.
CONDITION_KEYS = ["participant", "group", "hcr", "ff", "direction", "phase"]


def measured_haptic_curves(curves: pd.DataFrame) -> pd.DataFrame:
    """The curves the objective analysis uses: haptic session (a condition is set), not training, complete."""
    keep = curves["hcr"].notna() & ~curves["training"].astype(bool)
    if "complete" in curves:
        keep &= curves["complete"].astype(bool)
    return curves.loc[keep]


#: Columns that identify a participant's condition (the runs ``metrics.day2_runs`` chooses among).
CONDITION_RUN_KEYS = ["participant", "hcr", "ff"]
DAY2_RUNS = ("all", "first", "last")


def condition_runs(curves: pd.DataFrame, which: str = "all", keys: list[str] | None = None) -> pd.DataFrame:
    """The rows of the runs that count per participant and condition (``metrics.day2_runs``).

    ``all``: every run (the repeated trials of a condition pooled); ``first`` / ``last``: only
    the run with the lowest / highest ``trial`` of each participant x condition (``keys``,
    default participant, hcr, ff), as the thesis analysed one run per condition.

    Examples
    --------
    >>> import pandas as pd
    >>> c = pd.DataFrame(dict(participant="1", hcr="R4L4", ff=0.5, trial=[1, 1, 2, 3], value=[1, 2, 3, 4]))
    >>> condition_runs(c, "last")["value"].tolist(), condition_runs(c, "first")["value"].tolist()
    ([4], [1, 2])
    """
    if which not in DAY2_RUNS:
        raise PipelineError(f"unknown day2_runs {which!r}", column="metrics.day2_runs", hint=f"use one of {', '.join(DAY2_RUNS)}")
    if which == "all" or curves.empty:
        return curves
    keys = keys or CONDITION_RUN_KEYS
    trial = pd.to_numeric(curves["trial"])
    chosen = trial.groupby([curves[k] for k in keys], dropna=False).transform("min" if which == "first" else "max")
    return curves.loc[trial == chosen]


def aggregate_conditions(curves: pd.DataFrame, how: str = "median", metrics: list[str] | None = None,
                         day2_runs: str = "all") -> pd.DataFrame:
    """One value per participant x condition (HCR, FF) x direction x phase.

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

    Returns
    -------
    DataFrame with ``participant, group, hcr, ff, direction, phase, n_curves``, the aggregated
    metrics, ``synthetic`` (any of the cell's runs synthetic) and ``conflict_definition``. Only day-2, non-training, complete haptic curves count
    (:func:`measured_haptic_curves`); by default all trials of a condition are pooled.

    Examples
    --------
    >>> import pandas as pd
    >>> c = pd.DataFrame(dict(participant="1", group="R3L5", hcr="R4L4", ff=0.5, day=2,
    ...     training=False, direction="left", phase="curve", driver_torque_nm=[1.0, 2.0, 9.0]))
    >>> float(aggregate_conditions(c, "median")["driver_torque_nm"].iloc[0])
    2.0
    """
    if how not in ("median", "mean"):
        raise PipelineError(f"unknown aggregate {how!r}", column="metrics.aggregate", hint="use median or mean")
    metrics = [m for m in (metrics or METRIC_COLUMNS) if m in curves.columns]
    data = condition_runs(measured_haptic_curves(curves), day2_runs)
    if data.empty:
        raise PipelineError("no measured day-2 haptic curves to aggregate",
                            hint="check that the runs have day 2, an hcr and training = false")
    data = data.assign(group=data["group"].fillna("unknown") if "group" in data else "unknown")
    grouped = data.groupby(CONDITION_KEYS, sort=True, dropna=False)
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
