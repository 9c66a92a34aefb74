"""APA text of ANOVA effects, contrasts, chi-square and H tests: exact strings."""

import numpy as np
import pytest

from pipeline.stats.anova import mixed_anova
from pipeline.stats.apa import apa_anova_row, apa_chi2, apa_f, apa_h, apa_t, apa_z, format_df, format_p
from tests.stats._fixtures import afex_table, design_data


@pytest.fixture(scope="module")
def mixed_4x2():
    return mixed_anova(design_data("mixed_4x2"), "y", "subject", ["hcr", "ff"], "group").set_index("effect")


def test_gg_corrected_effect_quotes_corrected_df_and_p(mixed_4x2):
    # afex: eps_gg = 0.43330 -> df 1.2999, 18.198; p_gg = 0.53405; pes = 0.03477 (mixed_4x2_afex.csv)
    assert mixed_4x2.loc["hcr", "correction"] == "gg"
    assert mixed_4x2.loc["hcr", "apa"] == "F(1.30, 18.20) = 0.50, p = .534, ηp² = .03"
    assert mixed_4x2.loc["group:hcr:ff", "apa"] == "F(1.50, 21.01) = 1.99, p = .169, ηp² = .12"
    ref = afex_table("mixed_4x2").set_index("effect").loc["hcr"]
    assert f"{ref.eps_gg * ref.df1:.2f}, {ref.eps_gg * ref.df2:.2f}" == "1.30, 18.20"
    assert f"{ref.p_gg:.3f}" == "0.534"


def test_uncorrected_effects_have_integer_df(mixed_4x2):
    assert mixed_4x2.loc["ff", "apa"] == "F(1, 14) = 7.65, p = .015, ηp² = .35"
    assert mixed_4x2.loc["group", "apa"] == "F(1, 14) = 0.62, p = .446, ηp² = .04"
    # 3-level effect where Mauchly is not significant: uncorrected df 2, 30
    table = mixed_anova(design_data("between3_within3"), "y", "subject", ["phase"], "group").set_index("effect")
    assert table.loc["phase", "correction"] == "none"
    assert table.loc["phase", "apa"] == "F(2, 30) = 5.22, p = .011, ηp² = .26"


def test_hf_row_and_issue_example():
    row = dict(F=62.9412, df1=3, df2=90, p=5.03e-22, pes=0.6774, correction="gg",
               df1_gg=1.7504, df2_gg=52.5113, p_gg=2.1e-14, eps_hf=0.6, p_hf=0.0004)
    assert apa_anova_row(row) == "F(1.75, 52.51) = 62.94, p < .001, ηp² = .68"
    assert apa_anova_row({**row, "correction": "hf"}) == "F(1.80, 54) = 62.94, p < .001, ηp² = .68"
    assert apa_anova_row({**row, "correction": "none"}) == "F(3, 90) = 62.94, p < .001, ηp² = .68"


@pytest.mark.parametrize("p, text", [
    (0.04355, "p = .044"), (0.05, "p = .050"), (0.0010004, "p = .001"), (0.00096, "p < .001"),
    (0.000999, "p < .001"), (5e-22, "p < .001"), (0.9994, "p = .999"), (0.99951, "p > .999"), (1.0, "p > .999"),
])
def test_p_values(p, text):
    assert format_p(p) == text


def test_df_formatting():
    assert [format_df(v) for v in (30, 30.0, 2.0000000001, 52.5113, 1.005)] == ["30", "30", "2", "52.51", "1.00"]


def test_t_chi2_h_z_texts():
    assert apa_t(2.1034, 30, 0.0439) == "t(30) = 2.10, p = .044"
    assert apa_t(-3.456, 14, 0.00385) == "t(14) = -3.46, p = .004"
    assert apa_h(5.9915, 2, 0.04999) == "H(2) = 5.99, p = .050"
    assert apa_chi2(12.3456, 3, 0.0063) == "χ²(3) = 12.35, p = .006"
    assert apa_z(-2.5412, 0.01105) == "z = -2.54, p = .011"
    assert apa_f(4.3, 1, 30, 0.0467) == "F(1, 30) = 4.30, p = .047"


def test_untested_statistic_gives_empty_text():
    assert apa_f(np.nan, 1, 14, np.nan, np.nan) == ""
    assert apa_t(np.nan, 14, np.nan) == "" and apa_h(np.nan, 2, np.nan) == ""
