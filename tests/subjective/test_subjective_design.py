"""The subjective stage on designs unlike the thesis's: 3 groups, other factor names, 1 group.

References are computed here from the input table with plain pandas and scipy.stats, not with
the pipeline's readers or statistics.
"""

import matplotlib.pyplot as plt
from matplotlib.collections import PathCollection
from matplotlib.colors import to_hex
import numpy as np
import pandas as pd
import pytest
import scipy.stats

from pipeline.config import parse_params
from pipeline.errors import PipelineError
from pipeline.experiment import DesignConfig
from pipeline.subjective import analysis, figures
from pipeline.subjective.config import Config
from pipeline.subjective.questionnaire import participants_per_group, read_questionnaires, score_van_der_laan
from pipeline.subjective.tables import run_subjective

CFG = Config()
ITEMS = [f"q{i}" for i in range(1, 10)]
SATISFACTION = ["q2", "q4", "q6", "q8"]
THREE = DesignConfig(groups=["A", "B", "C"], within={"assist": ["low", "mid", "high"], "gain": [1, 2]}, training=[])
SOLO = DesignConfig(groups=["solo"], within={"assist": ["low", "mid", "high"]}, training=[], sessions={"manual": None, "haptic": 1})


def lab_table(design, sizes: dict[str, int], seed: int = 3, gain_text=("1.0", "2")) -> pd.DataFrame:
    """Complete answers of every participant at every condition (gains written as '1.0' and '2')."""
    rng = np.random.default_rng(seed)
    rows, number = [], 100
    factors = design.factors
    for group, size in sizes.items():
        for _ in range(size):
            number += 1
            for assist in design.within["assist"]:
                for gain in (design.within.get("gain") and gain_text) or [None]:
                    row = {"participant": number, "group": group, "assist": assist}
                    if gain is not None:
                        row["gain"] = gain
                    row |= {"cars": int(rng.integers(1, 11)), "confidence": "ABC"[int(rng.integers(0, 3))],
                            **{q: int(rng.integers(-2, 3)) for q in ITEMS}}
                    rows.append(row)
    return pd.DataFrame(rows, columns=["participant", "group", *factors, "cars", "confidence", *ITEMS])


@pytest.fixture(scope="module")
def three_groups(tmp_path_factory):
    root = tmp_path_factory.mktemp("three")
    df = lab_table(THREE, {"A": 4, "B": 3, "C": 5})
    df.to_csv(root / "questionnaires.csv", index=False)
    # participants.csv: C had 6 drivers, one without answers; a day-1-only driver has no group
    ids = df.groupby("participant")["group"].first()
    parts = pd.concat([ids, pd.Series({999: "C", 998: ""})]).rename("group").rename_axis("participant").reset_index()
    parts.to_csv(root / "participants.csv", index=False)
    written = run_subjective(CFG, THREE, root / "questionnaires.csv", root / "tables", root / "figures",
                             participants=root / "participants.csv")
    return df, root, written


def _gain(value) -> float:
    return float(value)


def test_three_groups_kruskal_equals_scipy(three_groups):
    df, root, _ = three_groups
    kruskal = pd.read_csv(root / "tables" / "subjective_kruskal.csv")
    assert list(kruskal.columns) == ["measure", "assist", "gain", "H", "df", "p", "sig", "n_A", "n_B", "n_C", "note", "p_holm"]
    assert len(kruskal) == 3 * 3 * 2 and (kruskal["df"] == 2).all()
    df = df.assign(gain=df["gain"].map(_gain), satisfaction=df[SATISFACTION].mean(axis=1))
    for measure in ("cars", "satisfaction"):
        for assist in ("low", "mid", "high"):
            for gain in (1.0, 2.0):
                cell = df[(df["assist"] == assist) & (df["gain"] == gain)]
                h_ref, p_ref = scipy.stats.kruskal(*(cell.loc[cell["group"] == g, measure] for g in "ABC"))
                row = kruskal[(kruskal["measure"] == measure) & (kruskal["assist"] == assist) & (kruskal["gain"] == gain)].iloc[0]
                assert (row["H"], row["p"]) == pytest.approx((h_ref, p_ref), rel=1e-12)
                assert (row["n_A"], row["n_B"], row["n_C"]) == (4, 3, 5)


def test_three_groups_friedman_across_the_first_factor_equals_scipy(three_groups):
    df, root, _ = three_groups
    friedman = pd.read_csv(root / "tables" / "subjective_friedman.csv")
    assert list(friedman.columns) == ["measure", "group", "gain", "chi2", "df", "p", "kendall_w", "n", "n_excluded", "sig", "note",
                                       "across", "across_reason"]
    assert friedman["group"].unique().tolist() == ["all", "A", "B", "C"]
    assert len(friedman) == 3 * 4 * 2 and (friedman["df"] == 2).all()
    df = df.assign(gain=df["gain"].map(_gain), satisfaction=df[SATISFACTION].mean(axis=1))
    for group, members in (("all", df), ("C", df[df["group"] == "C"]), ("B", df[df["group"] == "B"])):
        for gain in (1.0, 2.0):
            for measure in ("cars", "satisfaction"):
                wide = members[members["gain"] == gain].pivot(index="participant", columns="assist", values=measure)
                chi2_ref, p_ref = scipy.stats.friedmanchisquare(wide["low"], wide["mid"], wide["high"])
                row = friedman[(friedman["measure"] == measure) & (friedman["group"] == group) & (friedman["gain"] == gain)].iloc[0]
                assert (row["chi2"], row["p"]) == pytest.approx((chi2_ref, p_ref), rel=1e-12)
                assert row["n"] == len(wide) and row["kendall_w"] == pytest.approx(chi2_ref / (len(wide) * 2), rel=1e-12)


def test_three_groups_descriptives_and_scores_in_design_order(three_groups):
    df, root, _ = three_groups
    desc = pd.read_csv(root / "tables" / "subjective_descriptives.csv")
    assert desc["group"].unique().tolist() == ["A", "B", "C", "all"]
    # gains written 1.0 / 2 in the file are the declared levels 1 and 2, written as declared
    assert desc["gain"].unique().tolist() == [1, 2]
    cell = df[(df["group"] == "B") & (df["assist"] == "high") & (df["gain"] == "2")]["cars"]
    row = desc[(desc["measure"] == "cars") & (desc["group"] == "B") & (desc["assist"] == "high") & (desc["gain"] == 2)].iloc[0]
    assert (row["n"], row["median"], row["mean"]) == (3, np.median(cell), pytest.approx(cell.mean()))
    scores = pd.read_csv(root / "tables" / "subjective_scores.csv")
    assert list(scores.columns) == ["participant", "group", "assist", "gain", "cars", "confidence", "usefulness", "satisfaction"]
    assert len(scores) == len(df)


def test_three_groups_figures_name_the_incomplete_group(three_groups):
    df, root, written = three_groups
    for key in ("cars_png", "satisfaction_usefulness_png"):
        assert written[key].stat().st_size > 1000
    design_table = read_questionnaires(root / "questionnaires.csv", THREE)
    scored = score_van_der_laan(design_table, CFG)
    parts = pd.read_csv(root / "participants.csv", dtype=str, keep_default_na=False)
    sample = parts.set_index("participant")["group"].replace("", None)
    expected = participants_per_group(scored, THREE, sample)
    assert expected == {"A": 4, "B": 3, "C": 6}  # counted from participants.csv
    desc = analysis.descriptives(scored, CFG, THREE)
    fig = figures.cars_figure(scored, desc, CFG, THREE, expected)
    ax = fig.axes[0]
    assert fig.get_suptitle().endswith("\nC group incomplete: 5 of 6 participants")
    assert [h.get_label() for h in ax.get_legend().legend_handles][:3] == [
        "A (4 participants)", "B (3 participants)", "C (5 of 6 participants)"]
    colours = figures.group_colours(THREE)
    points = [c for c in ax.collections if isinstance(c, PathCollection)]
    # one scatter per condition and group, in group order, each in its group's colour
    assert len(points) == 6 * 3
    for i, c in enumerate(points):
        assert to_hex(c.get_facecolor()[0], keep_alpha=False) == colours["ABC"[i % 3]].lower()
    assert len({colours[g] for g in "ABC"}) == 3
    # counts under each cluster: conditions in design order (assist slowest), groups A, B, C
    assert [t.get_text() for t in ax.texts][:6] == ["4", "3", "5", "4", "3", "5"]
    plt.close(fig)
    fig = figures.satisfaction_usefulness_figure(desc, scored, CFG, THREE, expected)
    assert [a.get_title().split("\n")[0] for a in fig.axes[:3]] == ["A (4 participants)", "B (3 participants)", "C (5 of 6 participants)"]
    plt.close(fig)


def _error(tmp_path, df, design, participants=None):
    path = tmp_path / "q.csv"
    df.to_csv(path, index=False)
    with pytest.raises(PipelineError) as info:
        run_subjective(CFG, design, path, tmp_path / "t", tmp_path / "f", participants=participants)
    assert info.value.file == str(path)
    assert not (tmp_path / "t").exists() and not (tmp_path / "f").exists()
    return info.value


def test_a_typo_in_the_group_names_the_row_and_the_declared_groups(tmp_path):
    df = lab_table(THREE, {"A": 2, "B": 2, "C": 2}).astype(object)
    df.loc[13, "group"] = "c"  # data row 14 (a typo of C): no silent fourth group
    err = _error(tmp_path, df, THREE)
    assert (err.row, err.column) == (14, "group")
    assert "unknown group 'c'" in err.message and "A, B, C" in err.message and "design.groups" in err.message


def test_an_undeclared_level_names_the_row_and_the_declared_levels(tmp_path):
    df = lab_table(THREE, {"A": 2, "B": 2, "C": 2}).astype(object)
    df.loc[4, "assist"] = "medium"
    df.loc[8, "gain"] = "3"
    err = _error(tmp_path, df, THREE)
    assert (err.row, err.column) == (5, "assist") and "low, mid, high" in err.message
    df.loc[4, "assist"] = "mid"
    err = _error(tmp_path, df, THREE)
    assert (err.row, err.column) == (9, "gain") and "unknown gain '3'" in err.message and "1, 2" in err.message


def test_a_missing_factor_column_is_named(tmp_path):
    err = _error(tmp_path, lab_table(THREE, {"A": 2, "B": 2, "C": 2}).drop(columns="gain"), THREE)
    assert err.column == "gain" and "missing column" in err.message and "design.within" in err.hint


def test_participants_csv_must_agree_with_the_questionnaires(tmp_path):
    df = lab_table(THREE, {"A": 2, "B": 2, "C": 2})
    parts = tmp_path / "participants.csv"
    groups = df.groupby("participant")["group"].first()
    groups.drop(index=103).rename_axis("participant").reset_index().to_csv(parts, index=False)
    err = _error(tmp_path, df, THREE, participants=parts)
    assert "participant 103 is not in participants.csv" in err.message and err.row == 2 * 6 + 1
    groups.replace({"B": "A"}).rename_axis("participant").reset_index().to_csv(parts, index=False)
    err = _error(tmp_path, df, THREE, participants=parts)
    assert err.column == "group" and "participant 103 is in group 'B' here but 'A' in participants.csv" in err.message


def test_one_group_design_without_a_group_column(tmp_path):
    df = lab_table(SOLO, {"solo": 6}).drop(columns="group")
    path = tmp_path / "q.csv"
    df.to_csv(path, index=False)
    written = run_subjective(CFG, SOLO, path, tmp_path / "tables", tmp_path / "figures")
    kruskal = pd.read_csv(written["kruskal"])
    assert list(kruskal.columns) == ["measure", "assist", "H", "df", "p", "sig", "n_solo", "note", "p_holm"]
    assert kruskal["H"].isna().all() and kruskal["p"].isna().all() and (kruskal["df"] == 0).all()
    assert (kruskal["note"] == "one group (solo) in the design: no between-group test").all() and (kruskal["n_solo"] == 6).all()
    friedman = pd.read_csv(written["friedman"])
    assert list(friedman.columns) == ["measure", "group", "chi2", "df", "p", "kendall_w", "n", "n_excluded", "sig", "note",
                                       "across", "across_reason"]
    assert friedman["group"].tolist() == ["all"] * 3
    for measure in ("cars", "usefulness"):
        use = df.assign(usefulness=df[["q1", "q3", "q5", "q7", "q9"]].mean(axis=1))
        wide = use.pivot(index="participant", columns="assist", values=measure)
        chi2_ref, p_ref = scipy.stats.friedmanchisquare(wide["low"], wide["mid"], wide["high"])
        row = friedman[friedman["measure"] == measure].iloc[0]
        assert (row["chi2"], row["p"], row["n"]) == (pytest.approx(chi2_ref, rel=1e-12), pytest.approx(p_ref, rel=1e-12), 6)
    desc = pd.read_csv(written["descriptives"])
    assert desc["group"].unique().tolist() == ["all"] and len(desc) == 3 * 3
    assert written["cars_png"].stat().st_size > 1000 and written["satisfaction_usefulness_png"].stat().st_size > 1000


def test_first_factor_with_two_levels_gives_no_friedman_but_a_note(tmp_path):
    design = DesignConfig(groups=["A", "B"], within={"gain": [1, 2], "assist": ["low", "mid", "high"]}, training=[])
    df = lab_table(THREE, {"A": 3, "B": 3})
    scored = score_van_der_laan(read_questionnaires(_write(tmp_path, df), design), CFG)
    table = analysis.friedman_within(scored, CFG, design)
    assert list(table.columns[:3]) == ["measure", "group", "assist"] and len(table) == 3 * 3 * 3
    assert table["chi2"].isna().all() and (table["df"] == 1).all() and (table["n"] == table["group"].map({"all": 6, "A": 3, "B": 3})).all()
    assert (table["note"] == "gain has 2 levels; the Friedman test needs at least 3").all()


def _write(tmp_path, df):
    path = tmp_path / "q.csv"
    df.to_csv(path, index=False)
    return path


def test_a_group_called_all_is_refused(tmp_path):
    design = DesignConfig(groups=["all", "B"], within={"assist": ["low", "mid", "high"]}, training=[])
    with pytest.raises(PipelineError, match="'all'"):
        read_questionnaires(tmp_path / "q.csv", design)


@pytest.mark.parametrize(("key", "new"), [("groups", "design.groups"), ("hcrs", "design.within"), ("ff_gains", "design.within"),
                                          ("participants_per_group", "participants.csv")])
def test_old_subjective_design_keys_name_their_new_place(key, new):
    with pytest.raises(PipelineError) as info:
        parse_params({"subjective": {key: []}})
    assert f"'subjective.{key}' is now '{new}" in info.value.message
