"""The headline quantities of the analysis, from the stages' own tables (docs/sensitivity.md).

Each function returns a long table ``quantity, subset, value`` (``subset``: ``key=value``
pairs joined by ``", "``), so that the quantities of two readings can be compared row by row.

Class quantities (day-1 drivers, ``driver_classes`` / ``driver_labels`` of the classify stage):

* ``label_share`` / ``label_count``: share (0..1) and count of the labelled drivers whose
  label ``R<right>L<left>`` is each of ``labels`` (H.I: the R3L5 share, the R4L4 count);
* ``class_share``: per direction, the share of drivers whose dominant class is 0..7;
* ``consistency``: mean over drivers with a classified curve of the share of their curves in
  their dominant class, per direction and over both (``direction=all``).

Condition quantities (``condition_metrics`` of the metrics stage), per measure and per
direction x phase:

* ``condition_mean``: the mean over participants per within cell (``design.within``, e.g.
  HCR x FF; subset keys named by the factors);
* ``gain_change`` (``ff_change`` before issue 23): 100 (H - L) / L [%], L the measure at the
  first declared level of the gain factor (``design.roles.gain``) and H at each other level,
  each the mean over the other within factors' cells of the mean over participants, per group
  and over all groups; with more than two gain levels the subset names the level H
  (``gain_change_of`` below); without the gain role there are no such rows;
* ``anova_F`` / ``anova_p``: F and the applied p (GG/HF-corrected where the ANOVA says so)
  of each main effect of the objective mixed ANOVA
  (:func:`pipeline.objective.anova.objective_anovas`).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd

COLUMNS = ["quantity", "subset", "value"]
CLASSES = range(0, 8)
#: The quantity of the change between gain levels (named ``ff_change`` before issue 23).
GAIN_CHANGE = "gain_change"
#: Why there are no gain-change rows (printed once by the stage).
NO_GAIN_ROLE = "no gain-change quantities: design.roles.gain is null"


def _design(design: Any):
    if design is None:
        from pipeline.experiment import DesignConfig

        return DesignConfig()
    return design


def _subset_value(value):
    """A level in a subset text: numbers as floats (``ff=0.5``, formatted %g), names as written."""
    if isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool):
        return float(value)
    return value


def subset_text(**parts) -> str:
    """``subset_text(direction="left", ff=0.5)`` -> ``"direction=left, ff=0.5"`` (floats as %g)."""
    return ", ".join(f"{k}={v:g}" if isinstance(v, (float, np.floating)) else f"{k}={v}" for k, v in parts.items())


def class_quantities(classes: pd.DataFrame, labels: pd.DataFrame, label_list: list[str]) -> pd.DataFrame:
    """Label shares and counts, class shares and consistency of the day-1 drivers.

    Examples
    --------
    >>> classes = pd.DataFrame(dict(participant=["1", "1", "2", "2"], direction=["right", "left"] * 2,
    ...     dominant_class=[3, 5, 3, 4], consistency=[1.0, 0.5, 0.75, 1.0], n_curves=[4] * 4))
    >>> labels = pd.DataFrame(dict(participant=["1", "2"], label=["R3L5", "R3L4"]))
    >>> q = class_quantities(classes, labels, ["R3L5"]).set_index(["quantity", "subset"])["value"]
    >>> float(q["label_share", "label=R3L5"]), float(q["consistency", "direction=all"])
    (0.5, 0.8125)
    """
    rows = []
    n = len(labels)
    for label in label_list:
        hits = int((labels["label"].astype(str) == label).sum())
        rows.append(("label_share", subset_text(label=label), hits / n if n else np.nan))
        rows.append(("label_count", subset_text(label=label), float(hits)))
    for direction in sorted(classes["direction"].unique()):
        part = classes[classes["direction"] == direction]
        for c in CLASSES:
            rows.append(("class_share", subset_text(direction=direction, **{"class": c}),
                         float((part["dominant_class"] == c).mean()) if len(part) else np.nan))
    classified = classes[classes["n_curves"] > 0]
    for direction in [*sorted(classified["direction"].unique()), "all"]:
        part = classified if direction == "all" else classified[classified["direction"] == direction]
        rows.append(("consistency", subset_text(direction=direction), float(part["consistency"].mean()) if len(part) else np.nan))
    return pd.DataFrame(rows, columns=COLUMNS)


def gain_change(conditions: pd.DataFrame, measure: str, design: Any = None) -> pd.DataFrame:
    """100 (H - L) / L per direction x phase x group (and ``group=all``) [%], quantity ``gain_change``.

    The gain factor is ``design.roles.gain`` (None: no rows). L: the measure at its first
    declared level, H: at each other level (one set of rows per level; with more than two
    levels the subset names it, e.g. ``gain=0.8``, after the phase); each the mean over the
    other within factors' cells of the mean over the group's participants (with the gain as the
    only factor: the mean over participants). Example: one group, HCRs a, b; at FF 0.5
    participants' values 2, 4 (a) and 6 (b), at FF 0.9 values 3 (a) and 3 (b): L = (3 + 6) / 2
    = 4.5, H = 3, change = 100 (3 - 4.5) / 4.5 = -33.3 %.
    """
    from pipeline.experiment import same_level

    design = _design(design)
    gain = design.gain_factor
    if gain is None or gain not in conditions:
        return pd.DataFrame(columns=COLUMNS)
    others = [f for f in design.factors if f != gain and f in conditions]
    first, *rest = design.within[gain]

    def mean_at(rows: pd.DataFrame, level) -> float:
        at = rows[[same_level(v, level) for v in rows[gain]]]
        if at.empty:
            return np.nan
        # the mean over the other factors' cells, each the mean over participants
        return at.groupby(others)[measure].mean().mean() if others else at[measure].mean()

    rows = []
    for (direction, phase), part in conditions.groupby(["direction", "phase"], sort=True):
        for level in rest:
            named = {gain: _subset_value(level)} if len(rest) > 1 else {}
            for group in [*sorted(part["group"].astype(str).unique()), "all"]:
                rows_g = part if group == "all" else part[part["group"].astype(str) == group]
                lo, hi = mean_at(rows_g, first), mean_at(rows_g, level)
                value = 100.0 * (hi - lo) / lo if lo != 0 else np.nan
                rows.append((GAIN_CHANGE, subset_text(measure=measure, direction=direction, phase=phase, **named,
                                                      group=group), value))
    return pd.DataFrame(rows, columns=COLUMNS)


def ff_change(conditions: pd.DataFrame, measure: str, design: Any = None) -> pd.DataFrame:
    """:func:`gain_change` (its former name; kept for one release)."""
    return gain_change(conditions, measure, design)


def condition_quantities(conditions: pd.DataFrame, measures: list[str], stats_cfg, design=None,
                         source: str = "condition_metrics.csv") -> pd.DataFrame:
    """Means per within cell, gain change and the ANOVA main effects of each measure, per direction x phase.

    ``design`` (params.design): the within factors (subset keys, in the order written) and the
    gain role; None = the default design.
    """
    from pipeline.objective.anova import applied_p, objective_anovas

    factors = [f for f in _design(design).factors if f in conditions]
    rows = []
    for measure in measures:
        means = conditions.groupby(["direction", "phase", *factors], sort=True)[measure].mean()
        for (direction, phase, *levels), value in means.items():
            cell = {f: _subset_value(v) for f, v in zip(factors, levels)}
            rows.append(("condition_mean", subset_text(measure=measure, direction=direction, phase=phase, **cell),
                         float(value)))
    frames = [pd.DataFrame(rows, columns=COLUMNS)] + [gain_change(conditions, m, design) for m in measures]
    anova, _ = objective_anovas(conditions, list(measures), stats_cfg.correction, stats_cfg.alpha, source, design=design)
    main = anova[~anova["effect"].astype(str).str.contains(":")].assign(p_applied=applied_p(anova))
    for quantity, column in (("anova_F", "F"), ("anova_p", "p_applied")):
        frames.append(pd.DataFrame({
            "quantity": quantity,
            "subset": [subset_text(measure=r.measure, direction=r.direction, phase=r.phase, effect=r.effect)
                       for r in main.itertuples()],
            "value": main[column].astype(float).to_numpy(),
        }))
    return pd.concat(frames, ignore_index=True)[COLUMNS]


def compare(default: pd.DataFrame, reading: pd.DataFrame, name: str) -> pd.DataFrame:
    """Rows of ``reading`` beside the default's: change = value - default_value, change_pct =
    100 change / |default_value| (0 when both are 0; NaN when only the default is 0).

    A quantity present in only one of the two (a class share of a class no driver had) is
    compared with 0 for shares and counts, NaN otherwise.
    """
    merged = reading.merge(default.rename(columns={"value": "default_value"}), on=["quantity", "subset"], how="outer")
    zero_when_absent = merged["quantity"].isin(["label_share", "label_count", "class_share"])
    for col in ("value", "default_value"):
        merged[col] = merged[col].where(merged[col].notna() | ~zero_when_absent, 0.0)
    merged.insert(2, "reading", name)
    merged["change"] = merged["value"] - merged["default_value"]
    with np.errstate(divide="ignore", invalid="ignore"):
        pct = 100.0 * merged["change"] / merged["default_value"].abs()
    merged["change_pct"] = pct.where(~((merged["change"] == 0) & (merged["default_value"] == 0)), 0.0)
    merged.loc[(merged["default_value"] == 0) & (merged["change"] != 0), "change_pct"] = np.nan
    return merged[["quantity", "subset", "reading", "value", "default_value", "change", "change_pct"]]
