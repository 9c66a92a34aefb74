"""Bad input raises PipelineError naming the subject, the cell and the column; nothing is dropped."""

import numpy as np
import pandas as pd
import pytest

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


def test_constant_dv_is_an_error_not_nan(data):
    data["y"] = 1.0
    _raises(data, "error sum of squares", "is zero")


def test_unknown_correction(data):
    with pytest.raises(PipelineError, match="unknown correction"):
        mixed_anova(data, "y", "subject", WITHIN, "group", correction="bonferroni")
