"""reports/metrics.json and reports/plots/ (pipeline.report.metrics) on hand-made tables."""

import math

import pandas as pd
import pytest

from pipeline.report.metrics import anova_main_effects, condition_curve, ff_change


def test_ff_change_takes_the_objective_stage_table_nested_by_measure_direction_phase_group():
    t = pd.DataFrame({"measure": ["m", "m", "m"], "direction": ["left", "left", "right"], "phase": ["curve"] * 3,
                      "group": ["a", "all", "all"], "change_pct": [-60.0, -50.0, math.nan]})
    assert ff_change(t) == {"m": {"left": {"curve": {"a": -60.0, "all": -50.0}}, "right": {"curve": {"all": None}}}}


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
