"""Counterbalancing: Latin-square properties checked directly on the schedule."""

import itertools
from pathlib import Path

import pandas as pd
import pytest

from pipeline.cli import main
from pipeline.errors import PipelineError
from pipeline.config import load_params
from pipeline.experiment import DesignConfig
from pipeline.workflow.schedule import schedule, williams_square

ROOT = Path(__file__).resolve().parents[2]
#: The demo design (params.yaml): hcr R4L4, R3L5, R2L1, Personalised x ff 0.5, 0.92; groups R3L5, curve_cutters.
DESIGN = load_params(ROOT / "params.yaml").design
HCRS = DESIGN.within["hcr"]


@pytest.mark.parametrize("n", [2, 3, 4, 5, 6])
def test_williams_square_is_latin_and_carryover_balanced(n):
    sq = williams_square(n)
    for row in sq:
        assert sorted(row) == list(range(n))
    for col in sq.T:
        # each condition equally often in each position
        assert pd.Series(col).value_counts().nunique() == 1
    pairs = pd.Series([(a, b) for row in sq for a, b in zip(row[:-1], row[1:])]).value_counts()
    assert len(pairs) == n * (n - 1)  # every ordered pair occurs
    assert pairs.nunique() == 1  # ... equally often


def test_group_of_eight_balances_positions_carryover_and_gain_order():
    table = schedule([str(i) for i in range(8)], ["R3L5"] * 8, DESIGN)
    measured = table[~table["training"]]
    assert len(measured) == 8 * 8
    # blocks of HCRs: position of each HCR block per participant
    blocks = measured.groupby("participant", sort=False)["hcr"].apply(lambda s: list(dict.fromkeys(s)))
    for pos in range(4):
        counts = pd.Series([b[pos] for b in blocks]).value_counts()
        assert set(counts.index) == set(HCRS) and (counts == 2).all()
    # the low gain comes first in half the blocks of every HCR
    first_ff = measured.groupby(["participant", "hcr"], sort=False)["ff"].first()
    assert (first_ff.groupby(level="hcr").apply(lambda s: (s == 0.5).sum()) == 4).all()
    # every participant has every condition exactly once
    assert (measured.groupby("participant").apply(lambda d: len(set(zip(d.hcr, d.ff)))) == 8).all()


def test_training_runs_come_first():
    table = schedule(["a"], ["curve_cutters"], DESIGN)
    assert table["training"].tolist()[:2] == [True, True]
    assert table["hcr"].tolist()[:2] == ["", "R4L4"]


def test_groups_are_balanced_separately():
    table = schedule(["1", "2", "3", "4"], ["R3L5", "curve_cutters", "R3L5", "curve_cutters"], DESIGN)
    first_block = table[~table["training"]].groupby("participant", sort=False)["hcr"].first()
    assert first_block["1"] == first_block["2"]  # both first of their group
    assert first_block["3"] != first_block["1"]


def test_duplicate_participant_is_an_error():
    with pytest.raises(PipelineError, match="listed twice"):
        schedule(["1", "1"], ["R3L5", "R3L5"], DESIGN)


def test_cli_writes_csv(tmp_path):
    out = tmp_path / "order.csv"
    assert main(["schedule", "--participants", "4", "--group", "R3L5", "--out", str(out)]) == 0
    table = pd.read_csv(out)
    assert len(table) == 4 * 10
    assert list(itertools.islice(table.columns, 6)) == ["participant", "group", "position", "training", "hcr", "ff"]


def test_cli_continues_a_groups_balance_from_the_manifest(tmp_path):
    # five R3L5 participants already ran day 2: the new one gets the sixth row of the group's sequence
    (tmp_path / "log.csv").write_text("t\n0\n")
    ids = [str(i) for i in range(1, 6)]
    (tmp_path / "participants.csv").write_text("participant,group\n" + "".join(f"{i},R3L5\n" for i in ids) + "9,curve_cutters\n")
    (tmp_path / "runs.csv").write_text("file,participant,day,hcr,ff,trial,training\n"
                                       + "".join(f"log.csv,{i},2,R4L4,0.5,1,0\n" for i in ids) + "log.csv,9,1,,,1,0\n")
    out = tmp_path / "order.csv"
    assert main(["schedule", "--ids", "77", "--group", "R3L5", "--manifest", str(tmp_path / "runs.csv"), "--out", str(out)]) == 0
    got = pd.read_csv(out, keep_default_na=False)
    expected = schedule([str(i) for i in range(6)], ["R3L5"] * 6, DESIGN)
    sixth = expected[expected["participant"] == "5"]
    assert got["hcr"].tolist() == sixth["hcr"].tolist()
    assert got["ff"].astype(str).tolist() == sixth["ff"].astype(object).fillna("").astype(str).tolist()
    # an id that exists is refused
    assert main(["schedule", "--ids", "3", "--group", "R3L5", "--manifest", str(tmp_path / "runs.csv"), "--out", str(out)]) == 2
    # a count continues the numbering after the largest existing id
    assert main(["schedule", "--participants", "2", "--group", "R3L5", "--manifest", str(tmp_path / "runs.csv"), "--out", str(out)]) == 0
    assert pd.read_csv(out, dtype={"participant": str})["participant"].unique().tolist() == ["10", "11"]


# -- designs other than the thesis's -------------------------------------------------------------
LAB = DesignConfig(groups=["A", "B", "C"], within={"assist": ["low", "mid", "high"], "gain": [1, 2]},
                   training=[{"assist": "mid", "gain": 2}, {"assist": "low"}])


def test_first_factor_is_latin_squared_and_the_others_blocked_inside_it():
    # assist has 3 levels (odd): the Williams square and its mirror, 6 rows; 12 participants = 2 squares
    table = schedule([str(i) for i in range(12)], ["B"] * 12, LAB, manual_warmup=False)
    measured = table[~table["training"]]
    assert (measured.groupby("participant").apply(lambda d: len(set(zip(d.assist, d.gain)))) == 6).all()
    blocks = measured.groupby("participant", sort=False)["assist"].apply(lambda s: list(dict.fromkeys(s)))
    # both gains of an assist level back to back: 3 blocks of 2 runs
    assert (measured.groupby("participant", sort=False)["assist"].apply(lambda s: (s != s.shift()).sum()) == 3).all()
    for pos in range(3):  # every level 4 times in every block position
        assert pd.Series([b[pos] for b in blocks]).value_counts().to_dict() == {"low": 4, "mid": 4, "high": 4}
    pairs = pd.Series([(a, b) for blk in blocks for a, b in zip(blk[:-1], blk[1:])]).value_counts()
    assert len(pairs) == 6 and (pairs == 4).all()  # every ordered pair of levels equally often
    # the gain order inside the blocks: 1 first for the first square (participants 0..5), 2 first for the next
    first_gain = measured.groupby("participant", sort=False)["gain"].first()
    assert first_gain.tolist() == [1.0] * 6 + [2.0] * 6
    assert measured["square_row"].tolist()[::6] == [1, 2, 3, 4, 5, 6] * 2


def test_training_comes_from_the_design_after_the_manual_warmup():
    table = schedule(["7"], ["C"], LAB)
    train = table[table["training"]]
    assert train["position"].tolist() == [1, 2, 3]
    assert train["assist"].tolist() == ["", "mid", "low"]
    assert train["gain"].isna().tolist() == [True, False, True] and train["gain"].iloc[1] == 2.0
    assert not table["training"].iloc[3:].any() and len(table) == 3 + 6


def test_an_undeclared_group_is_an_error_naming_the_declared_ones():
    with pytest.raises(PipelineError) as info:
        schedule(["1"], ["D"], LAB)
    assert "'D' is not a group" in info.value.message and "A, B, C" in info.value.hint


def _params_file(tmp_path, groups, within="{assist: [low, mid, high], gain: [1, 2]}"):
    path = tmp_path / "params.yaml"
    path.write_text(f"design:\n  groups: {groups}\n  within: {within}\n  training: [{{assist: mid, gain: 2}}]\n")
    return path


def test_cli_validates_group_against_the_design(tmp_path, capsys):
    params = _params_file(tmp_path, "[A, B, C]")
    out = tmp_path / "order.csv"
    assert main(["--params", str(params), "schedule", "--participants", "2", "--group", "c", "--out", str(out)]) == 2
    assert "'c' is not a group of the design" in capsys.readouterr().err and not out.exists()
    assert main(["--params", str(params), "schedule", "--participants", "2", "--out", str(out)]) == 2
    assert "--group is needed" in capsys.readouterr().err
    assert main(["--params", str(params), "schedule", "--participants", "2", "--group", "C", "--out", str(out)]) == 0
    got = pd.read_csv(out, dtype=str, keep_default_na=False)
    assert list(got.columns) == ["participant", "group", "position", "training", "assist", "gain", "square_row"]
    # levels as declared (1, not 1.0), unset cells empty; participant 2 is the group's second square row
    assert got.loc[got["participant"] == "1", ["assist", "gain"]].values.tolist()[:3] == [["", ""], ["mid", "2"], ["low", "1"]]
    assert got.loc[got["participant"] == "2", "square_row"].tolist()[2:] == ["2"] * 6


def test_cli_one_group_needs_no_group_option(tmp_path):
    params = _params_file(tmp_path, "[solo]")
    out = tmp_path / "order.csv"
    assert main(["--params", str(params), "schedule", "--ids", "s1", "--no-manual-warmup", "--out", str(out)]) == 0
    got = pd.read_csv(out, dtype=str, keep_default_na=False)
    assert set(got["group"]) == {"solo"} and got["position"].tolist() == [str(i) for i in range(1, 8)]
    assert got["training"].tolist() == ["True"] + ["False"] * 6
