"""reports/metrics.json and reports/plots/ (pipeline.report.metrics) on hand-made tables."""

import math

import pandas as pd
import pytest

from pipeline.report.metrics import anova_main_effects, condition_curve, ff_change


def test_ff_change_is_the_percent_change_of_the_means_per_group_and_overall():
    # group a: ff 0.5 -> 10, 20 (mean 15); ff 0.92 -> 6, 6 (mean 6): 100 (6 - 15) / 15 = -60 %
    # group b: ff 0.5 -> 4 ; ff 0.92 -> 5: +25 %; all: (10 + 20 + 4) / 3 = 34/3 -> (6 + 6 + 5) / 3 = 17/3: -50 %
    t = pd.DataFrame({"group": ["a", "a", "a", "a", "b", "b"], "ff": [0.5, 0.5, 0.92, 0.92, 0.5, 0.92],
                      "conflict_time_pct": [10, 20, 6, 6, 4, 5]})
    out = ff_change(t, ["0.50", "0.92"])["conflict_time_pct"]  # levels compare numerically
    assert out == {"all": pytest.approx(-50.0), "a": pytest.approx(-60.0), "b": pytest.approx(25.0)}


def test_main_effects_take_the_applied_p_and_skip_interactions():
    t = pd.DataFrame({"measure": ["m"] * 3, "direction": ["left"] * 3, "phase": ["curve"] * 3,
                      "effect": ["hcr", "ff", "hcr:ff"], "F": [5.0, 2.0, 1.0], "p": [0.01, 0.2, 0.4],
                      "df1": [3, 1, 3], "df2": [30, 10, 30], "correction": ["gg", "none", "none"],
                      "eps_gg": [0.5, math.nan, math.nan], "df1_gg": [1.5, math.nan, math.nan],
                      "df2_gg": [15, math.nan, math.nan], "p_gg": [0.03, math.nan, math.nan]})
    out = anova_main_effects(t)
    assert out == {"m": {"left": {"curve": {"hcr": {"F": 5.0, "p": 0.03}, "ff": {"F": 2.0, "p": 0.2}}}}}


def test_condition_curve_has_one_mean_per_group_hcr_ff_and_for_all():
    t = pd.DataFrame({"group": ["a", "a", "b"], "hcr": ["X", "X", "X"], "ff": [0.5, 0.5, 0.5],
                      "conflict_time_pct": [1.0, 3.0, 8.0]})
    c = condition_curve(t).set_index("group")["conflict_time_pct"]
    assert c.to_dict() == {"all": 4.0, "a": 2.0, "b": 8.0}
