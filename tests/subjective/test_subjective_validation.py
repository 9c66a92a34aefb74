"""Reading the questionnaire CSV: every user error names file, 1-based data row and column."""

import math

import pandas as pd
import pytest

from pipeline.errors import PipelineError
from pipeline.subjective.config import Config
from pipeline.subjective.questionnaire import read_questionnaires, score_van_der_laan

from ._data import DEMO_DESIGN, small_table, write_table

CFG = Config()
DESIGN = DEMO_DESIGN


def _error(tmp_path, df, name="bad.csv"):
    path = write_table(df, tmp_path / name)
    with pytest.raises(PipelineError) as info:
        read_questionnaires(path, DESIGN)
    err = info.value
    assert err.file == str(path)
    return err


@pytest.mark.parametrize(
    ("column", "value", "words"),
    [
        ("cars", 11, "out of range"),
        ("cars", 0, "out of range"),
        ("cars", 7.5, "out of range"),
        ("q3", 3, "out of range"),
        ("q9", -3, "out of range"),
        ("q5", "x", "not a number"),
        ("cars", "seven", "not a number"),
        ("confidence", "D", "not one of A, B, C"),
        ("confidence", "\u0410", "not one of A, B, C"),  # Cyrillic A look-alike
        ("hcr", "R5L5", "unknown hcr"),
        ("ff", 0.7, "unknown ff"),
        ("group", "R2L2", "unknown group"),
    ],
)
def test_bad_cell_names_row_and_column(tmp_path, column, value, words):
    df = small_table()
    df[column] = df[column].astype(object)
    df.loc[9, column] = value  # index 9 = data row 10 = file line 11
    err = _error(tmp_path, df)
    assert (err.row, err.column) == (10, column)
    assert words in err.message and "file line 11" in err.message


def test_first_problem_is_reported_with_a_count_of_the_others(tmp_path):
    df = small_table()
    df.loc[[4, 20, 30], "q2"] = 5
    err = _error(tmp_path, df)
    assert err.row == 5 and "2 further problem" in err.hint


def test_participant_missing_a_condition(tmp_path):
    df = small_table()
    # participant 2 occupies data rows 9..16; drop its R2L1-0.92 row (index 13)
    assert (df.loc[13, "participant"], df.loc[13, "hcr"], df.loc[13, "ff"]) == (2, "R2L1", 0.92)
    df = df.drop(index=13)
    err = _error(tmp_path, df)
    assert err.column == "hcr/ff" and err.row == 9
    assert "participant 2" in err.message and "R2L1-0.92" in err.message


def test_duplicated_row(tmp_path):
    df = small_table()
    df = pd.concat([df, df.iloc[[3]]], ignore_index=True)  # copy of data row 4 becomes data row 49
    err = _error(tmp_path, df)
    assert err.row == len(df) and "duplicated" in err.message and "row 4" in err.message


def test_participant_changing_group(tmp_path):
    df = small_table()
    df.loc[5, "group"] = "R3L5"
    err = _error(tmp_path, df)
    assert (err.row, err.column) == (6, "group")


def test_missing_column(tmp_path):
    err = _error(tmp_path, small_table().drop(columns="q7"))
    assert err.column == "q7" and "missing column" in err.message


def test_row_numbers_count_blank_lines(tmp_path):
    path = tmp_path / "blank.csv"
    lines = small_table().to_csv(index=False).splitlines()
    lines.insert(3, "")  # a blank file line 4 (data row 3)
    bad = lines[5].split(",")
    bad[5] = "12"  # cars of file line 6 = data row 5
    lines[5] = ",".join(bad)
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(PipelineError) as info:
        read_questionnaires(path, DESIGN)
    assert (info.value.row, info.value.column) == (5, "cars")


def test_empty_cells_are_missing_not_imputed(tmp_path):
    df = small_table().astype(object)
    df.loc[0, ["cars", "confidence", "q3"]] = ""
    df.loc[1, "q8"] = ""
    path = write_table(df, tmp_path / "gaps.csv")
    table = read_questionnaires(path, DESIGN)
    assert math.isnan(table.loc[0, "cars"]) and table["confidence"].isna().sum() == 1
    scored = score_van_der_laan(table, CFG)
    # row 0 lacks q3 (usefulness item), row 1 lacks q8 (satisfaction item)
    assert math.isnan(scored.loc[0, "usefulness"]) and not math.isnan(scored.loc[0, "satisfaction"])
    assert math.isnan(scored.loc[1, "satisfaction"]) and not math.isnan(scored.loc[1, "usefulness"])
    q = {c: float(df.loc[0, c]) for c in ("q2", "q4", "q6", "q8")}
    assert scored.loc[0, "satisfaction"] == pytest.approx(sum(q.values()) / 4)


def test_missing_file(tmp_path):
    with pytest.raises(PipelineError, match="not found"):
        read_questionnaires(tmp_path / "nope.csv", DESIGN)


def test_inconsistent_config_is_an_error():
    from pipeline.config import parse_params

    with pytest.raises(PipelineError, match="significance_strong must be below"):
        parse_params({"subjective": {"significance_strong": 0.1, "significance_weak": 0.05}})
    with pytest.raises(PipelineError, match="both usefulness and satisfaction"):
        parse_params({"subjective": {"usefulness_items": ["q1", "q2"]}})
