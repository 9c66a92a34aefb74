"""Thesis Table XV and the reclassification shares, on hand-made curve tables, counted by hand."""

import pandas as pd
import pytest

from pipeline.classify.tables import summarise
from pipeline.experiment import DesignConfig

THESIS = DesignConfig(roles={"reference": "hcr", "gain": "ff"})


def _curve_rows(participant, group, day, classes, direction, hcr=None, ff=None, trial=1, training=False):
    return [dict(participant=participant, day=day, hcr=hcr, ff=ff, trial=trial, curve=i + 1, direction=direction,
                 entry_side="outer", transitions=0, **{"class": c}, reason="ok", run_id=f"{participant}_{day}_{hcr}_{ff}",
                 training=training, group=group, synthetic=True, station_start=0.0, t_start=0.0)
            for i, c in enumerate(classes)]


def _curves() -> pd.DataFrame:
    rows = []
    # manual session: p1 and p2 are R3L5, p3 is R2L1
    for p, (right, left) in {"1": (3, 5), "2": (3, 5), "3": (2, 1)}.items():
        rows += _curve_rows(p, "g", 1, [right] * 3, "right") + _curve_rows(p, "g", 1, [left] * 3, "left")
        rows += _curve_rows(p, "g", 1, [4] * 3, "right", training=True)  # a training run never counts
    # haptic session, HCR R2L1 at two FF levels, 3 curves per direction and condition
    haptic = {
        # participant: {(ff, direction): classes}
        "1": {(0.5, "right"): [2, 2, 3], (0.5, "left"): [1, 1, 5], (0.92, "right"): [3, 3, 3], (0.92, "left"): [1, 5, 5]},
        "2": {(0.5, "right"): [2, 2, 2], (0.5, "left"): [5, 5, 0], (0.92, "right"): [2, 3, 2], (0.92, "left"): [1, 1, 1]},
        "3": {(0.5, "right"): [2, 2, 2], (0.5, "left"): [1, 1, 1], (0.92, "right"): [2, 2, 4], (0.92, "left"): [1, 1, 1]},
    }
    for p, cells in haptic.items():
        for (ff, direction), classes in cells.items():
            rows += _curve_rows(p, "g", 2, classes, direction, hcr="R2L1", ff=ff)
    # a Personalised condition: in Table XV, not a reclassification target
    rows += _curve_rows("1", "g", 2, [3, 3, 0], "right", hcr="Personalised", ff=0.5)
    return pd.DataFrame(rows)


@pytest.fixture(scope="module")
def tables():
    return summarise(_curves(), design=THESIS)


def _row(table, **where):
    sel = table
    for k, v in where.items():
        sel = sel[sel[k].astype(str) == str(v)]
    assert len(sel) == 1, where
    return sel.iloc[0]


def test_table_xv_per_condition_and_pooled(tables):
    xv = tables["table_xv"]
    # R3L5 (p1, p2), right, R2L1 ff 0.5: p1 [2, 2, 3] -> 1 in class 3, p2 [2, 2, 2] -> 0: 1 of 6
    r = _row(xv, label="R3L5", direction="right", hcr="R2L1", ff=0.5)
    assert (r["n_drivers"], r["n_curves"], r["n_in_class"]) == (2, 6, 1)
    assert r["share"] == pytest.approx(1 / 6)
    # left, ff 0.5: p1 [1, 1, 5] -> 1 in class 5; p2 [5, 5, unclassified] -> 2 of 2 classified: 3 of 5
    r = _row(xv, label="R3L5", direction="left", hcr="R2L1", ff=0.5)
    assert (r["n_curves"], r["n_in_class"]) == (5, 3)
    # pooled right over conditions: ff .5 (1 of 6) + ff .92 (3 + 1 of 6) + Personalised (p1: 2 of 2) = 7 of 14
    r = _row(xv, label="R3L5", direction="right", hcr="all", ff="all")
    assert (r["n_curves"], r["n_in_class"]) == (14, 7)
    assert r["share"] == pytest.approx(0.5)
    # R2L1 driver p3, right: 3 of 3 and 2 of 3 -> pooled 5 of 6
    r = _row(xv, label="R2L1", direction="right", hcr="all", ff="all")
    assert (r["n_drivers"], r["n_curves"], r["n_in_class"]) == (1, 6, 5)


def test_reclassification_shares_per_ff_and_pooled(tables):
    shares = tables["reclassification_shares"]
    assert set(shares["target_hcr"]) == {"R2L1"}  # Personalised is no class pair
    # ff 0.5, right: p1 dominant 2 (2, 2, 3), p2 dominant 2 -> both reclassify as class 2
    r = _row(shares, label="R3L5", target_hcr="R2L1", ff=0.5, direction="right")
    assert (r["n_drivers"], r["n_reclassified"], r["target_class"]) == (2, 2, "2")
    # ff 0.5, left: p1 dominant 1, p2 dominant 5 -> 1 of 2; both directions: p1 only
    assert _row(shares, label="R3L5", target_hcr="R2L1", ff=0.5, direction="left")["share"] == pytest.approx(0.5)
    r = _row(shares, label="R3L5", target_hcr="R2L1", ff=0.5, direction="both")
    assert (r["n_drivers"], r["n_reclassified"], r["target_class"]) == (2, 1, "R2L1")
    # ff 0.92, right: p1 dominant 3, p2 dominant 2 -> 1 of 2; left: p1 dominant 5, p2 1 -> 1 of 2;
    # both: p2 only (p1 misses both)
    assert _row(shares, label="R3L5", target_hcr="R2L1", ff=0.92, direction="right")["n_reclassified"] == 1
    assert _row(shares, label="R3L5", target_hcr="R2L1", ff=0.92, direction="left")["n_reclassified"] == 1
    assert _row(shares, label="R3L5", target_hcr="R2L1", ff=0.92, direction="both")["n_reclassified"] == 1
    # pooled over ff, right: p1 [2, 2, 3, 3, 3, 3] -> 3; p2 [2, 2, 2, 2, 3, 2] -> 2: 1 of 2
    assert _row(shares, label="R3L5", target_hcr="R2L1", ff="all", direction="right")["n_reclassified"] == 1
    # pooled left: p1 [1, 1, 5, 1, 5, 5] tie 1|5 -> class of the later run... both runs trial 1: lower class 1;
    # p2 [5, 5, 1, 1, 1] -> 1: 2 of 2
    assert _row(shares, label="R3L5", target_hcr="R2L1", ff="all", direction="left")["n_reclassified"] == 2
    # p3 (R2L1) keeps R2L1 in both directions at both ff levels
    assert _row(shares, label="R2L1", target_hcr="R2L1", ff="all", direction="both")["share"] == 1.0
