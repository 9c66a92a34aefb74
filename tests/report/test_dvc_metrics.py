"""reports/metrics.json and reports/plots/ (pipeline.report.metrics) on hand-made tables."""

import math

import pandas as pd
import pytest

from pipeline.report.metrics import anova_main_effects, condition_curve, ff_change, gain_change


def test_gain_change_takes_the_objective_stage_table_nested_by_measure_direction_phase_group():
    t = pd.DataFrame({"measure": ["m", "m", "m"], "direction": ["left", "left", "right"], "phase": ["curve"] * 3,
                      "group": ["a", "all", "all"], "gain_from": 0.5, "gain_to": 0.92, "change_pct": [-60.0, -50.0, math.nan]})
    want = {"m": {"left": {"curve": {"a": -60.0, "all": -50.0}}, "right": {"curve": {"all": None}}}}
    assert gain_change(t) == want
    assert ff_change(t) == want  # the former name, one release


def test_three_gain_levels_add_the_compared_level():
    t = pd.DataFrame({"measure": "m", "direction": "left", "phase": "curve", "group": ["all", "all"],
                      "gain_from": 0.2, "gain_to": [0.5, 0.8], "change_pct": [-10.0, -25.0]})
    assert gain_change(t) == {"m": {"left": {"curve": {"all": {"0.5": -10.0, "0.8": -25.0}}}}}


def _project(root, design, change=True):
    """A project folder with an ANOVA row, a gain-change table and a condition table."""
    tables = root / "reports/tables"
    tables.mkdir(parents=True)
    pd.DataFrame({"measure": ["m"], "direction": ["left"], "phase": ["curve"], "effect": ["gain"], "F": [4.0], "p": [0.04],
                  "df1": [2], "df2": [20], "correction": ["none"]}).to_csv(tables / "objective_anova.csv", index=False)
    if change:
        pd.DataFrame({"measure": ["conflict_time_pct"], "direction": ["left"], "phase": ["curve"], "group": ["all"],
                      "gain_from": [0.2], "gain_to": [0.8], "mean_from": [10.0], "mean_to": [5.0],
                      "change_pct": [-50.0]}).to_csv(tables / "objective_gain_change.csv", index=False)
    (root / "data/processed").mkdir(parents=True)
    pd.DataFrame({"participant": ["1", "1", "2", "2"], "group": "drivers", "reference": ["inner", "outer"] * 2,
                  "gain": [0.2, 0.8] * 2, "conflict_time_pct": [1.0, 2.0, 3.0, 6.0]}).to_csv(
        root / "data/processed/condition_metrics.csv", index=False)


def test_metrics_file_and_plot_of_a_lab_design(tmp_path):
    import json

    from pipeline.config import parse_params
    from pipeline.report.metrics import write_metrics_and_plots

    design = {"groups": ["drivers"], "within": {"reference": ["inner", "outer"], "gain": [0.2, 0.8]}, "training": [],
              "roles": {"reference": "reference", "gain": "gain"}}
    _project(tmp_path, design)
    write_metrics_and_plots(tmp_path, parse_params({"design": design}), verdicts=[])
    metrics = json.loads((tmp_path / "reports/metrics.json").read_text())
    assert metrics["gain_change_pct"] == {"conflict_time_pct": {"left": {"curve": {"all": -50.0}}}}
    assert metrics["ff_change_pct"] == metrics["gain_change_pct"]  # the former key, one release
    curve = pd.read_csv(tmp_path / "reports/plots/conflict_time_by_condition.csv")
    assert list(curve.columns) == ["condition", "group", "reference", "gain", "conflict_time_pct"]
    got = curve[(curve.group == "all") & (curve.reference == "outer")].conflict_time_pct.item()
    assert got == pytest.approx(4.0)  # mean of 2 and 6
    # without the gain role: no gain change, even with a table left on disk
    no_gain = dict(design, roles={"reference": "reference", "gain": None})
    write_metrics_and_plots(tmp_path, parse_params({"design": no_gain}), verdicts=[])
    metrics = json.loads((tmp_path / "reports/metrics.json").read_text())
    assert "gain_change_pct" not in metrics and "ff_change_pct" not in metrics and "anova" in metrics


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
    c = condition_curve(t, factors=["hcr", "ff"]).set_index("group")["conflict_time_pct"]
    assert c.to_dict() == {"all": 4.0, "a": 2.0, "b": 8.0}
