"""The thesis's real questionnaire data (data/raw/questionnaires.csv, see data/raw/README.md)."""

import math

import numpy as np
import pandas as pd
import pingouin
import pytest

from pipeline.subjective import analysis
from pipeline.subjective.config import Config
from pipeline.subjective.questionnaire import read_questionnaires, score_van_der_laan

from ._data import DEMO_DESIGN, REAL_DATA

CFG = Config()
DESIGN = DEMO_DESIGN


@pytest.fixture(scope="module")
def scored():
    return score_van_der_laan(read_questionnaires(REAL_DATA, DESIGN), CFG)


@pytest.fixture(scope="module")
def raw():
    # read independently of the pipeline's reader: plain pandas, empty cell -> NaN
    return pd.read_csv(REAL_DATA)


def _at(scored, participant, hcr, ff):
    rows = scored[(scored["participant"] == participant) & (scored["hcr"] == hcr) & (scored["ff"] == ff)]
    assert len(rows) == 1
    return rows.iloc[0]


# Participant 4 (curve cutter), items q1..q9 as in the CSV, scored by hand:
#   usefulness = (q1 + q3 + q5 + q7 + q9) / 5, satisfaction = (q2 + q4 + q6 + q8) / 4
PARTICIPANT_4 = [
    # hcr, ff, q1..q9, usefulness, satisfaction
    ("R4L4", 0.92, (1, 1, 1, 1, 1, 1, 1, 1, 0), (1 + 1 + 1 + 1 + 0) / 5, (1 + 1 + 1 + 1) / 4),
    ("R4L4", 0.5, (1, 1, 1, 1, 1, 1, 1, 1, 0), 4 / 5, 4 / 4),
    ("R3L5", 0.92, (1, 0, 1, 1, 1, 0, 1, 0, 1), (1 + 1 + 1 + 1 + 1) / 5, (0 + 1 + 0 + 0) / 4),
    ("R3L5", 0.5, (1, 1, 1, 1, 1, 2, 1, 1, -1), (1 + 1 + 1 + 1 - 1) / 5, (1 + 1 + 2 + 1) / 4),
    ("R2L1", 0.92, (0, -1, -1, -1, 0, 0, 1, 0, 1), (0 - 1 + 0 + 1 + 1) / 5, (-1 - 1 + 0 + 0) / 4),
    ("R2L1", 0.5, (0, 0, 0, 0, 0, -1, 1, 0, 1), (0 + 0 + 0 + 1 + 1) / 5, (0 + 0 - 1 + 0) / 4),
    ("Personalised", 0.92, (2, 1, 1, 1, 2, 1, 1, 1, 0), (2 + 1 + 2 + 1 + 0) / 5, (1 + 1 + 1 + 1) / 4),
    ("Personalised", 0.5, (2, 2, 1, 2, 1, 2, 1, 1, -1), (2 + 1 + 1 + 1 - 1) / 5, (2 + 2 + 2 + 1) / 4),
]


@pytest.mark.parametrize(("hcr", "ff", "items", "usefulness", "satisfaction"), PARTICIPANT_4)
def test_scoring_of_participant_4_by_hand(scored, hcr, ff, items, usefulness, satisfaction):
    row = _at(scored, 4, hcr, ff)
    assert tuple(row[[f"q{i}" for i in range(1, 10)]].astype(int)) == items
    assert row["usefulness"] == pytest.approx(usefulness, abs=1e-12)
    assert row["satisfaction"] == pytest.approx(satisfaction, abs=1e-12)


def test_incomplete_item_set_gives_no_score(scored):
    # Participant 71, Personalised-0.92: q5 and q9 unknown -> no usefulness;
    # satisfaction items q2, q4, q6, q8 = 1, 1, 1, 2 -> 5/4.
    row = _at(scored, 71, "Personalised", 0.92)
    assert math.isnan(row["usefulness"])
    assert row["satisfaction"] == pytest.approx(5 / 4)


def test_no_score_is_imputed(scored, raw):
    use_missing = raw[["q1", "q3", "q5", "q7", "q9"]].isna().any(axis=1)
    sat_missing = raw[["q2", "q4", "q6", "q8"]].isna().any(axis=1)
    assert scored["usefulness"].isna().sum() == use_missing.sum() == 18
    assert scored["satisfaction"].isna().sum() == sat_missing.sum() == 13
    assert scored["cars"].isna().sum() == raw["cars"].isna().sum() == 8
    # all of them in the R3L5 group (the curve-cutter table is complete)
    assert scored.loc[scored["group"] == "curve_cutters", ["cars", "usefulness", "satisfaction"]].notna().all().all()


def test_descriptives_agree_with_the_van_der_laan_means_the_thesis_quotes(scored):
    # The thesis's results section on the Van der Laan scores quotes, for the curve cutters,
    # R2L1-0.92 satisfaction 0.56 and usefulness 0.85 and Personalised-0.5 satisfaction 1.03,
    # and for the R3L5 drivers R2L1-0.92 satisfaction -0.42. Compare the pipeline's
    # descriptives (subjective_descriptives.csv) of the real data with them.
    table = analysis.descriptives(scored, CFG, DESIGN).set_index(["measure", "group", "hcr", "ff"])
    cc = scored[scored["group"] == "curve_cutters"]
    assert cc["participant"].nunique() == 16
    for (measure, group, hcr, ff), quoted, exact in [
        (("satisfaction", "curve_cutters", "R2L1", 0.92), 0.56, 9 / 16),      # 36 quarters / 16
        (("usefulness", "curve_cutters", "R2L1", 0.92), 0.85, 68 / 80),       # 68 fifths / 16
        (("satisfaction", "curve_cutters", "Personalised", 0.5), 1.03, 66 / 64),
    ]:
        row = table.loc[(measure, group, hcr, ff)]
        assert row["n"] == 16 and row["n_missing"] == 0
        assert row["mean"] == pytest.approx(exact, abs=1e-12)
        assert round(row["mean"], 2) == quoted  # complete group: agrees to the quoted digits
    # R3L5, R2L1-0.92 satisfaction: 12 of 16 drivers known (3 not in the file, 1 item set
    # unreadable): mean -4.75 / 12 = -0.396, 0.026 above the quoted -0.42. Not a contradiction:
    # satisfaction is a multiple of 1/4, so a 16-driver mean that rounds to -0.42 has the sum
    # -6.75 (-27/4), which the 4 unknown drivers reach with a sum of -2.0 (mean -0.5).
    row = table.loc[("satisfaction", "R3L5", "R2L1", 0.92)]
    assert (row["n"], row["n_missing"]) == (12, 1)
    assert row["mean"] == pytest.approx(-4.75 / 12, abs=1e-12)
    assert abs(row["mean"] - (-0.42)) == pytest.approx(0.0242, abs=1e-3)
    sums_rounding_to_quote = [k / 4 for k in range(-64, 65) if round(k / 4 / 16, 2) == -0.42]
    assert sums_rounding_to_quote == [-6.75]


def test_curve_cutters_friedman_not_significant(scored, raw):
    # README: curve cutters show no significant differences between conditions (Friedman on
    # CARS, satisfaction and usefulness, at both gains).
    table = analysis.friedman_within(scored, CFG, DESIGN)
    cc = table[table["group"] == "curve_cutters"]
    assert len(cc) == 6
    assert (cc["p"] > 0.05).all() and (cc["sig"] == "-").all()
    assert (cc["n"] == 16).all() and (cc["n_excluded"] == 0).all()
    # reference: pingouin on the independently read table
    ref_data = raw[raw["group"] == "curve_cutters"].assign(
        usefulness=raw[["q1", "q3", "q5", "q7", "q9"]].mean(axis=1),
        satisfaction=raw[["q2", "q4", "q6", "q8"]].mean(axis=1),
    )
    for _, row in cc.iterrows():
        ref = pingouin.friedman(ref_data[ref_data["ff"] == row["ff"]], dv=row["measure"], within="hcr", subject="participant").iloc[0]
        assert row["chi2"] == pytest.approx(ref["Q"], rel=1e-10)
        assert row["kendall_w"] == pytest.approx(ref["W"], rel=1e-10)


def test_kruskal_uses_the_available_values_with_their_n(scored, raw):
    table = analysis.kruskal_between_groups(scored, CFG, DESIGN)
    counts = raw.groupby(["group", "hcr", "ff"])["cars"].count()
    cars = table[table["measure"] == "cars"]
    for _, row in cars.iterrows():
        assert row["n_curve_cutters"] == counts[("curve_cutters", row["hcr"], row["ff"])] == 16
        assert row["n_R3L5"] == counts[("R3L5", row["hcr"], row["ff"])] <= 13
    assert table["H"].notna().all()


def test_r3l5_cells_match_their_provenance(raw):
    prov = pd.read_csv(REAL_DATA.parent / "questionnaires_provenance.csv", dtype={"value": str})
    r3l5 = raw[raw["group"] == "R3L5"].set_index(["participant", "hcr", "ff"])
    assert len(prov) == len(r3l5) * 11  # cars, confidence, q1..q9 of every R3L5 row
    for rec in prov.itertuples():
        cell = r3l5.loc[(rec.participant, rec.hcr, rec.ff), rec.field]
        if rec.status in ("missing", "ambiguous"):
            assert pd.isna(cell)
        else:
            assert str(cell).removesuffix(".0") == rec.value


def test_descriptives_reproduce_numpy_on_one_cell(scored, raw):
    table = analysis.descriptives(scored, CFG, DESIGN)
    row = table[(table["measure"] == "cars") & (table["group"] == "R3L5") & (table["hcr"] == "R2L1") & (table["ff"] == 0.92)].iloc[0]
    values = raw.loc[(raw["group"] == "R3L5") & (raw["hcr"] == "R2L1") & (raw["ff"] == 0.92), "cars"].dropna()
    assert row["n"] == len(values) == 11 and row["n_missing"] == 2
    q1, med, q3 = np.percentile(values, [25, 50, 75])
    assert (row["q1"], row["median"], row["q3"]) == pytest.approx((q1, med, q3))
