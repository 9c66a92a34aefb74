"""Bad input raises PipelineError naming the subject, the cell and the column; nothing is dropped."""

import numpy as np
import pandas as pd
import pytest
from scipy.stats import f_oneway

from pipeline.errors import PipelineError
from pipeline.stats.anova import mixed_anova
from pipeline.stats.normality import cell_normality
from tests.stats._fixtures import design_data

WITHIN = ["hcr", "ff"]


@pytest.fixture
def data():
    return design_data("mixed_4x2")


def _row(data, subject, hcr, ff):
    return data.index[(data.subject == subject) & (data.hcr == hcr) & (data.ff == ff)][0]


def _raises(data, *fragments, within=WITHIN, between="group", function=mixed_anova):
    with pytest.raises(PipelineError) as info:
        function(data, "y", "subject", within, between)
    for fragment in fragments:
        assert fragment in str(info.value)
    return info.value


@pytest.mark.parametrize("function", [mixed_anova, cell_normality])
def test_missing_cell_names_subject_and_cell(data, function):
    data = data.drop(index=_row(data, "S05", "HCR2", "low"))
    _raises(data, "'S05'", "hcr=HCR2, ff=low", "1 subject-cell value(s) missing", function=function)


def test_duplicated_cell_names_subject_cell_and_row(data):
    duplicate = data.loc[[_row(data, "S03", "HCR4", "high")]]
    data = pd.concat([data, duplicate], ignore_index=True)
    err = _raises(data, "'S03'", "hcr=HCR4, ff=high", "more than one value")
    assert err.row == len(data)  # the appended copy is the last row


def test_factor_with_one_level(data):
    data = data[data.ff == "low"]
    err = _raises(data, "single level", "'low'")
    assert err.column == "ff"


@pytest.mark.parametrize("bad", ["n/a", np.nan, np.inf])
def test_non_numeric_or_missing_dv_names_subject_cell_and_row(data, bad):
    data = data.astype({"y": object})
    row = _row(data, "S12", "HCR3", "low")
    data.loc[row, "y"] = bad
    err = _raises(data, "'S12'", "hcr=HCR3, ff=low", "not a finite number")
    assert (err.row, err.column) == (row + 1, "y")


def test_subject_in_two_groups(data):
    data.loc[_row(data, "S02", "HCR1", "low"), "group"] = "G2"
    err = _raises(data, "'S02'", "several groups", "G1", "G2")
    assert err.column == "group"


def test_integer_subject_ids_are_shown_plainly(data):
    data["subject"] = data["subject"].str[1:].astype(int)
    data = data.drop(index=_row(data, 5, "HCR2", "low"))
    err = _raises(data, "subject 5 has no value")
    assert "np." not in str(err)


def test_too_few_subjects(data):
    data = data[data.subject.isin(["S01", "S16"])]  # one per group: no error degrees of freedom
    _raises(data, "too few subjects", "2 subject(s) in 2 group(s)")


def test_missing_column_and_empty_factor_value(data):
    err = _raises(data, "column not found", within=["hcr", "gain"])
    assert err.column == "gain"
    data.loc[7, "hcr"] = None
    err = _raises(data, "empty value")
    assert (err.row, err.column) == (8, "hcr")


STATISTICS = ["F", "p", "pes", "ges", "p_gg", "p_hf"]


def test_constant_dv_gives_every_effect_with_nan_and_a_note(data):
    data["y"] = 0.0
    result = mixed_anova(data, "y", "subject", WITHIN, "group")
    assert list(result["effect"]) == ["group", "hcr", "group:hcr", "ff", "group:ff", "hcr:ff", "group:hcr:ff"]
    assert result[STATISTICS].isna().all().all()
    assert (result["note"] == "not testable: y is 0 in every cell").all()
    assert (result["apa"] == "").all() and (result["correction"] == "none").all()
    assert (result["ss"] == 0).all() and list(result["df1"]) == [1, 3, 3, 1, 1, 3, 3]


def test_values_constant_within_cells_but_not_across_them(data):
    cell_value = {("HCR1", "low"): 1.0, ("HCR2", "low"): 4.0}
    data["y"] = [cell_value.get((h, f), 2.0) for h, f in zip(data.hcr, data.ff)]
    result = mixed_anova(data, "y", "subject", WITHIN, "group")
    assert result["F"].isna().all()
    assert result["note"].str.contains("does not vary between subjects within any cell").all()
    assert result.loc[result.effect == "hcr", "ss"].item() > 0  # the effect is there, untestable


def test_only_the_stratum_without_error_is_untestable(data):
    # y = subject effect + cell effect exactly: the within strata have no error, the between one has
    subject_effect = {s: i for i, s in enumerate(pd.unique(data.subject))}
    cell_effect = {h: i for i, h in enumerate(["HCR1", "HCR2", "HCR3", "HCR4"])}
    data["y"] = [subject_effect[s] + cell_effect[h] + (f == "high") for s, h, f in zip(data.subject, data.hcr, data.ff)]
    result = mixed_anova(data, "y", "subject", WITHIN, "group").set_index("effect")
    within_rows = [e for e in result.index if e != "group"]
    assert result.loc[within_rows, "F"].isna().all()
    assert result.loc["hcr", "note"].startswith("not testable: the error sum of squares of hcr is 0")
    assert result.loc["group:hcr", "note"] == result.loc["hcr", "note"]
    # the between effect = the one-way ANOVA of the subject means (f_oneway, independently)
    means = data.groupby("subject").agg(y=("y", "mean"), group=("group", "first"))
    expected = f_oneway(*[g["y"] for _, g in means.groupby("group")])
    assert result.loc["group", "note"] == ""
    np.testing.assert_allclose([result.loc["group", "F"], result.loc["group", "p"]], expected, rtol=1e-10)


def test_unknown_correction(data):
    with pytest.raises(PipelineError, match="unknown correction"):
        mixed_anova(data, "y", "subject", WITHIN, "group", correction="bonferroni")
