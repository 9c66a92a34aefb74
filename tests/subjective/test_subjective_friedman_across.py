"""Friedman across a declared factor: by the option, by the reference role, by the first factor.

Factor names are unlike the thesis's. References are computed here from the generated table
with plain pandas and scipy.stats.friedmanchisquare, not with the pipeline's statistics.
"""

import itertools

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest
import scipy.stats

from pipeline.errors import PipelineError
from pipeline.experiment import DesignConfig, level_text
from pipeline.subjective import analysis, figures
from pipeline.subjective.config import Config, friedman_across
from pipeline.subjective.questionnaire import read_questionnaires, score_van_der_laan
from pipeline.subjective.tables import run_subjective

ITEMS = [f"q{i}" for i in range(1, 10)]
USEFULNESS = ["q1", "q3", "q5", "q7", "q9"]


def answers(design, sizes: dict[str, int], seed: int = 11) -> pd.DataFrame:
    """Complete random answers of every participant at every condition of ``design``."""
    rng = np.random.default_rng(seed)
    rows, number = [], 0
    for group, size in sizes.items():
        for _ in range(size):
            number += 1
            for condition in itertools.product(*design.within.values()):
                rows.append({"participant": number, "group": group, **dict(zip(design.factors, condition)),
                             "cars": int(rng.integers(1, 11)), "confidence": "ABC"[int(rng.integers(0, 3))],
                             **{q: int(rng.integers(-2, 3)) for q in ITEMS}})
    return pd.DataFrame(rows)


def scipy_friedman(df: pd.DataFrame, measure: str, across: str, levels: list, at: dict) -> tuple[float, float]:
    """scipy's Friedman chi2 and p across ``across`` for the rows at the levels ``at`` of the other factors."""
    rows = df
    for factor, level in at.items():
        rows = rows[rows[factor] == level]
    wide = rows.pivot(index="participant", columns=across, values=measure)[levels]
    res = scipy.stats.friedmanchisquare(*(wide[c] for c in levels))
    return res.statistic, res.pvalue


def _run(tmp_path, design, cfg, df):
    path = tmp_path / "q.csv"
    df.to_csv(path, index=False)
    written = run_subjective(cfg, design, path, tmp_path / "tables", tmp_path / "figures")
    return pd.read_csv(written["friedman"]), pd.read_csv(written["wilcoxon"]), written


def _check_against_scipy(friedman, df, design, across):
    others = [f for f in design.factors if f != across]
    levels = list(design.within[across])
    df = df.assign(usefulness=df[USEFULNESS].mean(axis=1))
    checked = 0
    for measure in ("cars", "usefulness"):
        for rest in itertools.product(*(design.within[f] for f in others)):
            at = dict(zip(others, rest))
            chi2, p = scipy_friedman(df, measure, across, levels, at)
            row = friedman[(friedman["measure"] == measure) & (friedman["group"] == "all")]
            for factor, level in at.items():
                row = row[row[factor].astype(str) == level_text(level)]  # levels as the tables write them
            assert len(row) == 1
            assert row["chi2"].iloc[0] == pytest.approx(chi2, rel=1e-12)
            assert row["p"].iloc[0] == pytest.approx(p, rel=1e-12)
            checked += 1
    assert checked == 2 * int(np.prod([len(design.within[f]) for f in others]))


def test_by_option_a_later_factor(tmp_path):
    design = DesignConfig(groups=["novice", "expert"], within={"speed": ["slow", "mid", "fast"], "assist": ["off", "weak", "strong"]},
                          training=[])
    cfg = Config(friedman_across="assist")
    df = answers(design, {"novice": 4, "expert": 5})
    friedman, wilcoxon, _ = _run(tmp_path, design, cfg, df)
    assert list(friedman.columns[:3]) == ["measure", "group", "speed"] and "assist" not in friedman.columns
    assert set(friedman["across"]) == {"assist"} and set(friedman["across_reason"]) == {"option"}
    _check_against_scipy(friedman, df, design, "assist")
    # the follow-ups are the option's factor, listed first
    assert wilcoxon["factor"].drop_duplicates().tolist() == ["assist", "speed"]
    assert set(wilcoxon.loc[wilcoxon["friedman_followup"], "factor"]) == {"assist"}
    assert not wilcoxon.loc[wilcoxon["factor"] == "speed", "friedman_followup"].any()


def test_by_role_even_when_written_second(tmp_path):
    # YAML writers that sort keys put `gain_level` before `path`: the role, not the order, decides
    design = DesignConfig(groups=["solo"], within={"gain_level": ["g1", "g2"], "path": ["inner", "centre", "outer"]},
                          roles={"reference": "path", "gain": "gain_level"}, training=[], sessions={"manual": None, "haptic": 1})
    cfg = Config()
    df = answers(design, {"solo": 7}).drop(columns="group")
    friedman, wilcoxon, written = _run(tmp_path, design, cfg, df)
    assert set(friedman["across"]) == {"path"} and set(friedman["across_reason"]) == {"role"}
    assert friedman["gain_level"].tolist() == ["g1", "g2"] * 3
    _check_against_scipy(friedman, df, design, "path")
    assert wilcoxon["factor"].drop_duplicates().tolist() == ["path", "gain_level"]
    assert written["cars_png"].stat().st_size > 1000


def test_by_first_factor_as_written(tmp_path):
    design = DesignConfig(groups=["x", "y"], within={"load": ["lo", "mid", "hi"], "noise": ["on", "off"]}, training=[])
    friedman, _, _ = _run(tmp_path, design, Config(), df := answers(design, {"x": 5, "y": 4}))
    assert set(friedman["across"]) == {"load"} and set(friedman["across_reason"]) == {"first_factor"}
    _check_against_scipy(friedman, df, design, "load")


def test_three_factors_across_the_middle_one(tmp_path):
    design = DesignConfig(groups=["g"], within={"a": [1, 2], "b": ["u", "v", "w", "z"], "c": ["p", "q"]}, training=[],
                          sessions={"manual": None, "haptic": 1})
    df = answers(design, {"g": 6}).drop(columns="group")
    friedman, _, _ = _run(tmp_path, design, Config(friedman_across="b"), df)
    assert list(friedman.columns[:4]) == ["measure", "group", "a", "c"] and len(friedman) == 3 * 2 * 2
    _check_against_scipy(friedman, df, design, "b")


def test_an_undeclared_factor_is_an_error_naming_the_option(tmp_path):
    design = DesignConfig(groups=["g"], within={"load": ["lo", "mid", "hi"]}, training=[], sessions={"manual": None, "haptic": 1})
    with pytest.raises(PipelineError, match=r"subjective.friedman_across names 'hcr', not a within factor of design.within \(load\)"):
        friedman_across(Config(friedman_across="hcr"), design)
    path = tmp_path / "q.csv"
    answers(design, {"g": 3}).drop(columns="group").to_csv(path, index=False)
    with pytest.raises(PipelineError, match="subjective.friedman_across"):
        run_subjective(Config(friedman_across="hcr"), design, path, tmp_path / "tables", tmp_path / "figures")
    assert not (tmp_path / "tables").exists()


@pytest.mark.parametrize("cfg, roles, factor, reason, sentence", [
    (Config(friedman_across="noise"), {}, "noise", "option", "Friedman tests ran across noise, named by subjective.friedman_across."),
    (Config(), {"reference": "noise"}, "noise", "role",
     "Friedman tests ran across noise, the reference factor (design.roles.reference)."),
    (Config(), {}, "load", "first_factor", "Friedman tests ran across load, the first within factor of design.within"),
])
def test_the_choice_and_its_sentence(cfg, roles, factor, reason, sentence):
    design = DesignConfig(groups=["g"], within={"load": ["lo", "mid", "hi"], "noise": ["on", "off", "loud"]}, roles=roles,
                          training=[], sessions={"manual": None, "haptic": 1})
    choice = friedman_across(cfg, design)
    assert (choice.factor, choice.reason) == (factor, reason)
    assert choice.sentence.startswith(sentence)


def test_figures_colour_the_levels_of_the_friedman_factor(tmp_path):
    design = DesignConfig(groups=["x", "y"], within={"noise": ["on", "off"], "load": ["lo", "mid", "hi"]}, training=[])
    cfg = Config(friedman_across="load")
    path = tmp_path / "q.csv"
    answers(design, {"x": 4, "y": 4}).to_csv(path, index=False)
    scored = score_van_der_laan(read_questionnaires(path, design), cfg)
    desc = analysis.descriptives(scored, cfg, design)
    fig = figures.satisfaction_usefulness_figure(desc, scored, cfg, design, {"x": 4, "y": 4})
    try:
        labels = [t.get_text() for t in fig.legends[0].get_texts()]
        assert fig.legends[0].get_title().get_text() == "load / noise"
        assert labels == ["lo", "mid", "hi", "noise = on", "noise = off"]
    finally:
        plt.close(fig)
    fig = figures.cars_figure(scored, desc, cfg, design, {"x": 4, "y": 4})
    try:
        ax = fig.axes[0]
        # outer groups: the levels of load; inside each: noise's levels
        assert [t.get_text() for t in ax.get_xticklabels()] == ["on", "off"] * 3
        assert ax.get_xlabel() == "noise within each load"
    finally:
        plt.close(fig)
