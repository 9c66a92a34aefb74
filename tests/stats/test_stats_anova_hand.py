"""mixed_anova against closed forms, scipy / statsmodels equivalences and properties."""

import numpy as np
import pandas as pd
import pytest
import statsmodels.formula.api as smf
from scipy import stats

from pipeline.stats.anova import helmert_orthonormal, mixed_anova, term_contrasts, within_terms
from tests.stats._fixtures import design_data


def _long(values, levels, subjects=None, groups=None, factor="ff"):
    """Long table from a subjects x levels array (one within factor)."""
    values = np.asarray(values, float)
    n, k = values.shape
    subjects = list(range(1, n + 1)) if subjects is None else subjects
    table = pd.DataFrame({"subject": np.repeat(subjects, k), factor: np.tile(levels, n), "y": values.ravel()})
    if groups is not None:
        table["group"] = np.repeat(groups, k)
    return table


def test_two_levels_three_subjects_is_the_paired_t_test_squared():
    low, high = np.array([1.0, 2.0, 3.0]), np.array([2.0, 4.5, 4.0])
    result = mixed_anova(_long(np.column_stack([low, high]), ["low", "high"]), "y", "subject", "ff").iloc[0]
    t = stats.ttest_rel(high, low)
    diff = high - low  # 1, 2.5, 1: mean 1.5, sum of squared deviations 1.5
    assert result["effect"] == "ff"
    assert (result["df1"], result["df2"]) == (1, 2)
    assert result["F"] == pytest.approx(t.statistic**2, rel=1e-12)
    assert result["F"] == pytest.approx(9.0, rel=1e-12)  # t = 1.5 / (sqrt(0.75) / sqrt(3)) = 3
    assert result["p"] == pytest.approx(t.pvalue, rel=1e-12)
    assert result["ss"] == pytest.approx(3 * diff.mean() ** 2 / 2, rel=1e-12)  # n mean(d)^2 / 2 = 3.375
    assert result["ss_error"] == pytest.approx(np.sum((diff - diff.mean()) ** 2) / 2, rel=1e-12)  # 0.75
    assert result["pes"] == pytest.approx(3.375 / (3.375 + 0.75), rel=1e-12)
    assert result["correction"] == "none"


def test_between_effect_is_one_way_anova_of_subject_means():
    data = design_data("between3_within3")
    result = mixed_anova(data, "y", "subject", "phase", "group").set_index("effect").loc["group"]
    means = data.groupby(["group", "subject"])["y"].mean()
    samples = [g.to_numpy() for _, g in means.groupby(level="group")]
    reference = stats.f_oneway(*samples)
    assert result["F"] == pytest.approx(reference.statistic, rel=1e-10)
    assert result["p"] == pytest.approx(reference.pvalue, rel=1e-10)
    # SS in cell units: K times the between-group SS of the subject means
    ss_means = sum(len(s) * (s.mean() - means.mean()) ** 2 for s in samples)
    assert result["ss"] == pytest.approx(3 * ss_means, rel=1e-10)


def test_two_level_within_with_unequal_groups_is_a_regression_on_the_differences():
    rng = np.random.default_rng(3)
    groups = ["A"] * 5 + ["B"] * 3 + ["C"] * 4
    values = rng.normal(size=(12, 2)) + np.array([0.0, 0.8])
    result = mixed_anova(_long(values, ["low", "high"], groups=groups), "y", "subject", "ff", "group")
    result = result.set_index("effect")
    diff = pd.DataFrame({"d": values[:, 0] - values[:, 1], "group": groups})
    fit = smf.ols("d ~ C(group, Sum)", data=diff).fit()
    # Type III within effect: intercept (unweighted mean of group means) of the differences
    assert result.loc["ff", "F"] == pytest.approx(fit.tvalues["Intercept"] ** 2, rel=1e-10)
    assert result.loc["ff", "p"] == pytest.approx(fit.pvalues["Intercept"], rel=1e-10)
    interaction = stats.f_oneway(*[diff.d[diff.group == g] for g in "ABC"])
    assert result.loc["group:ff", "F"] == pytest.approx(interaction.statistic, rel=1e-10)
    assert result.loc["group:ff", "p"] == pytest.approx(interaction.pvalue, rel=1e-10)


def _with_residual_contrasts(residuals):
    """Subjects x 3 cells whose contrast scores have the given residuals (d = 2)."""
    residuals = np.asarray(residuals, float)
    return 10 + np.array([0.0, 1.0, 2.0]) + residuals @ helmert_orthonormal(3).T


def test_exactly_spherical_data_give_w_one_and_epsilon_one():
    # orthogonal, zero-mean, equal-norm residual columns: the error SSCP is 4 * I
    values = _with_residual_contrasts([[1, 1], [-1, 1], [1, -1], [-1, -1]])
    result = mixed_anova(_long(values, ["a", "b", "c"], factor="phase"), "y", "subject", "phase").iloc[0]
    assert result["mauchly_w"] == pytest.approx(1.0, rel=1e-12)
    assert result["mauchly_p"] == pytest.approx(1.0, rel=1e-12)
    assert result["eps_gg"] == pytest.approx(1.0, rel=1e-12)
    assert result["eps_hf"] == 1.0  # Lecoutre gives (4 * 2 - 2) / (2 * (3 - 2)) = 3, capped at 1
    assert result["p_gg"] == pytest.approx(result["p"], rel=1e-12)


def test_rank_one_error_gives_lower_bound_epsilon():
    values = _with_residual_contrasts([[1, 0], [-1, 0], [2, 0], [-2, 0]])
    result = mixed_anova(_long(values, ["a", "b", "c"], factor="phase"), "y", "subject", "phase").iloc[0]
    assert result["eps_gg"] == pytest.approx(0.5, rel=1e-12)  # 1 / d
    assert result["mauchly_w"] == pytest.approx(0.0, abs=1e-12)
    assert result["mauchly_p"] == pytest.approx(0.0, abs=1e-12)
    assert result["correction"] == "gg"


def test_results_do_not_depend_on_row_or_level_order():
    data = design_data("mixed_4x2")
    reference = mixed_anova(data, "y", "subject", ["hcr", "ff"], "group")
    shuffled = data.sample(frac=1.0, random_state=1).reset_index(drop=True)
    order = ["HCR3", "HCR1", "HCR4", "HCR2"]
    shuffled["hcr"] = pd.Categorical(shuffled["hcr"], categories=order)
    result = mixed_anova(shuffled, "y", "subject", ["hcr", "ff"], "group")
    numeric = reference.columns.drop(["effect", "correction", "apa", "note"])
    assert list(result["apa"]) == list(reference["apa"])
    np.testing.assert_allclose(result[numeric].to_numpy(float), reference[numeric].to_numpy(float),
                               rtol=1e-10, equal_nan=True)


def test_epsilon_bounds_and_hf_not_below_gg_on_fixtures():
    for name, within, n_error in [("mixed_4x2", ["hcr", "ff"], 16 - 2), ("mixed_2x3x2", ["a", "b", "c"], 11 - 2)]:
        result = mixed_anova(design_data(name), "y", "subject", within, "group").dropna(subset=["mauchly_w"])
        term_df = result["df2"] / n_error  # df2 = d (N - G)
        assert (result["eps_gg"] >= 1 / term_df - 1e-12).all()  # Box's lower bound
        assert (result["eps_gg"] <= 1 + 1e-12).all()
        assert (result["eps_hf"] >= result["eps_gg"] - 1e-12).all()
        assert (result["eps_hf"] <= 1).all()


def test_contrasts_are_orthonormal_and_orthogonal_to_the_mean():
    counts = [4, 2, 3]
    blocks = [term_contrasts(counts, term) for term in [(), *within_terms(3)]]
    full = np.hstack(blocks)
    np.testing.assert_allclose(full.T @ full, np.eye(24), atol=1e-12)  # a complete orthonormal basis
    assert [b.shape[1] for b in blocks] == [1, 3, 1, 2, 3, 6, 2, 6]


def test_within_terms_follow_r_terms_order():
    names = [":".join("abcd"[i] for i in t) for t in within_terms(4)]
    assert names[4:10] == ["a:b", "a:c", "b:c", "a:d", "b:d", "c:d"]  # attr(terms(~a*b*c*d), "term.labels")
    assert names[10:] == ["a:b:c", "a:b:d", "a:c:d", "b:c:d", "a:b:c:d"]


@pytest.mark.parametrize("policy", ["none", "gg", "hf"])
def test_forced_correction_applies_to_multi_df_within_effects_only(policy):
    result = mixed_anova(design_data("mixed_4x2"), "y", "subject", ["hcr", "ff"], "group", correction=policy)
    multi_df_within = result["mauchly_w"].notna()
    assert (result.loc[multi_df_within, "correction"] == policy).all()
    assert (result.loc[~multi_df_within, "correction"] == "none").all()


def test_auto_policy_follows_alpha():
    data = design_data("mixed_4x2")
    result = mixed_anova(data, "y", "subject", ["hcr", "ff"], "group", alpha=1e-4)
    expected = np.where(result["mauchly_p"] < 1e-4, "gg", "none")
    assert list(result["correction"]) == list(expected)
    assert list(expected).count("gg") == 2  # only hcr and group:hcr (Mauchly p = 1.2e-5)
