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

* ``condition_mean``: the mean over participants per HCR x FF;
* ``ff_change``: 100 (H - L) / L [%], H and L the measure at the highest and lowest FF level,
  each the mean over HCRs of the mean over participants, per group and over all groups;
* ``anova_F`` / ``anova_p``: F and the applied p (GG/HF-corrected where the ANOVA says so)
  of each main effect of the objective mixed ANOVA
  (:func:`pipeline.objective.anova.objective_anovas`).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

COLUMNS = ["quantity", "subset", "value"]
CLASSES = range(0, 8)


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


def _ff_levels(conditions: pd.DataFrame) -> tuple[float, float] | None:
    levels = sorted(pd.to_numeric(conditions["ff"]).dropna().unique())
    return (levels[0], levels[-1]) if len(levels) >= 2 else None


def ff_change(conditions: pd.DataFrame, measure: str) -> pd.DataFrame:
    """100 (H - L) / L per direction x phase x group (and ``group=all``) [%].

    L, H: the measure at the lowest / highest FF level, each the mean over HCRs of the mean
    over participants. Example: one group, HCRs a, b; at FF 0.5 participants' values 2, 4 (a)
    and 6 (b), at FF 0.9 values 3 (a) and 3 (b): L = (3 + 6) / 2 = 4.5, H = 3, change
    = 100 (3 - 4.5) / 4.5 = -33.3 %.
    """
    levels = _ff_levels(conditions)
    if levels is None:
        return pd.DataFrame(columns=COLUMNS)
    low, high = levels
    data = conditions.assign(ff=pd.to_numeric(conditions["ff"]))
    rows = []
    for (direction, phase), part in data.groupby(["direction", "phase"], sort=True):
        for group in [*sorted(part["group"].astype(str).unique()), "all"]:
            rows_g = part if group == "all" else part[part["group"].astype(str) == group]
            per_hcr = rows_g.groupby(["ff", "hcr"])[measure].mean()
            lo = per_hcr.xs(low, level="ff").mean() if low in per_hcr.index.get_level_values("ff") else np.nan
            hi = per_hcr.xs(high, level="ff").mean() if high in per_hcr.index.get_level_values("ff") else np.nan
            value = 100.0 * (hi - lo) / lo if lo != 0 else np.nan
            rows.append(("ff_change", subset_text(measure=measure, direction=direction, phase=phase, group=group), value))
    return pd.DataFrame(rows, columns=COLUMNS)


def condition_quantities(conditions: pd.DataFrame, measures: list[str], stats_cfg, design=None,
                         source: str = "condition_metrics.csv") -> pd.DataFrame:
    """Means per HCR x FF, FF change and the ANOVA main effects of each measure, per direction x phase."""
    from pipeline.objective.anova import applied_p, objective_anovas

    rows = []
    for measure in measures:
        means = conditions.groupby(["direction", "phase", "hcr", "ff"], sort=True)[measure].mean()
        for (direction, phase, hcr, ff), value in means.items():
            rows.append(("condition_mean", subset_text(measure=measure, direction=direction, phase=phase, hcr=hcr,
                                                        ff=float(ff)), float(value)))
    frames = [pd.DataFrame(rows, columns=COLUMNS)] + [ff_change(conditions, m) for m in measures]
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
