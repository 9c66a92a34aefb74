"""Issue 16's classification options on hand-made lateral signals (exact classes)."""

import numpy as np
import pandas as pd
import pytest

from pipeline.classify.rules import classify_curve, classify_run
from pipeline.classify.config import Config
from pipeline.classify.drivers import consistency_by_group, dominant_class, driver_classes, driver_labels
from pipeline.config import parse_params
from pipeline.errors import PipelineError

BAND = 0.1


@pytest.mark.parametrize("lateral, first_side_left, literal_table", [
    ([0.0, -0.2, -0.3], (5, "outer", 0), (4, "band", 0)),        # band -> outer, no crossing
    ([0.05, 0.2, 0.3, 0.0], (3, "inner", 0), (4, "band", 0)),    # band -> inner -> band
    ([0.0, -0.2, 0.0, 0.2], (2, "outer", 1), (2, "outer", 1)),   # band -> outer -> inner: crosses
    ([0.0, 0.2, -0.2, 0.2], (7, "inner", 2), (7, "inner", 2)),
    ([-0.2, -0.3, -0.2], (5, "outer", 0), (5, "outer", 0)),      # entry outside the band: unchanged
    ([0.0, 0.05, -0.05], (4, "band", 0), (4, "band", 0)),        # never leaves the band
])
def test_band_entry_readings(lateral, first_side_left, literal_table):
    for reading, (cls, side, transitions) in (("first_side_left", first_side_left), ("literal_table", literal_table)):
        r = classify_curve(np.array(lateral), "left", BAND, band_entry=reading)
        assert (r.cls, r.entry_side, r.transitions) == (cls, side, transitions), reading
    # mirrored for a right curve
    r = classify_curve(-np.array(lateral), "right", BAND, band_entry="literal_table")
    assert r.cls == literal_table[0]


def test_many_transitions_readings():
    three = np.array([-0.3, 0.3, -0.3, 0.3])  # outer, inner, outer, inner: 3 transitions
    two = np.array([-0.3, 0.3, -0.3])
    assert classify_curve(three, "left", BAND).cls == 1
    r = classify_curve(three, "left", BAND, many_transitions="unclassified")
    assert (r.cls, r.reason, r.entry_side, r.transitions) == (0, "many_transitions", "outer", 3)
    assert classify_curve(two, "left", BAND, many_transitions="unclassified").cls == 1
    assert classify_curve(-three, "left", BAND, many_transitions="unclassified").cls == 0  # inner entry: class 7 -> 0
    assert classify_curve(-three, "left", BAND).cls == 7


def test_classify_run_reads_the_options_from_the_section():
    t = np.arange(0, 3, 0.01)
    lateral = np.where(t < 1.2, 0.0, -0.3)  # in the band at curve start (t = 1), then outer
    df = pd.DataFrame({"t": t, "lateral": lateral})
    seg = pd.DataFrame(dict(curve=[1], direction=["left"], station_start=[0.0], t_start=[1.0], complete=[True],
                            i_prep_start=[0], i_curve_start=[100], i_curve_end=[300]))
    assert classify_run(df, seg, Config())["class"].tolist() == [5]
    assert classify_run(df, seg, Config(band_entry="literal_table"))["class"].tolist() == [4]
    assert classify_run(df, seg, Config(band_entry="literal_table"))["reason"].tolist() == ["entry_in_band"]


def test_unknown_reading_is_an_error_naming_the_option():
    with pytest.raises(PipelineError, match="classify.band_entry"):
        classify_curve(np.zeros(3), "left", BAND, band_entry="literal")
    with pytest.raises(PipelineError, match="'classify.dominant_tie'"):
        parse_params({"classify": {"dominant_tie": "coin"}})


def test_dominant_tie_unresolved_gives_class_0_and_an_r0_label():
    assert dominant_class(np.array([2, 2, 3, 3]), np.array([1, 2, 1, 2])).dominant_class == 2  # equal per run: lower
    assert dominant_class(np.array([2, 3, 3, 2]), np.array([1, 1, 2, 2])).dominant_class == 2
    assert dominant_class(np.array([2, 2, 3, 3]), np.array([1, 1, 2, 2])).dominant_class == 3  # later run
    d = dominant_class(np.array([2, 2, 3, 3]), np.array([1, 1, 2, 2]), "unresolved")
    assert (d.dominant_class, d.consistency, d.tie, d.tie_classes) == (0, 0.5, True, "2|3")
    # no tie: the same under both
    assert dominant_class(np.array([5, 5, 3]), tie_rule="unresolved").dominant_class == 5
    curves = pd.DataFrame(dict(participant="7", day=1, training=False, trial=[1, 1, 2, 2, 1, 2],
                               direction=["right"] * 4 + ["left"] * 2, **{"class": [2, 2, 3, 3, 5, 5]}))
    classes = driver_classes(curves, "unresolved", factors=["hcr", "ff"])
    assert driver_labels(classes)["label"].tolist() == ["R0L5"]
    assert driver_labels(driver_classes(curves, factors=["hcr", "ff"]))["label"].tolist() == ["R3L5"]
    # a tied driver still has a consistency (the share of each tied class)
    table = consistency_by_group(classes, pd.DataFrame(columns=["participant", "group", "hcr", "ff", "direction",
                                                                "day2_class", "day2_consistency", "n_curves"]), pd.Series({"7": "R3L5"}))
    right = table[(table["group"] == "R3L5") & (table["direction"] == "right")]
    assert right["mean"].tolist() == [0.5]
