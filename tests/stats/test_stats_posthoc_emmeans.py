"""Pairwise comparisons and marginal means against R emmeans on afex (tests/fixtures/anova/make_fixtures.R)."""

import numpy as np
import pandas as pd
import pytest

from pipeline.stats.posthoc import EMMEANS_COLUMNS, PAIRWISE_COLUMNS, marginal_means, pairwise_contrasts, posthoc
from tests.stats._fixtures import DESIGNS, POSTHOC_DESIGNS, design_data, emmeans_means, emmeans_pairs

pytestmark = pytest.mark.r

KEYS = ["spec", "by", "level_a", "level_b"]


def _specs(reference):
    return list(pd.unique(reference["spec"]))


@pytest.mark.parametrize("adjust", ["holm", "bonferroni", "none"])
@pytest.mark.parametrize("design", POSTHOC_DESIGNS)
def test_pairs_match_emmeans(design, adjust):
    within, between = DESIGNS[design]
    ref = emmeans_pairs(design)
    ref = ref[ref["adjust"] == adjust].reset_index(drop=True)
    ours = pairwise_contrasts(design_data(design), "y", "subject", within, between, specs=_specs(ref), padjust=adjust)
    assert list(ours.columns) == PAIRWISE_COLUMNS
    # same pairs in the same order and direction (level_a - level_b) as emmeans
    pd.testing.assert_frame_equal(ours[KEYS], ref[KEYS])
    for column in ["estimate", "se", "df", "t", "p_adj"]:
        np.testing.assert_allclose(ours[column], ref[column], rtol=1e-6, atol=1e-12, err_msg=f"{design} {column}")
    if adjust == "none":
        np.testing.assert_allclose(ours["p"], ref["p_adj"], rtol=1e-6, err_msg=design)


@pytest.mark.parametrize("design", POSTHOC_DESIGNS)
def test_marginal_means_match_emmeans(design):
    within, between = DESIGNS[design]
    ref = emmeans_means(design)
    ours = marginal_means(design_data(design), "y", "subject", within, between, specs=_specs(ref))
    assert list(ours.columns) == EMMEANS_COLUMNS
    pd.testing.assert_frame_equal(ours[["spec", "by", "level"]], ref[["spec", "by", "level"]])
    for column in ["emmean", "se", "df", "ci_low", "ci_high"]:
        np.testing.assert_allclose(ours[column], ref[column], rtol=1e-6, err_msg=f"{design} {column}")


def test_fixtures_cover_the_required_designs():
    # unequal groups, 3 groups, 3 within factors, numeric levels written without R's X prefix
    counts = {d: design_data(d).drop_duplicates("subject").get("group", pd.Series(dtype=str)).value_counts()
              for d in POSTHOC_DESIGNS}
    assert counts["mixed_4x2"].nunique() > 1 and len(counts["between3_within3"]) == 3
    assert len(DESIGNS["mixed_2x3x2"][0]) == 3
    assert set(emmeans_means("thesis_4x2").query("spec == 'ff'")["level"]) == {"0.5", "0.92"}
    assert "ff=0.92" in set(emmeans_pairs("thesis_4x2")["by"])


def test_issue_formulas_by_hand():
    """The issue's closed forms on mixed_4x2: z_i = c . y_i, pooled s^2 on N - G df."""
    data = design_data("mixed_4x2")
    wide = data.pivot_table(index=["subject", "group"], columns="hcr", values="y", aggfunc="mean").reset_index()
    z = wide["HCR1"] - wide["HCR3"]  # contrast of hcr averaged over ff
    groups = [z[wide.group == g] for g in ["G1", "G2"]]
    n = np.array([len(g) for g in groups])
    s2 = sum(((g - g.mean()) ** 2).sum() for g in groups) / (n.sum() - 2)
    pairs, _ = posthoc(data, "y", "subject", ["hcr", "ff"], "group", specs=["hcr", "hcr|group"])
    main = pairs.query("spec == 'hcr' and level_a == 'HCR1' and level_b == 'HCR3'").iloc[0]
    assert main.estimate == pytest.approx(np.mean([g.mean() for g in groups]), rel=1e-12)
    assert main.se == pytest.approx(np.sqrt(s2 / 4 * (1 / n).sum()), rel=1e-12)
    assert main.df == n.sum() - 2
    at_g2 = pairs.query("spec == 'hcr|group' and by == 'group=G2' and level_a == 'HCR1' and level_b == 'HCR3'").iloc[0]
    assert at_g2.estimate == pytest.approx(groups[1].mean(), rel=1e-12)
    assert at_g2.se == pytest.approx(np.sqrt(s2 / n[1]), rel=1e-12)
    # between contrast: z_i = the subject's mean over all cells, SE = sqrt(s^2 (1/n_a + 1/n_b))
    means = data.groupby("subject").agg(y=("y", "mean"), group=("group", "first"))
    a, b = means.y[means.group == "G1"], means.y[means.group == "G2"]
    s2_between = (((a - a.mean()) ** 2).sum() + ((b - b.mean()) ** 2).sum()) / (len(means) - 2)
    group = pairwise_contrasts(data, "y", "subject", ["hcr", "ff"], "group", specs="group").iloc[0]
    assert group.estimate == pytest.approx(a.mean() - b.mean(), rel=1e-12)
    assert group.se == pytest.approx(np.sqrt(s2_between * (1 / len(a) + 1 / len(b))), rel=1e-12)


def test_constant_dv_gives_nan_tests_not_errors():
    data = design_data("mixed_4x2").assign(y=0.0)
    pairs, means = posthoc(data, "y", "subject", ["hcr", "ff"], "group", specs=["hcr"])
    assert (pairs["estimate"] == 0).all() and (pairs["se"] == 0).all()
    assert pairs[["t", "p", "p_adj"]].isna().all().all()
    assert (means["emmean"] == 0).all()


@pytest.mark.parametrize("spec, message", [
    ("hcr|hcr", "same factor twice"), ("gain", "'gain' is not a factor"), ("a|b|c", "is not 'A' or 'A|B'"),
    ("hcr|", "is not 'A' or 'A|B'"),
])
def test_bad_specs(spec, message):
    from pipeline.errors import PipelineError

    with pytest.raises(PipelineError, match=message.replace("|", r"\|")):
        pairwise_contrasts(design_data("within_4x2"), "y", "subject", ["hcr", "ff"], specs=[spec])


def test_between_spec_without_between_factor():
    from pipeline.errors import PipelineError

    with pytest.raises(PipelineError, match="between: none"):
        pairwise_contrasts(design_data("within_4x2"), "y", "subject", ["hcr", "ff"], specs=["group"])
