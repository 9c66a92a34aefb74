"""cell_normality against R (shapiro.test, ks.test D) and a hand-computed Lilliefors statistic."""

import numpy as np
import pandas as pd
import pytest
from scipy import stats
from statsmodels.stats.diagnostic import lilliefors

from pipeline.stats.normality import cell_normality
from tests.stats._fixtures import FIXTURES, design_data

KEYS = ["group", "hcr", "ff"]


@pytest.fixture(scope="module")
def ours():
    return cell_normality(design_data("mixed_4x2"), "y", "subject", ["hcr", "ff"], "group")


def test_one_row_per_cell_in_design_order(ours):
    assert list(ours.columns) == [*KEYS, "n", "mean", "sd", "ks_d", "ks_p", "sw_w", "sw_p"]
    assert len(ours) == 2 * 4 * 2
    assert list(ours[KEYS].iloc[:3].itertuples(index=False, name=None)) == [
        ("G1", "HCR1", "low"), ("G1", "HCR1", "high"), ("G1", "HCR2", "low")]


@pytest.mark.r
def test_matches_r(ours):
    ref = pd.read_csv(FIXTURES / "mixed_4x2_normality.csv")
    merged = ours.merge(ref, on=KEYS, suffixes=("", "_r"), validate="one_to_one")
    assert len(merged) == len(ours)
    assert (merged["n"] == merged["n_r"]).all()
    for column in ["mean", "sd", "ks_d", "sw_w", "sw_p"]:
        np.testing.assert_allclose(merged[column], merged[f"{column}_r"], rtol=1e-6, err_msg=column)


def test_lilliefors_statistic_by_hand_and_p_from_statsmodels(ours):
    data = design_data("mixed_4x2")
    for keys, cell in data.groupby(KEYS):
        x = np.sort(cell["y"].to_numpy())
        n = x.size
        phi = stats.norm.cdf((x - x.mean()) / x.std(ddof=1))
        d_hand = max(np.max(np.arange(1, n + 1) / n - phi), np.max(phi - np.arange(n) / n))
        row = ours.set_index(KEYS).loc[keys]
        assert row["ks_d"] == pytest.approx(d_hand, rel=1e-12)
        assert row["ks_p"] == pytest.approx(lilliefors(cell["y"].to_numpy())[1], rel=1e-12)


def test_too_small_or_constant_cells_are_nan():
    table = pd.DataFrame({"subject": [1, 2, 3] * 2, "ff": ["low"] * 3 + ["high"] * 3,
                          "y": [1.0, 2.0, 4.0, 2.0, 2.0, 2.0]})
    result = cell_normality(table, "y", "subject", "ff").set_index("ff")
    assert np.isnan(result.loc["low", "ks_d"])  # n = 3 < 4
    assert result.loc["low", "sw_w"] == pytest.approx(stats.shapiro([1.0, 2.0, 4.0]).statistic, rel=1e-12)
    assert result.loc["high", ["ks_d", "ks_p", "sw_w", "sw_p"]].isna().all()
    assert result.loc["high", "sd"] == 0.0
