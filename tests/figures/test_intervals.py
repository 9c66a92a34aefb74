"""Cousineau-Morey within-subject intervals against hand computations."""

import math

import numpy as np
import pandas as pd
import pytest

from pipeline.errors import PipelineError
from pipeline.figures.intervals import within_subject_ci

# Student t quantiles t_{.975, df} from a printed table (df = 1, 2)
T975 = {1: 12.706204736174704, 2: 4.302652729749464}


def test_two_groups_one_factor_by_hand():
    d = pd.DataFrame({
        "p": ["1", "1", "2", "2", "3", "3", "4", "4", "5", "5", "6"],
        "g": ["A"] * 6 + ["B"] * 5,
        "c": ["a", "b"] * 5 + ["a"],
        "y": [1.0, 2.0, 2.0, 4.0, 3.0, 3.0, 0.0, 2.0, 2.0, 2.0, 9.0],
    })
    ci = within_subject_ci(d, "y", "p", ["c"], between="g").set_index(["g", "c"])
    # group A: participant means 1.5, 3, 3; grand mean 2.5 -> normalised a: 2, 1.5, 2.5 (sd .5),
    # b: 3, 3.5, 2.5 (sd .5); K = 2: SE = sqrt(2) * .5 / sqrt(3)
    se_a = math.sqrt(2) * 0.5 / math.sqrt(3)
    assert ci.loc[("A", "a"), "n"] == 3 and ci.loc[("A", "a"), "mean"] == pytest.approx(2.0)
    assert ci.loc[("A", "b"), "mean"] == pytest.approx(3.0)
    assert ci.loc[("A", "a"), "se"] == pytest.approx(se_a, rel=1e-12)
    assert ci.loc[("A", "b"), "ci_half_width"] == pytest.approx(T975[2] * se_a, rel=1e-12)
    assert ci.loc[("A", "a"), "ci_low"] == pytest.approx(2.0 - T975[2] * se_a, rel=1e-12)
    # group B: participant 6 has one of the two cells and is left out (n = 2); means 1 and 2,
    # grand mean 1.5 -> normalised a: .5, 1.5; b: 2.5, 1.5 (sd sqrt(.5)); SE = sqrt(2) sqrt(.5) / sqrt(2)
    se_b = math.sqrt(2) * math.sqrt(0.5) / math.sqrt(2)
    assert ci.loc[("B", "a"), "n"] == 2 and ci.loc[("B", "a"), "mean"] == pytest.approx(1.0)
    assert ci.loc[("B", "a"), "sd_normalised"] == pytest.approx(math.sqrt(0.5), rel=1e-12)
    assert ci.loc[("B", "b"), "ci_half_width"] == pytest.approx(T975[1] * se_b, rel=1e-12)


def test_two_factors_use_k_of_all_cells():
    # 2 x 2 within cells: K = 4, Morey factor sqrt(4/3)
    d = pd.DataFrame({"p": [1] * 4 + [2] * 4, "h": ["x", "x", "y", "y"] * 2, "f": [0.5, 0.9] * 4,
                      "y": [1.0, 2.0, 3.0, 4.0, 3.0, 3.0, 5.0, 5.0]})
    ci = within_subject_ci(d, "y", "p", ["h", "f"])
    # means 2.5 and 4, grand 3.25: normalised p1 = 1.75 2.75 3.75 4.75, p2 = 2.25 2.25 4.25 4.25
    sd = np.std([1.75, 2.25], ddof=1)
    se = math.sqrt(4 / 3) * sd / math.sqrt(2)
    assert list(ci["mean"]) == pytest.approx([2.0, 2.5, 4.0, 4.5])
    assert ci["se"].iloc[0] == pytest.approx(se, rel=1e-12)
    assert ci["ci_half_width"].iloc[3] == pytest.approx(T975[1] * math.sqrt(4 / 3) * np.std([4.75, 4.25], ddof=1) / math.sqrt(2))


def test_interval_is_narrower_than_between_subject_when_participants_differ_in_level():
    rng = np.random.default_rng(3)
    level = rng.normal(0, 5, 10)  # large differences between participants, small within
    d = pd.DataFrame([{"p": i, "c": c, "y": level[i] + 0.3 * k + rng.normal(0, 0.1)} for i in range(10)
                      for k, c in enumerate("abc")])
    ci = within_subject_ci(d, "y", "p", ["c"])
    between_se = d.groupby("c")["y"].std(ddof=1) / math.sqrt(10)
    assert (ci.set_index("c")["se"] < between_se / 10).all()


def test_missing_column_names_it():
    d = pd.DataFrame({"p": [1, 1], "c": ["a", "b"], "y": [1.0, 2.0]})
    with pytest.raises(PipelineError, match="column: grp|grp"):
        within_subject_ci(d, "y", "p", ["c"], between="grp")
