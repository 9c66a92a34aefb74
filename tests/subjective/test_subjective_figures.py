"""What the subjective figures show, against the real questionnaire table read independently."""

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest

from pipeline.subjective import analysis, figures
from pipeline.subjective.config import Config
from pipeline.subjective.questionnaire import read_questionnaires, score_van_der_laan

from ._data import REAL_DATA

CFG = Config()
USEFULNESS = ["q1", "q3", "q5", "q7", "q9"]
SATISFACTION = ["q2", "q4", "q6", "q8"]


@pytest.fixture(scope="module")
def scored():
    return score_van_der_laan(read_questionnaires(REAL_DATA, CFG), CFG)


@pytest.fixture(scope="module")
def raw():
    return pd.read_csv(REAL_DATA)  # plain pandas: empty cell -> NaN


@pytest.fixture(scope="module")
def descriptives(scored):
    return analysis.descriptives(scored, CFG)


def test_spread_fans_out_equal_values_evenly_within_the_half_width():
    values = np.array([3.0, 3.0, 3.0, 5.0, 3.0])
    offsets = figures._spread(values, half_width=0.15)
    # four 3s, step 0.04: half = min(0.15, 0.04 * 3 / 2) = 0.06 -> -0.06, -0.02, 0.02, 0.06; a lone 5 stays at 0
    np.testing.assert_allclose(offsets, [-0.06, -0.02, 0.02, 0.0, 0.06], atol=1e-15)
    many = figures._spread(np.ones(30), half_width=0.15)  # 0.04 * 29 / 2 = 0.58 > 0.15: capped
    np.testing.assert_allclose(many, np.linspace(-0.15, 0.15, 30), atol=1e-15)


def test_cars_figure_counts_and_incomplete_group_note(scored, raw, descriptives):
    fig = figures.cars_figure(scored, descriptives, CFG)
    ax = fig.axes[0]
    counts = raw.groupby(["hcr", "ff", "group"])["cars"].count()
    expected = [str(counts[(hcr, ff, group)]) for hcr in CFG.hcrs for ff in CFG.ff_gains for group in CFG.groups]
    assert [t.get_text() for t in ax.texts][:len(expected)] == expected
    n_r3l5 = raw.loc[raw["group"] == "R3L5", "participant"].nunique()
    assert n_r3l5 == 13  # data/raw/README.md: 13 of 16 R3L5 participants
    assert ax.get_title().endswith(f"\nR3L5 group incomplete: {n_r3l5} of 16 participants, some cells missing")
    labels = [h.get_label() for h in ax.get_legend().legend_handles]
    assert labels[:2] == ["Curve cutters (16 participants)", f"R3L5 ({n_r3l5} of 16 participants)"]
    plt.close(fig)


def test_van_der_laan_panels_give_the_range_of_complete_item_sets(scored, raw, descriptives):
    fig = figures.satisfaction_usefulness_figure(descriptives, scored, CFG)
    titles = [ax.get_title() for ax in fig.axes[:2]]
    for title, group in zip(titles, CFG.groups):
        rows = raw[raw["group"] == group]
        complete = pd.concat([rows[USEFULNESS].notna().all(axis=1), rows[SATISFACTION].notna().all(axis=1)])
        per_cell = complete.groupby([pd.concat([rows["hcr"]] * 2), pd.concat([rows["ff"]] * 2),
                                     np.repeat([0, 1], len(rows))]).sum()
        low, high = per_cell.min(), per_cell.max()
        assert title.endswith(f"\nn = {low} per scale and condition" if low == high
                              else f"\nn = {low}-{high} per scale and condition")
    assert titles[0].startswith("Curve cutters (16 participants)")
    plt.close(fig)
