"""Follow-ups of the subjective tests: pairwise Wilcoxon (HCR and FF), Dunn, Holm over the Kruskal-Wallis table.

References are computed from the raw questionnaire table with pandas, scipy.stats.wilcoxon,
scipy.stats.rankdata and statsmodels' multipletests, not with the pipeline's statistics.
"""

import numpy as np
import pandas as pd
import pytest
import scipy.stats
from statsmodels.stats.multitest import multipletests

from ._data import DEMO_DESIGN, small_table
from .test_subjective_design import CFG, THREE, lab_table

from pipeline.subjective.tables import run_subjective

SATISFACTION = ["q2", "q4", "q6", "q8"]


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    root = tmp_path_factory.mktemp("followups")
    df = small_table(seed=4, per_group=7)
    df.to_csv(root / "q.csv", index=False)
    written = run_subjective(CFG, DEMO_DESIGN, root / "q.csv", root / "tables", root / "figures")
    df = df.assign(satisfaction=df[SATISFACTION].mean(axis=1))
    return df, {k: pd.read_csv(v) for k, v in written.items() if str(v).endswith(".csv")}


def _wilcoxon(a: np.ndarray, b: np.ndarray):
    d = a - b
    res = scipy.stats.wilcoxon(d[d != 0], correction=True, method="asymptotic")
    return res.pvalue, np.median(d)


def test_hcr_pairs_after_each_friedman_equal_scipy_with_holm(demo):
    df, tables = demo
    wil = tables["wilcoxon"]
    hcrs = DEMO_DESIGN.within["hcr"]
    for group in ("all", "curve_cutters"):
        members = df if group == "all" else df[df["group"] == group]
        wide = members[members["ff"] == 0.92].pivot(index="participant", columns="hcr", values="cars")[hcrs]
        family = wil[(wil["measure"] == "cars") & (wil["factor"] == "hcr") & (wil["group"] == group) & (wil["ff"] == 0.92)]
        assert len(family) == 6 and family["hcr"].isna().all()
        ps, medians = [], []
        for a, b in zip(family["level_a"], family["level_b"]):
            p, med = _wilcoxon(wide[a].to_numpy(float), wide[b].to_numpy(float))
            ps.append(p)
            medians.append(med)
        np.testing.assert_allclose(family["p"], ps, rtol=1e-10)
        np.testing.assert_allclose(family["estimate"], medians)
        np.testing.assert_allclose(family["p_adj"], multipletests(ps, method="holm")[1], rtol=1e-10)
        assert family["level_a"].tolist()[:3] == ["R4L4", "R4L4", "R4L4"]


def test_ff_comparison_per_hcr_and_group(demo):
    df, tables = demo
    wil = tables["wilcoxon"]
    row = wil[(wil["measure"] == "satisfaction") & (wil["factor"] == "ff") & (wil["group"] == "R3L5") & (wil["hcr"] == "R2L1")]
    assert len(row) == 1 and row["ff"].isna().all()
    row = row.iloc[0]
    assert (str(row["level_a"]), str(row["level_b"])) == ("0.5", "0.92")
    members = df[(df["group"] == "R3L5") & (df["hcr"] == "R2L1")]
    wide = members.pivot(index="participant", columns="ff", values="satisfaction")
    p, med = _wilcoxon(wide[0.5].to_numpy(), wide[0.92].to_numpy())
    assert row["p"] == pytest.approx(p, rel=1e-10) and row["p_adj"] == pytest.approx(p, rel=1e-10)  # one pair
    assert row["estimate"] == pytest.approx(med)
    d = wide[0.5] - wide[0.92]
    assert row["n"] == int((d != 0).sum())


def test_kruskal_table_has_holm_over_all_its_tests(demo):
    _, tables = demo
    kw = tables["kruskal"]
    assert len(kw) == 24  # 3 measures x 8 conditions: Tables VIII-X
    np.testing.assert_allclose(kw["p_holm"], multipletests(kw["p"], method="holm")[1], rtol=1e-10)
    assert "dunn" not in tables  # two groups: the Kruskal-Wallis test is the pair's test


def test_dunn_with_three_groups_by_hand(tmp_path):
    df = lab_table(THREE, {"A": 4, "B": 3, "C": 5})
    df.to_csv(tmp_path / "q.csv", index=False)
    written = run_subjective(CFG, THREE, tmp_path / "q.csv", tmp_path / "tables", tmp_path / "figures")
    dunn = pd.read_csv(written["dunn"])
    assert len(dunn) == 3 * 6 * 3  # 3 measures x 6 conditions x 3 group pairs
    cell = df[(df["assist"] == "mid") & (df["gain"].astype(float) == 2.0)]
    x = cell["cars"].to_numpy(float)
    ranks = scipy.stats.rankdata(x)
    n = len(x)
    _, t = np.unique(x, return_counts=True)
    var = n * (n + 1) / 12 - (t**3 - t).sum() / (12 * (n - 1))
    mean_rank = {g: ranks[(cell["group"] == g).to_numpy()].mean() for g in "ABC"}
    size = cell["group"].value_counts()
    rows = dunn[(dunn["measure"] == "cars") & (dunn["assist"] == "mid") & (dunn["gain"] == 2)]
    zs = [(mean_rank[a] - mean_rank[b]) / np.sqrt(var * (1 / size[a] + 1 / size[b])) for a, b in zip(rows["level_a"], rows["level_b"])]
    np.testing.assert_allclose(rows["z"], zs, rtol=1e-12)
    ps = 2 * scipy.stats.norm.sf(np.abs(zs))
    np.testing.assert_allclose(rows["p_adj"], multipletests(ps, method="holm")[1], rtol=1e-10)
