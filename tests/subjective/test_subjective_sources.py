"""The one reader of participants and answers: the experiment's files plus data/raw/added/*/."""


import numpy as np
import pandas as pd
import pytest

from pipeline.config import parse_params
from pipeline.errors import PipelineError
from pipeline.experiment import DesignConfig
from pipeline.subjective import sources
from pipeline.subjective.step import declare

ITEMS = [f"q{i}" for i in range(1, 10)]
DESIGN = DesignConfig(groups=["red", "blue"], within={"mode": ["m1", "m2", "m3"]}, training=[])


def _answers(participants: dict, seed: int = 0) -> pd.DataFrame:
    rng = np.random.default_rng(seed)
    return pd.DataFrame([{"participant": p, "group": g, "mode": m, "cars": int(rng.integers(1, 11)), "confidence": "A",
                          **{q: int(rng.integers(-2, 3)) for q in ITEMS}}
                         for p, g in participants.items() for m in DESIGN.within["mode"]])


def _added(root, pid, group, answers=True):
    folder = root / "added" / pid
    folder.mkdir(parents=True)
    pd.DataFrame({"participant": [pid], "group": [group]}).to_csv(folder / "participants.csv", index=False)
    if answers:
        _answers({pid: group}, seed=len(pid)).to_csv(folder / "questionnaires.csv", index=False)
    return folder


@pytest.fixture
def project(tmp_path):
    pd.DataFrame({"participant": [1, 2, 3, 4], "group": ["red", "red", "blue", "blue"]}).to_csv(tmp_path / "participants.csv", index=False)
    _answers({1: "red", 2: "red", 3: "blue", 4: "blue"}).to_csv(tmp_path / "q.csv", index=False)
    return tmp_path


def test_added_participants_and_answers_are_read_staging_is_not(project):
    _added(project, "P17", "blue")
    _added(project, "P18", "red", answers=False)
    staging = _added(project, ".staging-P19", "red")  # an add being assembled
    people = sources.read_all_participants(project / "participants.csv", project / "added")
    assert people.index.tolist() == ["1", "2", "3", "4", "P17", "P18"]
    assert people.loc["P17", "source"] == str(project / "added/P17/participants.csv")
    groups = sources.participant_groups(people, DESIGN)
    table = sources.read_all_questionnaires(project / "q.csv", DESIGN, project / "added", groups)
    # ids of the joined table: text once one id is not a number
    assert table["participant"].drop_duplicates().tolist() == ["1", "2", "3", "4", "P17"]
    assert table["group"].cat.categories.tolist() == ["red", "blue"]
    resp = sources.respondents(table, groups, DESIGN)
    assert resp.to_dict("records") == [
        {"group": "red", "participants": 3, "respondents": 2, "non_respondents": "P18"},
        {"group": "blue", "participants": 3, "respondents": 3, "non_respondents": ""},
    ]
    assert sources.expected_per_group(table, groups, DESIGN) == {"red": 3, "blue": 3}
    assert str(staging) not in set(table["source"])


def test_numeric_ids_stay_numbers(project):
    _added(project, "17", "blue")
    groups = sources.participant_groups(sources.read_all_participants(project / "participants.csv", project / "added"), DESIGN)
    table = sources.read_all_questionnaires(project / "q.csv", DESIGN, project / "added", groups)
    assert table["participant"].drop_duplicates().tolist() == [1, 2, 3, 4, 17]


def test_a_participant_in_two_files_is_an_error_naming_both(project):
    _added(project, "3", "blue", answers=False)
    with pytest.raises(PipelineError, match=r"participant '3' is listed in .*participants.csv and in .*added/3/participants.csv"):
        sources.read_all_participants(project / "participants.csv", project / "added")


def test_answers_in_two_files_are_an_error_naming_both(project):
    folder = _added(project, "P17", "blue")
    _answers({"P17": "blue"}).to_csv(project / "q.csv", mode="a", header=False, index=False)
    with pytest.raises(PipelineError, match=rf"participant P17 has answers in .*q.csv and in {folder}/questionnaires.csv"):
        sources.read_all_questionnaires(project / "q.csv", DESIGN, project / "added", None)


def test_added_answers_are_checked_against_the_participants_even_without_the_main_file(project):
    """The demo (no main participants.csv): the main file is unchecked, an added one is checked."""
    folder = _added(project, "P17", "blue")
    _answers({"P17": "red"}).to_csv(folder / "questionnaires.csv", index=False)
    with pytest.raises(PipelineError, match=r"participant P17 is in group 'red' here but 'blue' in participants.csv"):
        sources.read_all_questionnaires(project / "q.csv", DESIGN, project / "added", None)


def test_a_header_only_main_file_with_added_answers(project):
    (project / "q.csv").write_text(",".join(["participant", "group", "mode", "cars", "confidence", *ITEMS]) + "\n")
    _added(project, "P17", "blue")
    table = sources.read_all_questionnaires(project / "q.csv", DESIGN, project / "added", None)
    assert table["participant"].unique().tolist() == ["P17"] and len(table) == 3
    (project / "added/P17/questionnaires.csv").unlink()
    with pytest.raises(PipelineError, match="the file has a header but no data rows"):
        sources.read_all_questionnaires(project / "q.csv", DESIGN, project / "added", None)


@pytest.mark.parametrize("source", ["synthetic", "manifest"])
def test_the_stage_depends_on_the_added_folder(source):
    params = parse_params({"experiment": {"source": source, "manifest": "data/raw/runs.csv"}})
    assert "data/raw/added" in declare(params).deps
