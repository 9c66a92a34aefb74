"""Cronbach's alpha against its formula."""

import math

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from pipeline.stats.reliability import cronbach_alpha


def test_cronbach_alpha_by_hand_complete_rows_only():
    # Complete rows (1, 2, 1), (2, 2, 3), (3, 3, 3); the fourth row has a missing item.
    # item variances (n - 1): q1 [1,2,3] -> 1; q2 [2,2,3] -> 1/3; q3 [1,3,3] -> 4/3; sum = 8/3
    # sum scores 4, 7, 9 -> variance 19/3
    # alpha = k/(k-1) (1 - (8/3) / (19/3)) = 3/2 * 11/19 = 33/38
    items = pd.DataFrame({"q1": [1, 2, 3, 4], "q2": [2, 2, 3, 5], "q3": [1, 3, 3, np.nan]})
    res = cronbach_alpha(items)
    assert res["alpha"] == pytest.approx(33 / 38, rel=1e-12)
    assert (res["n"], res["n_excluded"], res["k"]) == (3, 1, 3)
    assert res["ci_low"] < res["alpha"] < res["ci_high"]
    # Feldt et al. (1987): (1 - alpha_hat) / (1 - alpha) ~ F(n - 1, (n - 1)(k - 1)); n = 3, k = 3 -> F(2, 4).
    # 95 %: ci = 1 - (1 - alpha) F_{.025 / .975 upper}; pingouin rounds the bounds to 3 decimals.
    low = 1 - (5 / 38) * stats.f.isf(0.025, 2, 4)
    high = 1 - (5 / 38) * stats.f.isf(0.975, 2, 4)
    assert (res["ci_low"], res["ci_high"]) == pytest.approx((low, high), abs=5e-4)


def test_cronbach_alpha_equals_the_formula_on_likert_items():
    rng = np.random.default_rng(5)
    latent = rng.normal(size=40)
    items = pd.DataFrame({f"q{i}": np.clip(np.round(latent + rng.normal(scale=0.8, size=40)), -2, 2) for i in range(5)})
    x = items.to_numpy()
    k = x.shape[1]
    formula = k / (k - 1) * (1 - x.var(axis=0, ddof=1).sum() / x.sum(axis=1).var(ddof=1))
    assert cronbach_alpha(items)["alpha"] == pytest.approx(formula, rel=1e-12)


def test_cronbach_alpha_degenerate_is_nan_with_a_note():
    constant = pd.DataFrame({"q1": [1, 1, 1], "q2": [0, 0, 0]})
    res = cronbach_alpha(constant)
    assert math.isnan(res["alpha"]) and "does not vary" in res["note"]
    lonely = pd.DataFrame({"q1": [1, np.nan], "q2": [0, 1]})
    res = cronbach_alpha(lonely)
    assert math.isnan(res["alpha"]) and res["n"] == 1 and res["n_excluded"] == 1
