"""``hsc subjective`` end to end: outputs on valid input, a clear error and nothing written otherwise."""

import numpy as np
import pandas as pd
import pytest
import scipy.stats

from pipeline.cli import main

from ._data import small_table, write_table

TABLE_FILES = [
    "subjective_kruskal.csv", "subjective_friedman.csv", "subjective_descriptives.csv",
    "subjective_reliability.csv", "subjective_scores.csv",
]
FIGURE_FILES = ["cars.png", "satisfaction_usefulness.png"]  # PNG: the figures section's default format


def _bad_out_of_range(df):
    df.loc[17, "q4"] = 3
    return df, 18, "q4"


def _bad_missing_condition(df):
    # participant 4 (data rows 25..32) loses its Personalised-0.5 row (index 30)
    assert (df.loc[30, "participant"], df.loc[30, "hcr"], df.loc[30, "ff"]) == (4, "Personalised", 0.5)
    return df.drop(index=30), 25, "hcr/ff"


def _bad_non_numeric(df):
    df.loc[40, "cars"] = "n/a"
    return df, 41, "cars"


@pytest.mark.parametrize("corrupt", [_bad_out_of_range, _bad_missing_condition, _bad_non_numeric])
def test_bad_input_exits_nonzero_names_the_cell_and_writes_nothing(tmp_path, capsys, corrupt):
    df, row, column = corrupt(small_table().astype(object))
    bad = write_table(df, tmp_path / "bad.csv")
    out = tmp_path / "out"
    # an earlier result must survive a failed run untouched
    old = out / "tables" / "subjective_kruskal.csv"
    old.parent.mkdir(parents=True)
    old.write_text("previous result\n")

    status = main(["subjective", "--data", str(bad), "--out-dir", str(out)])

    assert status == 2
    message = capsys.readouterr().err
    assert str(bad) in message and f"row {row}" in message and f"column '{column}'" in message
    assert sorted(p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file()) == ["tables/subjective_kruskal.csv"]
    assert old.read_text() == "previous result\n"


def test_valid_input_writes_every_table_and_figure(tmp_path, capsys):
    df = small_table(seed=4, per_group=4)
    data = write_table(df, tmp_path / "ok.csv")
    out = tmp_path / "out"

    assert main(["subjective", "--data", str(data), "--out-dir", str(out)]) == 0

    for name in TABLE_FILES:
        assert (out / "tables" / name).stat().st_size > 0
    for name in FIGURE_FILES:
        assert (out / "figures" / name).stat().st_size > 1000
    assert not list(out.rglob("*.tmp"))

    kruskal = pd.read_csv(out / "tables" / "subjective_kruskal.csv")
    assert list(kruskal.columns[:7]) == ["measure", "hcr", "ff", "H", "df", "p", "sig"]
    assert list(kruskal.columns[7:9]) == ["n_R3L5", "n_curve_cutters"]  # design.groups order (params.yaml)
    assert len(kruskal) == 3 * 8
    friedman = pd.read_csv(out / "tables" / "subjective_friedman.csv")
    assert list(friedman.columns[:8]) == ["measure", "group", "ff", "chi2", "df", "p", "kendall_w", "n"]
    assert set(friedman["group"]) == {"all", "curve_cutters", "R3L5"} and len(friedman) == 3 * 3 * 2
    descriptives = pd.read_csv(out / "tables" / "subjective_descriptives.csv")
    assert list(descriptives.columns[:10]) == ["measure", "group", "hcr", "ff", "n", "median", "q1", "q3", "iqr", "mean"]
    reliability = pd.read_csv(out / "tables" / "subjective_reliability.csv")
    assert list(reliability.columns[:5]) == ["scale", "hcr", "ff", "alpha", "n"]

    # reference values straight from the input table
    cell = df[(df["hcr"] == "R2L1") & (df["ff"] == 0.92)]
    h_ref, p_ref = scipy.stats.kruskal(*(cell.loc[cell["group"] == g, "cars"] for g in ("curve_cutters", "R3L5")))
    row = kruskal[(kruskal["measure"] == "cars") & (kruskal["hcr"] == "R2L1") & (kruskal["ff"] == 0.92)].iloc[0]
    assert row["H"] == pytest.approx(h_ref, rel=1e-9) and row["p"] == pytest.approx(p_ref, rel=1e-9)
    assert (row["n_curve_cutters"], row["n_R3L5"]) == (4, 4)

    sat = df[["q2", "q4", "q6", "q8"]].mean(axis=1)
    mask = (df["group"] == "R3L5") & (df["hcr"] == "R4L4") & (df["ff"] == 0.5)
    d = descriptives[(descriptives["measure"] == "satisfaction") & (descriptives["group"] == "R3L5")
                     & (descriptives["hcr"] == "R4L4") & (descriptives["ff"] == 0.5)].iloc[0]
    assert d["median"] == pytest.approx(np.median(sat[mask]))
    assert d["iqr"] == pytest.approx(np.subtract(*np.percentile(sat[mask], [75, 25])))

    # Friedman over the four HCRs, all 8 participants, CARS at K = 0.5 (scipy on the input table)
    at_half = df[df["ff"] == 0.5].pivot(index="participant", columns="hcr", values="cars")
    chi2_ref, p_ref = scipy.stats.friedmanchisquare(*(at_half[h] for h in ("R4L4", "R3L5", "R2L1", "Personalised")))
    f = friedman[(friedman["measure"] == "cars") & (friedman["group"] == "all") & (friedman["ff"] == 0.5)].iloc[0]
    assert (f["chi2"], f["p"]) == pytest.approx((chi2_ref, p_ref), rel=1e-9)
    assert f["kendall_w"] == pytest.approx(chi2_ref / (8 * 3), rel=1e-9) and (f["n"], f["df"]) == (8, 3)

    # Cronbach's alpha of usefulness at R4L4-0.92 by its formula
    items = df.loc[(df["hcr"] == "R4L4") & (df["ff"] == 0.92), ["q1", "q3", "q5", "q7", "q9"]].to_numpy(float)
    alpha_ref = 5 / 4 * (1 - items.var(axis=0, ddof=1).sum() / items.sum(axis=1).var(ddof=1))
    r = reliability[(reliability["scale"] == "usefulness") & (reliability["hcr"] == "R4L4")
                    & (reliability["ff"] == 0.92)].iloc[0]
    assert r["alpha"] == pytest.approx(alpha_ref, rel=1e-9) and r["n"] == 8

    # one score row per input row: usefulness = mean of q1, q3, q5, q7, q9; CARS as given
    scores = pd.read_csv(out / "tables" / "subjective_scores.csv")
    assert len(scores) == len(df)
    np.testing.assert_allclose(scores["usefulness"], df[["q1", "q3", "q5", "q7", "q9"]].mean(axis=1), rtol=1e-12)
    np.testing.assert_allclose(scores["satisfaction"], sat, rtol=1e-12)
    assert scores["cars"].tolist() == df["cars"].tolist()
