"""What the subjective figures show, against the real questionnaire table read independently."""

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest

from pipeline.subjective import analysis, figures, questionnaire
from pipeline.subjective.config import Config
from pipeline.subjective.questionnaire import read_questionnaires, score_van_der_laan

from ._data import DEMO_DESIGN, REAL_DATA

CFG = Config()
DESIGN = DEMO_DESIGN
USEFULNESS = ["q1", "q3", "q5", "q7", "q9"]
SATISFACTION = ["q2", "q4", "q6", "q8"]


@pytest.fixture(scope="module")
def scored():
    return score_van_der_laan(read_questionnaires(REAL_DATA, DESIGN), CFG)


@pytest.fixture(scope="module")
def raw():
    return pd.read_csv(REAL_DATA)  # plain pandas: empty cell -> NaN


@pytest.fixture(scope="module")
def descriptives(scored):
    return analysis.descriptives(scored, CFG, DESIGN)


def test_spread_fans_out_equal_values_evenly_within_the_half_width():
    values = np.array([3.0, 3.0, 3.0, 5.0, 3.0])
    offsets = figures._spread(values, half_width=0.15)
    # four 3s, step 0.04: half = min(0.15, 0.04 * 3 / 2) = 0.06 -> -0.06, -0.02, 0.02, 0.06; a lone 5 stays at 0
    np.testing.assert_allclose(offsets, [-0.06, -0.02, 0.02, 0.0, 0.06], atol=1e-15)
    many = figures._spread(np.ones(30), half_width=0.15)  # 0.04 * 29 / 2 = 0.58 > 0.15: capped
    np.testing.assert_allclose(many, np.linspace(-0.15, 0.15, 30), atol=1e-15)


def _thesis_participants(raw) -> pd.Series:
    # the thesis's sample: 16 per group; 3 R3L5 drivers have no answers in the file (ids unknown: x1..x3)
    groups = raw.groupby("participant")["group"].first()
    missing = pd.Series("R3L5", index=["x1", "x2", "x3"])
    return pd.concat([groups.rename(index=str), missing]).rename("group")


def test_cars_figure_counts_and_incomplete_group_note(scored, raw, descriptives):
    sample = _thesis_participants(raw)
    expected_n = questionnaire.participants_per_group(scored, DESIGN, sample)
    assert expected_n == {"R3L5": 16, "curve_cutters": 16}
    fig = figures.cars_figure(scored, descriptives, CFG, DESIGN, expected_n)
    ax = fig.axes[0]
    counts = raw.groupby(["hcr", "ff", "group"])["cars"].count()
    hcrs, gains = DESIGN.within["hcr"], DESIGN.within["ff"]
    expected = [str(counts[(hcr, ff, group)]) for hcr in hcrs for ff in gains for group in DESIGN.groups]
    assert [t.get_text() for t in ax.texts][:len(expected)] == expected
    n_r3l5 = raw.loc[raw["group"] == "R3L5", "participant"].nunique()
    assert n_r3l5 == 13  # data/raw/README.md: 13 of 16 R3L5 participants
    assert fig.get_suptitle().endswith(f"\nR3L5 group incomplete: {n_r3l5} of 16 participants, some cells missing")
    labels = [h.get_label() for h in ax.get_legend().legend_handles]
    # design.groups order: R3L5 first
    assert labels[:2] == [f"R3L5 ({n_r3l5} of 16 participants)", "Curve cutters (16 participants)"]
    plt.close(fig)


def test_without_participants_csv_the_sample_is_counted_from_the_file(scored, descriptives):
    # no participants.csv: 13 R3L5 answered, so 13 is the group's size; its empty cells still flag it
    expected_n = questionnaire.participants_per_group(scored, DESIGN)
    assert expected_n == {"R3L5": 13, "curve_cutters": 16}
    fig = figures.cars_figure(scored, descriptives, CFG, DESIGN, expected_n)
    ax = fig.axes[0]
    assert fig.get_suptitle().endswith("\nR3L5 group incomplete: some cells missing")
    assert [h.get_label() for h in ax.get_legend().legend_handles][:2] == ["R3L5 (13 participants)", "Curve cutters (16 participants)"]
    plt.close(fig)


def test_van_der_laan_panels_give_the_range_of_complete_item_sets(scored, raw, descriptives):
    expected_n = questionnaire.participants_per_group(scored, DESIGN, _thesis_participants(raw))
    fig = figures.satisfaction_usefulness_figure(descriptives, scored, CFG, DESIGN, expected_n)
    titles = [ax.get_title() for ax in fig.axes[:2]]
    for title, group in zip(titles, DESIGN.groups):
        rows = raw[raw["group"] == group]
        complete = pd.concat([rows[USEFULNESS].notna().all(axis=1), rows[SATISFACTION].notna().all(axis=1)])
        per_cell = complete.groupby([pd.concat([rows["hcr"]] * 2), pd.concat([rows["ff"]] * 2),
                                     np.repeat([0, 1], len(rows))]).sum()
        low, high = per_cell.min(), per_cell.max()
        assert title.endswith(f"\nn = {low} per scale and condition" if low == high
                              else f"\nn = {low}-{high} per scale and condition")
    assert titles[0].startswith("R3L5 (13 of 16 participants)")
    assert titles[1].startswith("Curve cutters (16 participants)")
    plt.close(fig)


def test_group_colours_are_fixed_for_known_names_and_distinct_for_new_ones():
    from pipeline.experiment import DesignConfig
    from pipeline.figures import style

    thesis = figures.group_colours(DESIGN)
    assert thesis["R3L5"] == style.GROUP_COLOR["R3L5"] and thesis["curve_cutters"] == style.GROUP_COLOR["curve_cutters"]
    three = figures.group_colours(DesignConfig(groups=["A", "R3L5", "C"], within={"assist": ["low", "mid", "high"]}, training=[]))
    assert three["R3L5"] == style.GROUP_COLOR["R3L5"]
    assert len({three["A"], three["R3L5"], three["C"], three["all"]}) == 4
    # the same design gives the same colours (a function of the names and their order)
    assert figures.group_colours(DesignConfig(groups=["A", "R3L5", "C"], within={"assist": ["low", "mid", "high"]}, training=[])) == three
