"""The headline numbers as DVC metrics and the main curves as DVC plots, written by ``hsc report``.

``reports/metrics.json`` (a DVC ``metrics:`` output, so ``dvc metrics show`` / ``dvc metrics
diff`` and ``dvc exp show`` list it) holds

* ``anova.<measure>.<direction>.<phase>.<effect>.{F, p}``: every main effect (no ``:`` in its
  name) of ``reports/tables/objective_anova.csv``; ``p`` is the p-value the report applies
  (the sphericity-corrected one where ``correction`` is ``gg`` or ``hf``,
  :func:`pipeline.report.hypotheses.applied_anova`);
* ``gain_change_pct.<measure>.<direction>.<phase>.<group | all>``: the ``change_pct`` of
  ``reports/tables/objective_gain_change.csv`` (the objective stage's table the report shows:
  the change from the first declared level of the gain factor, ``design.roles.gain``, to the
  other level in per cent of the first, over the marginal means,
  :func:`pipeline.objective.posthoc.gain_change`); with more than two gain levels one more key,
  the level compared with the first: ``...<group | all>.<level>``. Absent without the gain
  role. ``ff_change_pct``: the same numbers under their former key, kept for one release;
* ``hypotheses.<id>.{verdict, supported}``: each declared hypothesis's verdict
  (:func:`pipeline.report.hypotheses.evaluate_hypotheses`) and 1 / 0 for supported / not
  (None when not evaluated), so that ``dvc metrics diff`` shows a flipped verdict.

``reports/plots/`` (DVC ``plots:`` outputs, ``dvc plots show`` / ``dvc plots diff``) holds
``conflict_time_by_condition.csv`` (mean conflict time per group x within cell, columns named by
the design's factors, plus ``all``) and
``simulation_grid.csv`` (the simulation grid's conflict time per scenario).

Example: ``dvc exp run -S metrics.aggregate=mean`` then ``dvc metrics diff`` shows how every
F, p and gain change moves when conditions are averaged by their mean instead of their median.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # pandas is imported where used: the stage declaration (pipeline.report.step) imports this module
    import pandas as pd

METRICS_FILE = "reports/metrics.json"
PLOTS_DIR = "reports/plots"
CONDITION_PLOT = f"{PLOTS_DIR}/conflict_time_by_condition.csv"
SIMULATION_PLOT = f"{PLOTS_DIR}/simulation_grid.csv"
#: the measure of the condition plot
CURVE_MEASURES = ("conflict_time_pct",)
FF_CHANGE_MEASURES = CURVE_MEASURES  # its former name
#: metrics.json key of the gain change, and its former key (written as well for one release)
GAIN_CHANGE_KEY, LEGACY_GAIN_CHANGE_KEY = "gain_change_pct", "ff_change_pct"


def _number(v) -> float | None:
    """A JSON-able float (NaN -> None: JSON has no NaN, and DVC shows None as '-')."""
    v = float(v)
    return None if math.isnan(v) else v


def anova_main_effects(table: pd.DataFrame) -> dict:
    """``{measure: {direction: {phase: {effect: {F, p}}}}}`` of the main effects of an ANOVA table."""
    from pipeline.report.hypotheses import applied_anova

    out: dict = {}
    for row in table[~table["effect"].astype(str).str.contains(":")].to_dict("records"):
        _, _, p = applied_anova(row)
        keys = [str(row["measure"])] + [str(row[k]) for k in ("direction", "phase") if k in row and isinstance(row[k], str)]
        node = out
        for k in keys:
            node = node.setdefault(k, {})
        node[str(row["effect"])] = {"F": _number(row["F"]), "p": _number(p)}
    return out


def gain_change(table: pd.DataFrame) -> dict:
    """``{measure: {direction: {phase: {group: pct}}}}`` from the objective stage's gain-change
    table (``objective_gain_change.csv``): its ``change_pct``, None where it is not a number.

    With more than one level compared with the first (``gain_to``; three or more gain levels)
    each group holds ``{level: pct}`` (the level as written in the tables, ``0.8``).
    """
    from pipeline.experiment import level_text

    several = "gain_to" in table and table["gain_to"].nunique() > 1
    out: dict = {}
    for row in table.to_dict("records"):
        node = out.setdefault(row["measure"], {}).setdefault(row["direction"], {}).setdefault(row["phase"], {})
        if several:
            node.setdefault(str(row["group"]), {})[level_text(row["gain_to"])] = _number(row["change_pct"])
        else:
            node[str(row["group"])] = _number(row["change_pct"])
    return out


def ff_change(table: pd.DataFrame) -> dict:
    """:func:`gain_change` (its former name, kept for one release)."""
    return gain_change(table)


def condition_curve(conditions: pd.DataFrame, measure: str = "conflict_time_pct", factors: list[str] | None = None) -> pd.DataFrame:
    """Mean ``measure`` per group x within cell (and over all groups, ``group = all``), one row each.

    ``factors``: the design's within factors (``design.factors``, the columns after ``group``);
    None = the default design's. A ``condition`` column labels each row (group and levels).
    """
    import pandas as pd

    if factors is None:
        from pipeline.experiment import DesignConfig

        factors = DesignConfig().factors
    keys = [k for k in factors if k in conditions]
    parts = [conditions.groupby(keys, sort=True)[measure].mean().reset_index().assign(group="all")]
    if "group" in conditions:
        parts.append(conditions.groupby(["group", *keys], sort=True)[measure].mean().reset_index())
    table = pd.concat(parts, ignore_index=True)[["group", *keys, measure]]
    table.insert(0, "condition", table[["group", *keys]].astype(str).agg(" ".join, axis=1))
    return table


def simulation_curve(grid: pd.DataFrame) -> pd.DataFrame:
    """The simulation grid with a ``scenario`` label (driver / HCR / K_LoHS) for the plot's axis."""
    out = grid.copy()
    out.insert(0, "scenario", out["driver"].astype(str) + " / " + out["hcr"].astype(str) + " / K " + out["k_lohs"].astype(str))
    return out


def write_metrics_and_plots(root: Path, params, verdicts: list | None = None) -> list[Path]:
    """Write ``reports/metrics.json`` and ``reports/plots/*.csv`` of the project at ``root``
    (``verdicts``: the hypotheses' :func:`~pipeline.report.hypotheses.evaluate_hypotheses`, when
    the caller has them already).

    Every part whose table is missing (no ANOVA, no simulation, no gain role) is left out;
    the metrics file and the condition plot are always written (DVC expects them).
    """
    import pandas as pd

    from pipeline.io import write_csv, write_json
    from pipeline.report.hypotheses import evaluate_hypotheses

    root = Path(root)
    metrics: dict = {}
    anova = root / "reports/tables/objective_anova.csv"
    if anova.exists():
        metrics["anova"] = anova_main_effects(pd.read_csv(anova))
    change = root / "reports/tables/objective_gain_change.csv"
    # without the gain role the objective stage writes no such table: a stale one is not read
    if change.exists() and params.design.gain_factor is not None:  # one definition: the table the report shows
        metrics[GAIN_CHANGE_KEY] = gain_change(pd.read_csv(change))
        metrics[LEGACY_GAIN_CHANGE_KEY] = metrics[GAIN_CHANGE_KEY]
    conditions_path = root / "data/processed/condition_metrics.csv"
    conditions = pd.read_csv(conditions_path, dtype={"participant": str}) if conditions_path.exists() else None
    if verdicts is None:
        verdicts = evaluate_hypotheses(params.report.hypotheses, root, params.design)
    if verdicts:
        metrics["hypotheses"] = {h.id: {"verdict": h.verdict,
                                        "supported": {"supported": 1, "not supported": 0}.get(h.verdict)}
                                 for h in verdicts}
    written = [write_json(metrics, root / METRICS_FILE)]
    measure, factors = CURVE_MEASURES[0], list(params.design.factors)
    curve = (condition_curve(conditions, measure, factors) if conditions is not None and measure in conditions
             else pd.DataFrame(columns=["condition", "group", *factors, measure]))
    written.append(write_csv(curve, root / CONDITION_PLOT))
    grid = root / "reports/tables/simulation_conflicts.csv"
    if grid.exists():
        written.append(write_csv(simulation_curve(pd.read_csv(grid)), root / SIMULATION_PLOT))
    return written
