"""Kruskal-Wallis, Friedman and Kendall's W: hand computations and pingouin as reference."""

import math

import numpy as np
import pandas as pd
import pingouin
import pytest

from pipeline.stats.nonparametric import friedman, kruskal_wallis, significance_mark


def _chi2_sf_df1(x):
    # chi-squared survival function, 1 df, in closed form: P(Z^2 > x) = erfc(sqrt(x / 2)).
    return math.erfc(math.sqrt(x / 2))


def _chi2_sf_df3(x):
    # 3 df in closed form: erfc(sqrt(x/2)) + sqrt(2x/pi) exp(-x/2).
    return math.erfc(math.sqrt(x / 2)) + math.sqrt(2 * x / math.pi) * math.exp(-x / 2)


@pytest.mark.parametrize(
    ("p", "mark"),
    [(0.0, "**"), (0.0099, "**"), (0.01, "*"), (0.03, "*"), (0.05, "*"), (0.0501, "-"), (0.9, "-"), (float("nan"), "-")],
)
def test_significance_mark_thesis_boundaries(p, mark):
    # '**' p < .01, '*' .01 <= p <= .05 (both bounds inclusive), '-' otherwise.
    assert significance_mark(p) == mark


def test_kruskal_wallis_by_hand_with_ties_and_a_missing_value():
    # a = 1, 2, 2, 4; b = 2, 5, 6 (+ one NaN row, excluded).
    # Pooled ranks: 1 -> 1; the three 2s share ranks 2, 3, 4 -> 3; 4 -> 5; 5 -> 6; 6 -> 7.
    # R_a = 1 + 3 + 3 + 5 = 12 (n_a = 4), R_b = 3 + 6 + 7 = 16 (n_b = 3), N = 7.
    # H0 = 12 / (N (N + 1)) * (R_a^2 / n_a + R_b^2 / n_b) - 3 (N + 1)
    #    = 12 / 56 * (144 / 4 + 256 / 3) - 24 = 1456 / 56 - 24 = 2
    # ties: one group of t = 3 -> C = 1 - (27 - 3) / (343 - 7) = 13 / 14;  H = H0 / C = 28 / 13.
    df = pd.DataFrame({"rating": [1, 2, 2, 4, 2, 5, 6, np.nan], "group": list("aaaabbbb")})
    res = kruskal_wallis(df, dv="rating", between="group").iloc[0]
    h_hand = 28 / 13
    assert res["H"] == pytest.approx(h_hand, rel=1e-12)
    assert res["df"] == 1
    assert res["p"] == pytest.approx(_chi2_sf_df1(h_hand), rel=1e-10)
    assert (res["n_a"], res["n_b"], res["n"], res["n_missing"]) == (4, 3, 7, 1)
    assert res["note"] == ""


def test_kruskal_wallis_matches_pingouin_on_three_groups():
    rng = np.random.default_rng(3)
    df = pd.DataFrame({"v": rng.integers(1, 11, 30).astype(float), "g": np.repeat(["x", "y", "z"], 10)})
    ours = kruskal_wallis(df, dv="v", between="g").iloc[0]
    ref = pingouin.kruskal(df, dv="v", between="g").iloc[0]
    assert ours["H"] == pytest.approx(ref["H"], rel=1e-12)
    assert ours["p"] == pytest.approx(ref["p_unc"], rel=1e-12)
    assert ours["df"] == ref["ddof1"] == 2


def test_kruskal_wallis_empty_group_or_all_ties_is_nan_with_a_note():
    empty = pd.DataFrame({"v": [1.0, 2.0, np.nan], "g": pd.Categorical(["a", "a", "b"], categories=["a", "b"])})
    res = kruskal_wallis(empty, dv="v", between="g").iloc[0]
    assert math.isnan(res["H"]) and res["n_b"] == 0 and "no observation" in res["note"]
    tied = pd.DataFrame({"v": [3.0, 3.0, 3.0], "g": list("aab")})
    res = kruskal_wallis(tied, dv="v", between="g").iloc[0]
    assert math.isnan(res["H"]) and "tied" in res["note"]


def _friedman_example():
    # 5 subjects, 4 levels a..d. s4 lacks a value at c (NaN), s5 lacks the row for d.
    rows = {
        "s1": [1, 2, 3, 4],
        "s2": [2, 1, 4, 3],
        "s3": [1, 1, 3, 2],
        "s4": [5, 4, np.nan, 1],
        "s5": [3, 1, 2, None],
    }
    long = [
        {"subject": s, "hcr": level, "rating": value}
        for s, values in rows.items()
        for level, value in zip("abcd", values)
        if not (s == "s5" and level == "d")
    ]
    return pd.DataFrame(long)


def test_friedman_by_hand_with_ties_and_incomplete_subjects():
    # Complete subjects s1..s3 (n = 3, k = 4); within-subject ranks:
    #   s1: 1, 2, 3, 4;  s2: 2, 1, 4, 3;  s3 (values 1, 1, 3, 2): 1.5, 1.5, 4, 3
    # rank sums R = 4.5, 4.5, 11, 10;  sum R^2 = 20.25 + 20.25 + 121 + 100 = 261.5
    # uncorrected: 12 / (n k (k+1)) * sum R^2 - 3 n (k+1) = 12 / 60 * 261.5 - 45 = 7.3
    # ties: one pair in s3 -> T = 2^3 - 2 = 6; C = 1 - T / (n k (k^2 - 1)) = 1 - 6 / 180 = 29 / 30
    # chi2 = 7.3 / C = 219 / 29;  W = chi2 / (n (k - 1)) = 73 / 87
    res = friedman(_friedman_example(), dv="rating", within="hcr", subject="subject")
    chi2_hand = 219 / 29
    assert res.chi2 == pytest.approx(chi2_hand, rel=1e-12)
    assert res.df == 3
    assert res.p == pytest.approx(_chi2_sf_df3(chi2_hand), rel=1e-10)
    assert res.kendall_w == pytest.approx(73 / 87, rel=1e-12)
    assert res.n == 3
    assert res.n_excluded == 2 and set(res.excluded) == {"s4", "s5"}
    chi2, df, p, w, n = res  # unpacks as the five-tuple of the API
    assert (df, n) == (3, 3)


def test_kendall_w_and_chi2_match_pingouin_friedman():
    rng = np.random.default_rng(11)
    n_subjects, levels = 14, ["R4L4", "R3L5", "R2L1", "Personalised"]
    df = pd.DataFrame({
        "subject": np.repeat(np.arange(n_subjects), len(levels)),
        "hcr": levels * n_subjects,
        # coarse integer ratings: many within-subject ties, so the tie correction matters
        "rating": rng.integers(-2, 3, n_subjects * len(levels)).astype(float),
    })
    df.loc[[5, 22], "rating"] = np.nan  # two incomplete subjects, dropped listwise by both
    ours = friedman(df, dv="rating", within="hcr", subject="subject")
    ref = pingouin.friedman(df, dv="rating", within="hcr", subject="subject").iloc[0]
    assert ours.kendall_w == pytest.approx(ref["W"], rel=1e-12)
    assert ours.chi2 == pytest.approx(ref["Q"], rel=1e-12)
    assert ours.p == pytest.approx(ref["p_unc"], rel=1e-12)
    assert ours.n == n_subjects - 2 and ours.n_excluded == 2


def test_friedman_degenerate_cases_are_nan_with_a_note():
    one = _friedman_example()
    one = one[one["subject"] == "s1"]
    res = friedman(one, dv="rating", within="hcr", subject="subject")
    assert res.n == 1 and math.isnan(res.chi2) and "at least 2" in res.note
    flat = pd.DataFrame({"subject": np.repeat([1, 2], 3), "hcr": list("abcabc"), "rating": [2.0] * 6})
    res = friedman(flat, dv="rating", within="hcr", subject="subject")
    assert math.isnan(res.kendall_w) and "same value" in res.note


def test_friedman_rejects_duplicated_subject_level_rows():
    df = _friedman_example()
    df = pd.concat([df, df.iloc[[0]]])
    with pytest.raises(ValueError, match="more than one row"):
        friedman(df, dv="rating", within="hcr", subject="subject")


# ---- follow-ups against base R (tests/fixtures/anova/make_fixtures.R) -----------------------------
def _fixture(name, **kwargs):
    from tests.stats._fixtures import FIXTURES

    return pd.read_csv(FIXTURES / f"{name}.csv", **kwargs)


def test_pairwise_wilcoxon_matches_r_wilcox_test():
    from pipeline.stats.nonparametric import pairwise_wilcoxon
    from scipy.special import ndtri

    data = _fixture("nonparametric_paired_data")
    ref = _fixture("nonparametric_wilcoxon")
    ours = pairwise_wilcoxon(data, dv="rating", within="level", subject="subject")
    assert ours[["level_a", "level_b"]].values.tolist() == ref[["level_a", "level_b"]].values.tolist()
    assert ours["n"].tolist() == ref["n"].tolist()  # zero differences dropped, as R
    np.testing.assert_allclose(ours["V"], ref["V"], rtol=1e-12)
    np.testing.assert_allclose(ours["p"], ref["p"], rtol=1e-6)
    np.testing.assert_allclose(ours["p_adj"], ref["p_holm"], rtol=1e-6)
    # |z| is the normal quantile of R's p; sign: V above its mean n(n+1)/4 <=> a tends to exceed b
    np.testing.assert_allclose(ours["z"].abs(), -ndtri(ref["p"] / 2), rtol=1e-6)
    assert (np.sign(ours["z"]) == np.sign(ref["V"] - ref["n"] * (ref["n"] + 1) / 4)).all()
    assert (ours["n_excluded"] == 0).all()


def test_pairwise_wilcoxon_uses_the_friedman_subjects_and_nan_for_all_zero_differences():
    from pipeline.stats.nonparametric import pairwise_wilcoxon

    data = _fixture("nonparametric_paired_data")
    dropped = data[~((data.subject == "P03") & (data.level == "R2L1"))]
    ours = pairwise_wilcoxon(dropped, dv="rating", within="level", subject="subject")
    assert (ours["n_excluded"] == 1).all()
    same = data.assign(rating=1)
    res = pairwise_wilcoxon(same, dv="rating", within="level", subject="subject")
    assert res[["V", "z", "p", "p_adj"]].isna().all().all() and (res["n"] == 0).all()


def test_dunn_matches_base_r_formula_and_kruskal_wallis():
    from pipeline.stats.nonparametric import dunn_test

    data = _fixture("nonparametric_groups_data")
    ref = _fixture("nonparametric_dunn")
    ours = dunn_test(data, dv="rating", between="group")
    assert ours[["level_a", "level_b"]].values.tolist() == ref[["level_a", "level_b"]].values.tolist()
    np.testing.assert_allclose(ours["z"], ref["z"], rtol=1e-6)
    np.testing.assert_allclose(ours["p"], ref["p"], rtol=1e-6)
    np.testing.assert_allclose(ours["p_adj"], ref["p_holm"], rtol=1e-6)
    assert ours[["n_a", "n_b"]].values.tolist() == [[6, 8], [6, 7], [8, 7]]
    kw = kruskal_wallis(data, dv="rating", between="group").iloc[0]
    np.testing.assert_allclose([kw.H, kw.p], [ref.kruskal_H[0], ref.kruskal_p[0]], rtol=1e-6)


def test_dunn_by_hand_without_ties():
    from pipeline.stats.nonparametric import dunn_test

    data = pd.DataFrame({"rating": [1.0, 2, 3, 4, 5, 6], "group": list("aabbcc")})
    ours = dunn_test(data, dv="rating", between="group", padjust="none")
    # ranks = values; mean ranks 1.5, 3.5, 5.5; variance N(N+1)/12 = 3.5; SE = sqrt(3.5 * (1/2 + 1/2))
    np.testing.assert_allclose(ours["z"], [-2 / np.sqrt(3.5), -4 / np.sqrt(3.5), -2 / np.sqrt(3.5)], rtol=1e-12)
    np.testing.assert_array_equal(ours["p"], ours["p_adj"])


def test_correct_family_holm_over_kruskal_tests_matches_r():
    from pipeline.stats.nonparametric import correct_family

    ref = _fixture("nonparametric_padjust")
    table = pd.DataFrame({"measure": [f"m{i}" for i in range(len(ref))], "p": ref["p"]})
    np.testing.assert_allclose(correct_family(table)["p_holm"], ref["holm"], rtol=1e-12, equal_nan=True)
    bonf = correct_family(table, method="bonferroni", out="p_bonf")
    np.testing.assert_allclose(bonf["p_bonf"], ref["bonferroni"], rtol=1e-12, equal_nan=True)
    # two families: each adjusted on its own
    table["direction"] = ["left", "right"] * 3 + ["left"]
    by = correct_family(table, by="direction")
    for direction in ["left", "right"]:
        rows = table.direction == direction
        np.testing.assert_allclose(by.loc[rows, "p_holm"], correct_family(table[rows])["p_holm"], equal_nan=True)
