"""mixed_anova against R afex::aov_ez (Type III) on the fixture designs."""

import numpy as np
import pytest

from pipeline.stats.anova import RESULT_COLUMNS, mixed_anova
from tests.stats._fixtures import DESIGNS, afex_table, design_data

pytestmark = pytest.mark.r  # reference values made with R (tests/fixtures/anova/make_fixtures.R)

RTOL = 1e-6
COMPARED = ["ss", "ss_error", "df1", "df2", "F", "p", "pes", "ges",
            "mauchly_w", "mauchly_p", "eps_gg", "p_gg", "eps_hf", "p_hf"]


def _compare(ours, ref, column):
    expected = ref[column].to_numpy(float)
    if column == "eps_hf":
        expected = np.minimum(expected, 1.0)  # car reports HF eps > 1 but uses min(1, eps) for p
    got = ours[column].to_numpy(float)
    has_ref = ~np.isnan(expected)
    np.testing.assert_allclose(got[has_ref], expected[has_ref], rtol=RTOL, atol=0, err_msg=column)


@pytest.mark.parametrize("design", DESIGNS)
def test_matches_afex(design):
    within, between = DESIGNS[design]
    ref = afex_table(design)
    ours = mixed_anova(design_data(design), "y", "subject", within, between)
    assert list(ours.columns) == RESULT_COLUMNS
    assert list(ours["effect"]) == list(ref["effect"])  # afex's names and order
    for column in COMPARED:
        _compare(ours, ref, column)


@pytest.mark.parametrize("design", DESIGNS)
def test_sphericity_columns_where_afex_has_none(design):
    within, between = DESIGNS[design]
    ref = afex_table(design)
    ours = mixed_anova(design_data(design), "y", "subject", within, between)
    no_test = ref["eps_gg"].isna().to_numpy()
    is_between = ~ours["effect"].str.split(":").map(lambda names: bool(set(names) & set(within))).to_numpy()
    one_df_within = no_test & ~is_between
    # between effects: no sphericity at all; 1-df within effects: eps = 1, corrected = uncorrected
    assert ours.loc[is_between, ["mauchly_w", "mauchly_p", "eps_gg", "p_gg", "eps_hf", "p_hf"]].isna().all().all()
    assert ours.loc[no_test, ["mauchly_w", "mauchly_p"]].isna().all().all()
    assert (ours.loc[one_df_within, ["eps_gg", "eps_hf"]] == 1.0).all().all()
    np.testing.assert_array_equal(ours.loc[one_df_within, "p_gg"], ours.loc[one_df_within, "p"])
    np.testing.assert_array_equal(ours.loc[one_df_within, "df2_gg"], ours.loc[one_df_within, "df2"])


def test_fixture_has_significant_mauchly_and_auto_applies_gg_exactly_there():
    ref = afex_table("mixed_4x2")
    ours = mixed_anova(design_data("mixed_4x2"), "y", "subject", ["hcr", "ff"], "group")
    significant = (ref["mauchly_p"] < 0.05).to_numpy()
    assert significant.sum() == 4  # hcr, group:hcr, hcr:ff, group:hcr:ff
    assert list(ours["correction"]) == ["gg" if s else "none" for s in significant]


def test_corrected_df_are_epsilon_times_df():
    ours = mixed_anova(design_data("within_4x2"), "y", "subject", ["hcr", "ff"])
    np.testing.assert_allclose(ours["df1_gg"], ours["eps_gg"] * ours["df1"], rtol=1e-15)
    np.testing.assert_allclose(ours["df2_gg"], ours["eps_gg"] * ours["df2"], rtol=1e-15)
