"""Per-driver summaries of the curve classes: dominant class, consistency, label, reclassification.

Only classified curves (class 1..7) count; unclassified ones (class 0) are counted apart in
``n_unclassified`` so that nothing disappears silently.

A haptic-session condition is a level of each within factor of the design (``design.within``,
in the demo ``hcr`` and ``ff``): the tables here group by the design's factors, with columns
named by them, in the design's order. ``factors`` default to the factor columns of the curve
table (:func:`pipeline.schema.table_factors`: those between ``day`` and ``trial``). What needs
a role of ``design.roles`` uses it and nothing else: the target class of a reclassification
share comes from the level of the **reference** factor (a class label ``R<right>L<left>``),
and its pooled rows pool over the **gain** factor.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pandas as pd

DIRECTIONS = ("right", "left")
DRIVER_CLASS_COLUMNS = ["participant", "direction", "dominant_class", "consistency", "n_curves", "tie",
                        "tie_classes", "n_unclassified"]


class Dominant(NamedTuple):
    dominant_class: int
    consistency: float
    n_curves: int
    tie: bool
    tie_classes: str  # the tied classes joined by '|', '' without a tie


DOMINANT_TIES = ("later_run_then_lower", "unresolved")


def dominant_class(classes: np.ndarray, runs: np.ndarray | None = None, tie_rule: str = "later_run_then_lower") -> Dominant:
    """Most frequent class of a driver's curves of one direction, and its share.

    Ties (several classes with the maximum count), ``classify.dominant_tie`` (**choice**,
    METHOD.md section 4): ``later_run_then_lower`` (default) gives the class that is more
    frequent in the later run (``runs`` ordered: larger = later; when still tied, the
    next-later run, and so on), then the lower class number; ``unresolved`` gives class 0
    (the driver's label then reads e.g. ``R0L5``). Either way the tie is reported.
    Consistency = count of the most frequent class / number of curves. Class 0
    (unclassified) is ignored. Without any classified curve: class 0, consistency 0.0,
    n_curves 0.

    Examples
    --------
    >>> dominant_class(np.array([3, 3, 5, 5]), runs=np.array([1, 1, 2, 2]))
    Dominant(dominant_class=5, consistency=0.5, n_curves=4, tie=True, tie_classes='3|5')
    >>> dominant_class(np.array([3, 3, 5, 5]), runs=np.array([1, 1, 2, 2]), tie_rule="unresolved")
    Dominant(dominant_class=0, consistency=0.5, n_curves=4, tie=True, tie_classes='3|5')
    """
    if tie_rule not in DOMINANT_TIES:
        from pipeline.errors import PipelineError

        raise PipelineError(f"unknown dominant-class tie rule {tie_rule!r}", column="classify.dominant_tie",
                            hint=f"use one of {', '.join(DOMINANT_TIES)}")
    classes = np.asarray(classes, dtype=int)
    runs = np.zeros(classes.size, dtype=int) if runs is None else np.asarray(runs)
    ok = classes != 0
    classes, runs = classes[ok], runs[ok]
    if classes.size == 0:
        return Dominant(0, 0.0, 0, False, "")
    values, counts = np.unique(classes, return_counts=True)
    top = values[counts == counts.max()]
    tie = top.size > 1
    winner = int(top[0])
    if tie and tie_rule == "unresolved":
        winner = 0
    elif tie:
        run_order = np.unique(runs)[::-1]  # latest first
        # lexsort sorts ascending by the last key first: lower class number as the final tie-break
        per_run = np.array([[np.sum((classes == c) & (runs == r)) for r in run_order] for c in top])
        keys = [top] + [-per_run[:, j] for j in range(per_run.shape[1] - 1, -1, -1)]
        winner = int(top[np.lexsort(keys)[0]])
    return Dominant(winner, float(counts.max() / classes.size), int(classes.size), bool(tie),
                    "|".join(str(int(c)) for c in top) if tie else "")


def _dominant_table(curves: pd.DataFrame, keys: list[str], tie_rule: str = "later_run_then_lower") -> pd.DataFrame:
    # the groups as index ranges of numpy columns, in groupby's sorted order: a DataFrame per
    # group (participant x direction x condition: over a thousand) cost more than the counting
    groups = curves.groupby(keys, sort=True, dropna=False).ngroup().to_numpy()
    order = np.argsort(groups, kind="stable")
    starts = np.flatnonzero(np.r_[True, np.diff(groups[order]) != 0]) if order.size else np.zeros(0, dtype=int)
    ends = np.r_[starts[1:], order.size]
    classes = curves["class"].to_numpy()[order]
    trials = curves["trial"].to_numpy()[order]
    first = curves[keys].iloc[order[starts]].to_dict("records")
    rows = []
    for key, a, b in zip(first, starts, ends):
        d = dominant_class(classes[a:b], trials[a:b], tie_rule)
        rows.append({**key, **d._asdict(), "n_unclassified": int((classes[a:b] == 0).sum())})
    return pd.DataFrame(rows, columns=keys + list(Dominant._fields) + ["n_unclassified"])


def table_factors_of(curves: pd.DataFrame, factors: list[str] | None) -> list[str]:
    """``factors``, or the factor columns of ``curves`` (:func:`pipeline.schema.table_factors`,
    without the pipeline's own columns: a hand-made table need not keep the run-row layout)."""
    from pipeline.experiment import RESERVED_COLUMNS
    from pipeline.schema import table_factors

    if factors is not None:
        return list(factors)
    return [f for f in table_factors(curves) if f not in RESERVED_COLUMNS]


def measured(curves: pd.DataFrame, haptic: bool, factors: list[str] | None = None) -> pd.DataFrame:
    """The curves of non-training runs of the haptic session (a level of a within factor is set)
    or of the manual session (no level set).

    ``factors``: the design's within factors (default: the table's factor columns). A table
    without any of their columns (e.g. the synthetic generator's day-1 curves) carries no
    condition: all its curves are of the manual session.
    """
    train = curves["training"].astype(str).str.lower().isin(["true", "1"])
    present = [f for f in table_factors_of(curves, factors) if f in curves]
    in_haptic = curves[present].notna().any(axis=1) if present else pd.Series(False, index=curves.index)
    return curves[(in_haptic == haptic) & ~train]


def driver_classes(curves: pd.DataFrame, tie_rule: str = "later_run_then_lower",
                   factors: list[str] | None = None) -> pd.DataFrame:
    """Dominant class and consistency per participant and direction over the manual session's measured curves
    (ties: ``tie_rule``, :func:`dominant_class`; ``factors`` tell the manual curves, :func:`measured`)."""
    table = _dominant_table(measured(curves, haptic=False, factors=factors), ["participant", "direction"], tie_rule)
    return table[DRIVER_CLASS_COLUMNS].reset_index(drop=True)


def driver_labels(classes: pd.DataFrame, groups: pd.Series | None = None) -> pd.DataFrame:
    """``R<right>L<left>`` per participant (class 0 where a direction has no classified curve).

    ``groups`` maps participant -> group (``none`` when unknown).
    """
    wide = classes.pivot(index="participant", columns="direction", values="dominant_class")
    wide = wide.reindex(columns=list(DIRECTIONS)).fillna(0).astype(int)
    out = pd.DataFrame({
        "participant": wide.index.astype(str),
        "label": [f"R{r}L{l}" for r, l in zip(wide["right"], wide["left"])],
        "right_class": wide["right"].to_numpy(),
        "left_class": wide["left"].to_numpy(),
    })
    group = groups if groups is not None else pd.Series(dtype=object)
    out["group"] = out["participant"].map(group).astype(object).fillna("none").astype(str)
    return out.reset_index(drop=True)


def participant_groups(curves: pd.DataFrame) -> pd.Series:
    """participant -> group, the first group recorded in any of the participant's runs."""
    known = curves.dropna(subset=["group"])
    known = known[known["group"].astype(str).str.len() > 0]
    return known.groupby("participant")["group"].first().astype(str)


def reclass_driver_columns(factors: list[str]) -> list[str]:
    """Columns of :func:`reclassification_by_driver`: the condition's ``factors`` after ``direction``."""
    return ["participant", "group", "direction", *factors, "day1_class", "day2_class", "kept", "day2_consistency",
            "n_curves", "tie"]


def reclass_columns(factors: list[str]) -> list[str]:
    """Columns of :func:`reclassification`."""
    return ["group", "direction", *factors, "n_drivers", "n_kept", "share_kept", "mean_day2_consistency"]


def _numeric_factors(curves: pd.DataFrame, factors: list[str], design) -> list[str]:
    """The factors whose levels are numbers: as ``design`` declares them, else as the table holds them."""
    if design is not None:
        return [f for f in factors if f in design.within and design.is_numeric(f)]
    return [f for f in factors if f in curves and pd.api.types.is_numeric_dtype(curves[f])]


def _condition_curves(curves: pd.DataFrame, factors: list[str], design, day2_runs: str) -> pd.DataFrame:
    """The measured haptic-session curves of a complete condition (a level of every factor), of the
    runs that count (``metrics.day2_runs``), numeric factors as float."""
    from pipeline.metrics.aggregate import condition_runs

    day2 = measured(curves, haptic=True, factors=factors)
    day2 = day2[day2[factors].notna().all(axis=1)] if factors else day2.iloc[:0]
    day2 = condition_runs(day2, day2_runs, keys=["participant", *factors])
    numeric = _numeric_factors(day2, factors, design)
    # the run metadata may carry a gain as text or number: one type per column for the groups
    return day2.assign(**{f: pd.to_numeric(day2[f]) for f in numeric}) if numeric else day2


def reclassification_by_driver(curves: pd.DataFrame, day1_classes: pd.DataFrame, groups: pd.Series,
                               tie_rule: str = "later_run_then_lower", day2_runs: str = "all",
                               factors: list[str] | None = None, design=None) -> pd.DataFrame:
    """Per participant, condition (a level of each of ``factors``) and direction: day-2 dominant class vs day-1's.

    ``kept`` is True when both are classified and equal. Participants without a day-1
    dominant class get ``day1_class`` 0 (never kept). ``day2_runs`` (``metrics.day2_runs``):
    the runs of a condition that count, as in the objective analysis
    (:func:`pipeline.metrics.aggregate.condition_runs`); ``tie_rule`` as :func:`dominant_class`.
    ``factors``: the design's within factors (default: the table's factor columns); ``design``
    (optional) says which of them are numeric. Columns :func:`reclass_driver_columns`.
    """
    factors = table_factors_of(curves, factors)
    columns = reclass_driver_columns(factors)
    day2 = _condition_curves(curves, factors, design, day2_runs)
    if day2.empty:
        return pd.DataFrame(columns=columns)
    table = _dominant_table(day2, ["participant", *factors, "direction"], tie_rule)
    table = table.rename(columns={"dominant_class": "day2_class", "consistency": "day2_consistency"})
    day1 = day1_classes.set_index(["participant", "direction"])["dominant_class"]
    idx = pd.MultiIndex.from_arrays([table["participant"], table["direction"]])
    table["day1_class"] = day1.reindex(idx).fillna(0).astype(int).to_numpy()
    table["kept"] = (table["day1_class"] == table["day2_class"]) & (table["day2_class"] != 0)
    table["group"] = table["participant"].map(groups).fillna("none").astype(str)
    return table[columns].reset_index(drop=True)


def _by_driver_factors(by_driver: pd.DataFrame) -> list[str]:
    """The condition columns of a :func:`reclassification_by_driver` table: all but its own columns."""
    own = set(reclass_driver_columns([]))
    return [c for c in by_driver.columns if c not in own]


def reclassification(by_driver: pd.DataFrame, factors: list[str] | None = None) -> pd.DataFrame:
    """Share of drivers keeping their day-1 class, per group, direction and condition.

    ``factors``: the condition's columns of ``by_driver`` (default: every column that is not one
    of :func:`reclassification_by_driver`'s own).
    """
    factors = _by_driver_factors(by_driver) if factors is None else list(factors)
    columns = reclass_columns(factors)
    if by_driver.empty:
        return pd.DataFrame(columns=columns)
    g = by_driver.groupby(["group", "direction", *factors], sort=True)
    out = g.agg(n_drivers=("participant", "nunique"), n_kept=("kept", "sum"),
                mean_day2_consistency=("day2_consistency", "mean")).reset_index()
    out["n_kept"] = out["n_kept"].astype(int)
    out["share_kept"] = out["n_kept"] / out["n_drivers"]
    return out[columns]


CONSISTENCY_COLUMNS = ["group", "direction", "session", "n_drivers", "mean", "median", "min", "max"]


def condition_texts(table: pd.DataFrame, factors: list[str]) -> pd.Series:
    """Each row's condition as one text, its levels joined by ``-`` in factor order (``R3L5-0.5``,
    :func:`pipeline.experiment.level_text`)."""
    from pipeline.experiment import level_text

    if not factors:
        return pd.Series("", index=table.index, dtype=object)
    texts = [table[f].map(level_text) for f in factors]
    out = texts[0]
    for t in texts[1:]:
        out = out + "-" + t
    return out


def consistency_by_group(day1_classes: pd.DataFrame, by_driver: pd.DataFrame, groups: pd.Series,
                         factors: list[str] | None = None) -> pd.DataFrame:
    """Distribution of consistency per group, direction and session.

    Session ``day1`` and one session per day-2 condition, its levels joined by ``-`` in factor
    order (e.g. ``R3L5-0.5``; ``factors`` as :func:`reclassification`). Group ``all`` pools every driver. Drivers without a classified curve
    (``n_curves`` 0) are left out of the statistics; a driver whose tie is left unresolved
    (dominant class 0, ``classify.dominant_tie: unresolved``) counts with the share of its tied classes.
    """
    factors = _by_driver_factors(by_driver) if factors is None else list(factors)
    d1 = day1_classes[day1_classes["n_curves"] > 0].assign(
        session="day1", group=lambda d: d["participant"].map(groups).fillna("none").astype(str))
    d2 = by_driver[by_driver["n_curves"] > 0].rename(columns={"day2_consistency": "consistency"})
    d2 = d2.assign(session=condition_texts(d2, factors))
    cols = ["participant", "group", "direction", "session", "consistency"]
    long = pd.concat([d1[cols], d2[cols]], ignore_index=True)
    if long.empty:
        return pd.DataFrame(columns=CONSISTENCY_COLUMNS)
    long = pd.concat([long, long.assign(group="all")], ignore_index=True)
    g = long.groupby(["group", "direction", "session"], sort=True)["consistency"]
    out = g.agg(n_drivers="size", mean="mean", median="median", min="min", max="max").reset_index()
    return out[CONSISTENCY_COLUMNS]


#: The level of a factor in a row pooled over that factor's levels.
POOLED = "all"


def table_xv_columns(factors: list[str]) -> list[str]:
    """Columns of :func:`table_xv`."""
    return ["label", "direction", *factors, "n_drivers", "n_curves", "n_in_class", "share"]


def target_column(reference: str, factors: list[str]) -> str:
    """The name of the reference level's column in :func:`reclassification_shares`:
    ``target_<reference>`` (``target_hcr``), or the factor's own name if another factor is called so."""
    name = f"target_{reference}"
    return reference if name in factors else name


def reclass_share_columns(factors: list[str], reference: str) -> list[str]:
    """Columns of :func:`reclassification_shares`: the target reference level first, then the other factors."""
    others = [f for f in factors if f != reference]
    return ["label", target_column(reference, factors), *others, "direction", "target_class", "n_drivers",
            "n_reclassified", "share"]


def _haptic_curves(curves: pd.DataFrame, factors: list[str], design, day2_runs: str) -> pd.DataFrame:
    """The classified curves of the measured haptic-session runs that count (``metrics.day2_runs``)."""
    day2 = _condition_curves(curves, factors, design, day2_runs)
    return day2[day2["class"] != 0]


def _sort_key(numeric: set[str]):
    """sort_values key: numeric factors by value with the pooled rows last, other columns as text."""
    def key(s: pd.Series) -> pd.Series:
        if s.name in numeric:
            return s.map(lambda v: np.inf if v == POOLED else float(v))
        return s.astype(str)
    return key


def table_xv(curves: pd.DataFrame, day1_classes: pd.DataFrame, labels: pd.DataFrame, day2_runs: str = "all",
             factors: list[str] | None = None, design=None) -> pd.DataFrame:
    """Thesis Table XV: share of haptic-session curves in the driver's manual-session class.

    Per manual-session label (``driver_labels.csv``, e.g. R3L5) and direction: of the
    classified curves (class 1..7) of the measured haptic-session runs of the drivers with that
    label, the share whose class equals the driver's manual-session dominant class in that
    direction (``driver_classes.csv``), share = n_in_class / n_curves, curves pooled over the
    label's drivers. One row per condition (a level of each of ``factors``, the design's within
    factors; default the table's factor columns) and one pooled over the conditions (every
    factor ``all``). Drivers without a manual class in the direction (class 0) are left out.
    Sorted by label, direction, then each factor (numeric ones by value, ``design`` telling
    which are numeric, the pooled row last; the others as text).

    Example: an R3L5 driver whose 6 right curves under one condition are classes 3, 3, 3, 3, 2, 2
    contributes n_curves 6, n_in_class 4 (share .67) to (R3L5, right, that condition).

    Columns :func:`table_xv_columns`.
    """
    factors = table_factors_of(curves, factors)
    columns = table_xv_columns(factors)
    day2 = _haptic_curves(curves, factors, design, day2_runs)
    numeric = set(_numeric_factors(day2, factors, design))
    manual = day1_classes.set_index(["participant", "direction"])["dominant_class"]
    label_of = labels.set_index("participant")["label"]
    idx = pd.MultiIndex.from_arrays([day2["participant"], day2["direction"]])
    day2 = day2.assign(manual_class=manual.reindex(idx).fillna(0).astype(int).to_numpy(),
                       label=day2["participant"].map(label_of))
    day2 = day2[(day2["manual_class"] != 0) & day2["label"].notna()]
    day2 = day2.assign(in_class=day2["class"].astype(int) == day2["manual_class"])
    if day2.empty or not factors:
        return pd.DataFrame(columns=columns)
    pooled = day2.assign(**{f: POOLED for f in factors})
    parts = []
    for table in (day2, pooled):
        g = table.groupby(["label", "direction", *factors], sort=False)
        parts.append(g.agg(n_drivers=("participant", "nunique"), n_curves=("in_class", "size"),
                           n_in_class=("in_class", "sum")).reset_index())
    out = pd.concat(parts, ignore_index=True)
    out["n_in_class"] = out["n_in_class"].astype(int)
    out["share"] = out["n_in_class"] / out["n_curves"]
    return out.sort_values(["label", "direction", *factors], key=_sort_key(numeric),
                           kind="stable").reset_index(drop=True)[columns]


#: A reference level that is a class label: right and left class, 1..7 each.
CLASS_PAIR_PATTERN = r"R([1-7])L([1-7])"


def class_pair(level) -> dict[str, int] | None:
    """``R2L1`` -> {'right': 2, 'left': 1}; None for a reference level that is no class pair
    (e.g. ``Personalised``, ``inner``)."""
    import re

    m = re.fullmatch(CLASS_PAIR_PATTERN, str(level))
    return {"right": int(m.group(1)), "left": int(m.group(2))} if m else None


def reclassification_shares(curves: pd.DataFrame, labels: pd.DataFrame, tie_rule: str = "later_run_then_lower",
                            day2_runs: str = "all", factors: list[str] | None = None,
                            reference: str | None = None, gain: str | None = None, design=None) -> pd.DataFrame | None:
    """Share of each label's drivers whose haptic-session class is the target reference's class.

    For every level of the ``reference`` factor (``design.roles.reference``) that is a class
    pair (``R2L1``: right class 2, left class 1) and every manual-session label: of the drivers
    with that label, the share whose dominant class (:func:`dominant_class`, ``tie_rule``) over
    their classified curves under that reference equals its class in the direction -- "x % of
    R3L5 drivers reclassify as R2L1 under the R2L1 HCR". Per condition (a level of each other
    factor) and, with a ``gain`` factor (``design.roles.gain``), pooled over the gain (gain
    ``all``: the dominant class of the curves of every gain level together); per direction, and
    ``both``: the driver's haptic label equals the reference level (both directions). Drivers
    with no classified curve in a direction there are not counted (n_drivers).

    Returns None without a ``reference`` factor (the table needs the role). Columns
    :func:`reclass_share_columns` (``target_class`` e.g. ``2`` or ``R2L1`` for both).
    """
    if reference is None:
        return None
    factors = table_factors_of(curves, factors)
    columns = reclass_share_columns(factors, reference)
    target = target_column(reference, factors)
    day2 = _haptic_curves(curves, factors, design, day2_runs)
    numeric = set(_numeric_factors(day2, factors, design))
    label_of = labels.set_index("participant")["label"]
    day2 = day2.assign(label=day2["participant"].map(label_of))
    day2 = day2[day2["label"].notna() & day2[reference].map(lambda h: class_pair(h) is not None)]
    if day2.empty:
        return pd.DataFrame(columns=columns)
    parts = [_dominant_table(day2, ["participant", "label", *factors, "direction"], tie_rule)]
    if gain is not None and gain in factors:
        others = [f for f in factors if f != gain]
        parts.append(_dominant_table(day2, ["participant", "label", *others, "direction"], tie_rule).assign(**{gain: POOLED}))
    dominant = pd.concat(parts, ignore_index=True)
    dominant = dominant[dominant["dominant_class"] != 0]
    wanted = [class_pair(h)[d] for h, d in zip(dominant[reference], dominant["direction"])]
    dominant = dominant.assign(hit=dominant["dominant_class"].astype(int).to_numpy() == np.asarray(wanted, dtype=int))
    both = (dominant.groupby(["participant", "label", *factors], sort=False)
            .agg(n_dirs=("direction", "nunique"), hit=("hit", "all")).reset_index())
    both = both[both["n_dirs"] == len(DIRECTIONS)].assign(direction="both")
    rows = []
    for table in (dominant, both):
        g = table.groupby(["label", *factors, "direction"], sort=False)
        rows.append(g.agg(n_drivers=("participant", "nunique"), n_reclassified=("hit", "sum")).reset_index())
    out = pd.concat(rows, ignore_index=True).rename(columns={reference: target})
    out["n_reclassified"] = out["n_reclassified"].astype(int)
    out["share"] = out["n_reclassified"] / out["n_drivers"]
    out["target_class"] = [str(h) if d == "both" else str(class_pair(h)[d]) for h, d in zip(out[target], out["direction"])]
    out["_dir"] = out["direction"].map({"right": 0, "left": 1, "both": 2})
    others = [f for f in factors if f != reference]
    key = _sort_key(numeric)
    out = out.sort_values(["label", target, *others, "_dir"], key=lambda s: s if s.name == "_dir" else key(s), kind="stable")
    return out[columns].reset_index(drop=True)
