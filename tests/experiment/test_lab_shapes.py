"""Three lab experiments unlike the thesis's, each made with `hsc init` + params only (issue 23).

The shapes and their generated truth are in :mod:`tests.experiment.lab_shapes`: factor names,
levels, groups, roles, sessions, columns, units and text formats of the labs, SYNTHETIC logs
whose condition table is known in advance. In each project, `hsc run` must give

* the condition table = the truth computed by pandas from the generated torques;
* the mixed ANOVA of the left-curve driver torque = R afex, its pairwise contrasts = emmeans
  (tests/fixtures/lab_shapes/, made by make_data.py + make_fixtures.R from the same truth);
* the Friedman tests across the declared factor = scipy, the Kruskal-Wallis tests = scipy;
* a report naming the lab's factors, levels and groups, without the simulation section and
  without the thesis's labels.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from tests.experiment.lab_shapes import SHAPES, make_project, truth_table

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures" / "lab_shapes"
THESIS_LABELS = ("R4L4", "R3L5", "R2L1", "curve_cutters", "METHOD.md section")
pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("lab_shapes")]  # one worker makes each project once


@pytest.fixture(scope="module", params=list(SHAPES))
def project(request, tmp_path_factory):
    shape = SHAPES[request.param]
    folder = make_project(shape, tmp_path_factory.mktemp(shape.name) / "lab")
    from tests.experiment.lab_shapes import hsc

    log = hsc(["run"], cwd=folder)
    return shape, folder, log.stdout + log.stderr


def _typed(table: pd.DataFrame, shape) -> pd.DataFrame:
    """Factor columns as the design declares them (numbers for the gains), ids as text."""
    out = table.copy()
    out["participant"] = out["participant"].astype(str)
    for factor, levels in shape.within.items():
        out[factor] = out[factor].astype(float) if isinstance(levels[0], float) else out[factor].astype(str)
    return out


def test_condition_table_is_the_generated_truth(project):
    shape, folder, _ = project
    cond = _typed(pd.read_csv(folder / "data/processed/condition_metrics.csv", dtype={"participant": str}), shape)
    assert list(cond.columns[:2 + len(shape.factors)]) == ["participant", "group", *shape.factors]
    for other in {"hcr", "ff"} - set(shape.factors):
        assert other not in cond.columns
    truth = truth_table(shape)
    keys = ["participant", "group", *shape.factors, "direction"]
    for phase in ("prepositioning", "curve"):
        got = cond[cond["phase"] == phase].set_index(keys)["driver_torque_nm"].sort_index()
        want = truth.set_index(keys)["driver_torque_nm"].sort_index()
        assert got.index.equals(want.index)
        np.testing.assert_allclose(got.to_numpy(), want.to_numpy(), rtol=1e-12, atol=0)
    # the training runs are left out; every measured cell has its curves of that direction
    assert (cond["n_curves"] == 2).all()


def test_fixture_data_is_this_truth(project):
    """The R fixtures were fitted on exactly the table the generator makes (no drift)."""
    shape = project[0]
    data = _typed(pd.read_csv(FIXTURES / f"{shape.name}_data.csv", dtype={"participant": str}), shape)
    truth = truth_table(shape)
    left = truth[truth["direction"] == "left"].drop(columns="direction").reset_index(drop=True)
    pd.testing.assert_frame_equal(data, _typed(left, shape), check_exact=True)


def _anova_rows(folder: Path, phase: str = "curve") -> pd.DataFrame:
    anova = pd.read_csv(folder / "reports/tables/objective_anova.csv")
    rows = anova[(anova["measure"] == "driver_torque_nm") & (anova["direction"] == "left") & (anova["phase"] == phase)]
    return rows.reset_index(drop=True)


@pytest.mark.parametrize("phase", ["prepositioning", "curve"])
def test_anova_equals_afex(project, phase):
    shape, folder, _ = project
    ref = pd.read_csv(FIXTURES / f"{shape.name}_afex.csv")
    ours = _anova_rows(folder, phase)
    assert list(ours["effect"]) == list(ref["effect"])
    for col in ("df1", "df2", "F", "p", "pes", "ges"):
        np.testing.assert_allclose(ours[col].to_numpy(float), ref[col].to_numpy(float), rtol=1e-9, err_msg=col)
    for col in ("mauchly_w", "mauchly_p", "eps_gg", "p_gg"):
        has = ref[col].notna().to_numpy()
        np.testing.assert_allclose(ours.loc[has, col].to_numpy(float), ref.loc[has, col].to_numpy(float), rtol=1e-9, err_msg=col)
    if len(shape.factors) == 3:
        assert any(e.count(":") == 2 + (len(shape.groups) > 1) for e in ours["effect"])  # the 3-way (x group) term


def _by_text(by) -> str:
    return "" if not isinstance(by, str) else by.replace(" ", "")


def test_pairwise_equals_emmeans(project):
    shape, folder, _ = project
    ref = pd.read_csv(FIXTURES / f"{shape.name}_pairs.csv", dtype=str, keep_default_na=False)
    ref = ref[ref["adjust"] == "holm"]
    pairs = pd.read_csv(folder / "reports/tables/objective_pairwise.csv", dtype=str, keep_default_na=False)
    pairs = pairs[(pairs["measure"] == "driver_torque_nm") & (pairs["direction"] == "left") & (pairs["phase"] == "curve")]
    key = lambda t: list(zip(t["spec"], t["by"].map(_by_text), t["level_a"], t["level_b"]))  # noqa: E731
    ours = pairs.set_index(pd.MultiIndex.from_tuples(key(pairs)))
    want = ref.set_index(pd.MultiIndex.from_tuples(key(ref)))
    assert set(want.index) <= set(ours.index), sorted(set(want.index) - set(ours.index))[:5]
    ours = ours.loc[want.index]
    for col in ("estimate", "se", "df", "t"):
        np.testing.assert_allclose(ours[col].astype(float), want[col].astype(float), rtol=1e-9, err_msg=col)
    np.testing.assert_allclose(ours["p_adj"].astype(float), want["p_adj"].astype(float), rtol=1e-9)


def test_friedman_across_the_declared_factor_equals_scipy(project):
    shape, folder, _ = project
    across = shape.friedman_factor
    table = pd.read_csv(folder / "reports/tables/subjective_friedman.csv")
    assert set(table["across"].dropna()) == {across}
    answers = pd.read_csv(folder / "data/raw/questionnaires.csv", dtype={"participant": str})
    others = [f for f in shape.factors if f != across]
    rows = table[(table["measure"] == "cars") & (table["group"] == "all")]
    assert len(rows) == int(np.prod([len(shape.within[f]) for f in others]))
    for _, row in rows.iterrows():
        cell = answers
        for f in others:
            cell = cell[np.isclose(cell[f], float(row[f]))] if isinstance(shape.within[f][0], float) else cell[cell[f] == row[f]]
        wide = cell.pivot(index="participant", columns=across, values="cars")
        wide = wide[[level for level in shape.within[across]]].dropna()
        chi2, p = stats.friedmanchisquare(*[wide[c].to_numpy() for c in wide.columns])
        assert row["chi2"] == pytest.approx(chi2, rel=1e-12) and row["p"] == pytest.approx(p, rel=1e-12)


def test_kruskal_wallis_equals_scipy(project):
    shape, folder, _ = project
    if len(shape.groups) < 2:
        pytest.skip("one group: no between-group test")
    kw = pd.read_csv(folder / "reports/tables/subjective_kruskal.csv")
    answers = pd.read_csv(folder / "data/raw/questionnaires.csv", dtype={"participant": str})
    condition = shape.conditions()[-1]
    row = kw[kw["measure"] == "cars"]
    cell = answers
    for f, level in condition.items():
        row = row[np.isclose(row[f], level)] if isinstance(level, float) else row[row[f] == level]
        cell = cell[np.isclose(cell[f], level)] if isinstance(level, float) else cell[cell[f] == level]
    h, p = stats.kruskal(*[g["cars"].to_numpy() for _, g in cell.groupby("group")])
    assert row["H"].item() == pytest.approx(h, rel=1e-12) and row["p"].item() == pytest.approx(p, rel=1e-12)


def test_report_names_the_lab_and_nothing_of_the_thesis(project):
    shape, folder, _ = project
    html = (folder / "reports/index.html").read_text(encoding="utf-8")
    for name in [*shape.factors, *shape.groups, *(str(v) for levels in shape.within.values() for v in levels)]:
        assert name in html, name
    body = html.split('id="parameters"')[0]
    for label in THESIS_LABELS:
        assert label not in body, label
    assert "simulation" not in body.lower() or "no simulation" in body.lower()
    assert not (folder / "reports/tables/simulation_conflicts.csv").exists()
