"""Counterbalancing: Latin-square properties checked directly on the schedule."""

import itertools

import pandas as pd
import pytest

from pipeline.cli import main
from pipeline.errors import PipelineError
from pipeline.workflow.schedule import HCRS, schedule, williams_square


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
    table = schedule([str(i) for i in range(8)], ["g"] * 8)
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
    table = schedule(["a"], ["g"])
    assert table["training"].tolist()[:2] == [True, True]
    assert table["hcr"].tolist()[:2] == ["", "R4L4"]


def test_groups_are_balanced_separately():
    table = schedule(["1", "2", "3", "4"], ["A", "B", "A", "B"])
    first_block = table[~table["training"]].groupby("participant", sort=False)["hcr"].first()
    assert first_block["1"] == first_block["2"]  # both first of their group
    assert first_block["3"] != first_block["1"]


def test_duplicate_participant_is_an_error():
    with pytest.raises(PipelineError, match="listed twice"):
        schedule(["1", "1"], ["g", "g"])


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
    expected = schedule([str(i) for i in range(6)], ["R3L5"] * 6)
    sixth = expected[expected["participant"] == "5"]
    assert got["hcr"].tolist() == sixth["hcr"].tolist()
    assert got["ff"].astype(str).tolist() == sixth["ff"].astype(object).fillna("").astype(str).tolist()
    # an id that exists is refused
    assert main(["schedule", "--ids", "3", "--group", "R3L5", "--manifest", str(tmp_path / "runs.csv"), "--out", str(out)]) == 2
    # a count continues the numbering after the largest existing id
    assert main(["schedule", "--participants", "2", "--group", "R3L5", "--manifest", str(tmp_path / "runs.csv"), "--out", str(out)]) == 0
    assert pd.read_csv(out, dtype={"participant": str})["participant"].unique().tolist() == ["10", "11"]
