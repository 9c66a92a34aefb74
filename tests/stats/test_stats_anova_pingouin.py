"""mixed_anova against pingouin (an independent Python implementation)."""

import numpy as np
import pandas as pd
import pingouin as pg
import pytest

from pipeline.stats.anova import mixed_anova
from tests.stats._fixtures import design_data

RTOL = 1e-9


def _by_effect(table, key="effect"):
    return table.set_index(key)


def test_one_within_factor_matches_rm_anova():
    data = design_data("within_4")
    ours = _by_effect(mixed_anova(data, "y", "subject", "hcr")).loc["hcr"]
    ref = pg.rm_anova(data, dv="y", within="hcr", subject="subject", correction=True).iloc[0]
    for mine, theirs in [("F", "F"), ("p", "p_unc"), ("p_gg", "p_GG_corr"), ("eps_gg", "eps"), ("ges", "ng2"),
                         ("mauchly_w", "W_spher"), ("mauchly_p", "p_spher")]:
        assert ours[mine] == pytest.approx(ref[theirs], rel=RTOL), mine
    assert (ours["df1"], ours["df2"]) == (ref["ddof1"], ref["ddof2"])


def test_two_within_factors_match_rm_anova():
    data = design_data("within_4x2")
    ours = _by_effect(mixed_anova(data, "y", "subject", ["hcr", "ff"]))
    ref = _by_effect(pg.rm_anova(data, dv="y", within=["hcr", "ff"], subject="subject", correction=True), "Source")
    ref = ref.rename(index={"hcr * ff": "hcr:ff"})
    for effect in ["hcr", "ff", "hcr:ff"]:
        for mine, theirs in [("ss", "SS"), ("F", "F"), ("p", "p_unc"), ("p_gg", "p_GG_corr"), ("eps_gg", "eps"),
                             ("ges", "ng2")]:
            assert ours.loc[effect, mine] == pytest.approx(ref.loc[effect, theirs], rel=RTOL), (effect, mine)
    for effect in ["hcr", "hcr:ff"]:  # pingouin reports W = NaN, p = 1 for the 2-level factor
        assert ours.loc[effect, "mauchly_w"] == pytest.approx(ref.loc[effect, "W_spher"], rel=RTOL)
        assert ours.loc[effect, "mauchly_p"] == pytest.approx(ref.loc[effect, "p_spher"], rel=RTOL)


def _balanced_mixed_data(seed=7, n_per_group=6, levels=("entry", "apex", "exit")):
    rng = np.random.default_rng(seed)
    n = 2 * n_per_group
    subject = np.repeat(np.arange(n), len(levels))
    level_index = np.tile(np.arange(len(levels)), n)
    group = np.where(subject < n_per_group, "novice", "expert")
    slope = rng.normal(0, 1.5, n)[subject]
    y = 5 + 0.7 * level_index + (group == "expert") * 1.2 + slope * level_index**2 \
        + rng.normal(0, 1 + level_index, subject.size)
    return pd.DataFrame({"subject": subject, "group": group, "phase": np.asarray(levels)[level_index], "y": y})


@pytest.mark.parametrize("n_per_group", [6, 9])
def test_balanced_mixed_matches_pingouin(n_per_group):
    data = _balanced_mixed_data(n_per_group=n_per_group)
    ours = _by_effect(mixed_anova(data, "y", "subject", "phase", "group"))
    ref = _by_effect(pg.mixed_anova(data, dv="y", within="phase", subject="subject", between="group",
                                    correction=True), "Source").rename(index={"Interaction": "group:phase"})
    for effect in ["group", "phase", "group:phase"]:
        for mine, theirs in [("ss", "SS"), ("df1", "DF1"), ("df2", "DF2"), ("F", "F"), ("p", "p_unc"),
                             ("pes", "np2")]:
            assert ours.loc[effect, mine] == pytest.approx(ref.loc[effect, theirs], rel=RTOL), (effect, mine)
    for effect in ["phase", "group:phase"]:
        for mine, theirs in [("eps_gg", "eps"), ("p_gg", "p_GG_corr"), ("mauchly_w", "W_spher"),
                             ("mauchly_p", "p_spher")]:
            assert ours.loc[effect, mine] == pytest.approx(ref.loc[effect, theirs], rel=RTOL), (effect, mine)


def test_unequal_groups_differ_from_pingouin_only_in_the_within_main_effect():
    # pingouin's within SS uses the weighted grand mean (Type II); afex/Type III the unweighted
    # mean of the group means. Group and interaction do not depend on that choice.
    data = design_data("between3_within3")
    ours = _by_effect(mixed_anova(data, "y", "subject", "phase", "group"))
    ref = _by_effect(pg.mixed_anova(data, dv="y", within="phase", subject="subject", between="group"),
                     "Source").rename(index={"Interaction": "group:phase"})
    for effect in ["group", "group:phase"]:
        assert ours.loc[effect, "F"] == pytest.approx(ref.loc[effect, "F"], rel=RTOL)
        assert ours.loc[effect, "eps_gg"] == pytest.approx(ref.loc[effect, "eps"], rel=RTOL, nan_ok=True)
    assert ours.loc["phase", "F"] != pytest.approx(ref.loc["phase", "F"], rel=1e-3)
