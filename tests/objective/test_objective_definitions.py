"""Comparison of conflict definitions, by hand."""

import pandas as pd
import pytest

from pipeline.objective.definitions import compare_definitions


def conflicts():
    rows = []
    # conflict time per (definition, hcr): thesis ranks R2L1 worst, feedback ranks R4L4 worst
    values = {("thesis", "R4L4"): [10, 20], ("thesis", "R2L1"): [30, 50],
              ("feedback", "R4L4"): [40, 40], ("feedback", "R2L1"): [5, 15]}
    for (name, hcr), (v1, v2) in values.items():
        for p, v in (("1", v1), ("2", v2)):
            for direction in ("left", "right"):
                for phase in ("prepositioning", "curve"):
                    for trial, extra in ((1, 0.0), (2, 0.0), (3, 100.0)):  # median over 3 curves ignores the 100
                        rows.append(dict(participant=p, day=2, training=False, complete=True, hcr=hcr, ff=0.5, trial=trial,
                                         direction=direction, phase=phase, conflict_definition=name,
                                         conflict_time_pct=v + extra, conflict_torque_nm=1.0))
    rows.append(dict(rows[0], training=True, conflict_time_pct=1000.0))  # training never counts
    return pd.DataFrame(rows)


def test_ranking_by_hand():
    t = compare_definitions(conflicts(), factors=["hcr", "ff"]).set_index(["conflict_definition", "hcr"])
    assert t.loc[("thesis", "R2L1"), "conflict_time_pct"] == pytest.approx(40.0)  # mean of medians 30, 50
    assert t.loc[("thesis", "R4L4"), "conflict_time_pct"] == pytest.approx(15.0)
    assert t.loc[("feedback", "R4L4"), "conflict_time_pct"] == pytest.approx(40.0)
    assert t.loc[("thesis", "R2L1"), "rank"] == 1 and t.loc[("feedback", "R4L4"), "rank"] == 1
    assert t.loc[("thesis", "R4L4"), "worst_condition"] == "R2L1-0.5"
    assert t.loc[("feedback", "R2L1"), "worst_condition"] == "R4L4-0.5"
    # two conditions in opposite order: Spearman rho = -1; the thesis with itself: +1
    assert t.loc[("feedback", "R2L1"), "spearman_rho_vs_thesis"] == pytest.approx(-1.0)
    assert t.loc[("thesis", "R2L1"), "spearman_rho_vs_thesis"] == pytest.approx(1.0)
    assert (t["n_participants"] == 2).all()


def test_mean_aggregation_counts_every_curve():
    t = compare_definitions(conflicts(), how="mean", factors=["hcr", "ff"]).set_index(["conflict_definition", "hcr"])
    # mean over the 3 curves adds 100 / 3
    assert t.loc[("thesis", "R4L4"), "conflict_time_pct"] == pytest.approx(15.0 + 100 / 3)


def test_other_factor_names_and_three_factors():
    """The conditions are the cells of the factors given, whatever their names; the worst
    condition's text joins the levels in factor order."""
    base = conflicts()
    data = base.rename(columns={"hcr": "reference", "ff": "gain"}).assign(reference=lambda d: d["reference"].map(
        {"R4L4": "inner", "R2L1": "outer"}))
    # a third factor: at 'off' every conflict time doubles, so 'off' ranks above 'on' everywhere
    data = pd.concat([data.assign(visibility="on"), data.assign(visibility="off",
                                                                   conflict_time_pct=data["conflict_time_pct"] * 2)])
    t = compare_definitions(data, factors=["reference", "gain", "visibility"])
    assert list(t.columns[:4]) == ["conflict_definition", "reference", "gain", "visibility"]
    assert "hcr" not in t and "ff" not in t
    thesis = t[t["conflict_definition"] == "thesis"].set_index(["reference", "visibility"])
    assert thesis.loc[("outer", "off"), "conflict_time_pct"] == pytest.approx(80.0)  # 2 x mean of medians 30, 50
    assert thesis.loc[("outer", "off"), "rank"] == 1 and thesis.loc[("inner", "on"), "rank"] == 4
    assert set(thesis["worst_condition"]) == {"outer-0.5-off"}
