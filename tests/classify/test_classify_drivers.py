"""Dominant class, consistency, ties, labels and reclassification on small tables by hand."""

import numpy as np
import pandas as pd
import pytest

from pipeline.classify.drivers import (
    consistency_by_group,
    dominant_class,
    driver_classes,
    driver_labels,
    participant_groups,
    reclassification,
    reclassification_by_driver,
)


def test_dominant_class_without_tie():
    d = dominant_class(np.array([3, 3, 3, 5]), np.array([1, 1, 2, 2]))
    assert d == (3, 0.75, 4, False, "")


def test_tie_goes_to_the_class_more_frequent_in_the_later_run():
    # 3 and 5 twice each; run 2 has 5 twice
    assert dominant_class(np.array([3, 3, 5, 5]), np.array([1, 1, 2, 2])) == (5, 0.5, 4, True, "3|5")
    # three-way tie 1/2/6; in the later run 6 occurs twice, 1 and 2 once
    d = dominant_class(np.array([2, 2, 1, 1, 6, 6]), np.array([1, 2, 1, 2, 2, 2]))
    assert (d.dominant_class, d.consistency, d.tie_classes) == (6, pytest.approx(2 / 6), "1|2|6")


def test_tie_in_every_run_goes_to_the_lower_class():
    assert dominant_class(np.array([5, 3, 5, 3]), np.array([1, 1, 2, 2])).dominant_class == 3
    # three runs: equal in the last, run 2 decides (5 twice there)
    d = dominant_class(np.array([3, 3, 5, 5, 3, 5]), np.array([1, 1, 2, 2, 3, 3]))
    assert d.dominant_class == 5


def test_unclassified_curves_do_not_count():
    assert dominant_class(np.array([0, 0, 4])) == (4, 1.0, 1, False, "")
    assert dominant_class(np.array([0, 0])) == (0, 0.0, 0, False, "")


def curve_rows(participant, day, trial, direction, classes, training=False, hcr=None, ff=None, group=None):
    return [dict(participant=participant, day=day, trial=trial, direction=direction, **{"class": c},
                 training=training, hcr=hcr, ff=ff, group=group) for c in classes]


def small_study():
    rows = []
    # driver A: right 3,3,3 | 3,5,3 -> 3 (5/6); left 5,5,5 | 5,5,1 -> 5 (5/6); a training run of class 1s
    rows += curve_rows("A", 1, 1, "right", [3, 3, 3]) + curve_rows("A", 1, 2, "right", [3, 5, 3])
    rows += curve_rows("A", 1, 1, "left", [5, 5, 5]) + curve_rows("A", 1, 2, "left", [5, 5, 1])
    rows += curve_rows("A", 1, 0, "left", [1, 1, 1, 1, 1, 1], training=True)
    # driver B: right 2,2,1 | 1,2,1 -> tie 1|2, later run has 1 twice -> 1; left 1,1,1 | 1,0,1 -> 1 (5/5)
    rows += curve_rows("B", 1, 1, "right", [2, 2, 1]) + curve_rows("B", 1, 2, "right", [1, 2, 1])
    rows += curve_rows("B", 1, 1, "left", [1, 1, 1]) + curve_rows("B", 1, 2, "left", [1, 0, 1])
    # day 2 of A (group R3L5): R2L1 at 0.5 keeps right 3, left becomes 1; B (curve_cutters) keeps both
    rows += curve_rows("A", 2, 1, "right", [3, 3, 2], hcr="R2L1", ff=0.5, group="R3L5")
    rows += curve_rows("A", 2, 1, "left", [1, 1, 5], hcr="R2L1", ff=0.5, group="R3L5")
    rows += curve_rows("B", 2, 1, "right", [1, 1, 1], hcr="R2L1", ff=0.5, group="curve_cutters")
    rows += curve_rows("B", 2, 1, "left", [1, 2, 2], hcr="R2L1", ff=0.5, group="curve_cutters")
    rows += curve_rows("B", 2, 0, "left", [5, 5, 5], hcr="R4L4", ff=0.92, training=True, group="curve_cutters")
    return pd.DataFrame(rows)


FACTORS = ["hcr", "ff"]


def test_driver_classes_and_labels_by_hand():
    curves = small_study()
    classes = driver_classes(curves, factors=FACTORS).set_index(["participant", "direction"])
    assert classes.loc[("A", "right"), ["dominant_class", "n_curves"]].tolist() == [3, 6]
    assert classes.loc[("A", "right"), "consistency"] == pytest.approx(5 / 6)
    assert classes.loc[("A", "left"), "dominant_class"] == 5  # the training class 1s are ignored
    assert classes.loc[("B", "right"), ["dominant_class", "tie", "tie_classes"]].tolist() == [1, True, "1|2"]
    assert classes.loc[("B", "left"), ["dominant_class", "consistency", "n_curves", "n_unclassified"]].tolist() == [1, 1.0, 5, 1]
    groups = participant_groups(curves)
    labels = driver_labels(driver_classes(curves, factors=FACTORS), groups).set_index("participant")
    assert labels.loc["A", ["label", "right_class", "left_class", "group"]].tolist() == ["R3L5", 3, 5, "R3L5"]
    assert labels.loc["B", ["label", "group"]].tolist() == ["R1L1", "curve_cutters"]


def test_reclassification_by_hand():
    curves = small_study()
    groups = participant_groups(curves)
    classes = driver_classes(curves, factors=FACTORS)
    by_driver = reclassification_by_driver(curves, classes, groups, factors=FACTORS).set_index(["participant", "direction"])
    assert len(by_driver) == 4  # the day-2 training run is not a condition
    assert by_driver.loc[("A", "right"), ["day1_class", "day2_class", "kept"]].tolist() == [3, 3, True]
    assert by_driver.loc[("A", "left"), ["day1_class", "day2_class", "kept"]].tolist() == [5, 1, False]
    # B left on day 2: 1,2,2 -> 2 (2/3), day 1 was 1
    assert by_driver.loc[("B", "left"), ["day2_class", "kept"]].tolist() == [2, False]
    assert by_driver.loc[("B", "left"), "day2_consistency"] == pytest.approx(2 / 3)
    table = reclassification(by_driver.reset_index()).set_index(["group", "direction"])
    assert table.loc[("R3L5", "right"), ["n_drivers", "n_kept", "share_kept"]].tolist() == [1, 1, 1.0]
    assert table.loc[("curve_cutters", "left"), ["n_drivers", "n_kept", "share_kept"]].tolist() == [1, 0, 0.0]
    cons = consistency_by_group(classes, by_driver.reset_index(), groups).set_index(["group", "direction", "session"])
    # day 1, all drivers, right: A 5/6, B 3/6
    assert cons.loc[("all", "right", "day1"), "n_drivers"] == 2
    assert cons.loc[("all", "right", "day1"), "mean"] == pytest.approx((5 / 6 + 3 / 6) / 2)
    assert cons.loc[("curve_cutters", "left", "R2L1-0.5"), "mean"] == pytest.approx(2 / 3)
