"""adjust_pvalues against R p.adjust (fixture) and statsmodels multipletests."""

import numpy as np
import pandas as pd
import pytest
from statsmodels.stats.multitest import multipletests

from pipeline.errors import PipelineError
from pipeline.stats.multitest import adjust_pvalues
from tests.stats._fixtures import FIXTURES


@pytest.mark.parametrize("method", ["holm", "bonferroni"])
def test_matches_r_p_adjust_with_na(method):
    ref = pd.read_csv(FIXTURES / "nonparametric_padjust.csv")
    np.testing.assert_allclose(adjust_pvalues(ref["p"], method), ref[method], rtol=1e-12, equal_nan=True)


@pytest.mark.parametrize("method", ["holm", "bonferroni"])
def test_matches_statsmodels_on_random_families(method):
    rng = np.random.default_rng(3)
    for size in (1, 2, 5, 24):
        p = rng.uniform(0, 0.2, size) ** 2
        p[::3] = p[0]  # ties
        np.testing.assert_allclose(adjust_pvalues(p, method), multipletests(p, method=method)[1], rtol=1e-12)


def test_none_and_unknown():
    p = [0.2, np.nan, 0.01]
    np.testing.assert_array_equal(adjust_pvalues(p, "none"), p)
    with pytest.raises(PipelineError, match="unknown p-value adjustment"):
        adjust_pvalues(p, "tukey")
