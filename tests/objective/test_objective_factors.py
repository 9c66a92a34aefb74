"""The objective stage with a lab's own factors: other names, three gain levels, three within factors, no gain role.

Each table is checked against an independent computation written here (pandas on the
condition table) or against R: the three-within design is the afex / emmeans fixture
``tests/fixtures/anova/mixed_2x3x2_*`` (tests/fixtures/anova/make_fixtures.R) with its factors
renamed ``a, b, c`` -> ``reference, gain, visibility``.
"""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from pipeline.errors import PipelineError
from pipeline.experiment import DesignConfig
from pipeline.objective.config import Config
from pipeline.objective.tables import TABLES, left_out, run_tables
from pipeline.stats.config import Config as StatsConfig

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures" / "anova"
ANALYSES = [(d, p) for d in ("left", "right") for p in ("prepositioning", "curve")]

REFERENCES = ["inner", "centre", "outer"]
GAINS = [0.2, 0.5, 0.8]
GROUPS = {"novices": ["1", "2", "3"], "experts": ["4", "5", "6", "7"]}  # unequal groups
LAB = DesignConfig(groups=list(GROUPS), within={"reference": REFERENCES, "gain": GAINS}, training=[],
                   roles={"reference": "reference", "gain": "gain"})


def lab_conditions(groups=GROUPS) -> pd.DataFrame:
    """A condition table of the lab design, values irregular per participant and cell."""
    rng = np.random.default_rng(23)
    rows = []
    for group, people in groups.items():
        for p in people:
            for i, reference in enumerate(REFERENCES):
                for gain in GAINS:
                    for direction, phase in ANALYSES:
                        rows.append(dict(participant=p, group=group, reference=reference, gain=gain, direction=direction,
                                         phase=phase, conflict_time_pct=30 + 4 * i - 20 * gain + rng.normal(0, 3),
                                         synthetic=False))
    return pd.DataFrame(rows)


@pytest.fixture(scope="module")
def lab(tmp_path_factory):
    root = tmp_path_factory.mktemp("lab")
    conditions = lab_conditions()
    files = run_tables(conditions, Config(measures=["conflict_time_pct"]), StatsConfig(), root, "condition_metrics.csv",
                       design=LAB)
    return conditions, files


def test_gain_change_compares_each_level_with_the_first(lab):
    conditions, files = lab
    change = pd.read_csv(files["gain_change"])
    # 4 analyses x 2 other gain levels x (2 groups + all)
    assert len(change) == 4 * 2 * 3
    assert set(zip(change["gain_from"], change["gain_to"])) == {(0.2, 0.5), (0.2, 0.8)}
    for (direction, phase), part in conditions.groupby(["direction", "phase"]):
        # the group's cell means, averaged over the references (equal weight per reference)
        per_group = part.groupby(["group", "gain", "reference"])["conflict_time_pct"].mean().groupby(["group", "gain"]).mean()
        for level in (0.5, 0.8):
            for group in [*GROUPS, "all"]:
                if group == "all":  # each group counts once, whatever its size
                    low = np.mean([per_group[g, 0.2] for g in GROUPS])
                    high = np.mean([per_group[g, level] for g in GROUPS])
                else:
                    low, high = per_group[group, 0.2], per_group[group, level]
                row = change[(change["direction"] == direction) & (change["phase"] == phase)
                             & (change["group"] == group) & (change["gain_to"] == level)]
                assert len(row) == 1
                row = row.iloc[0]
                assert row["mean_from"] == pytest.approx(low, rel=1e-12)
                assert row["mean_to"] == pytest.approx(high, rel=1e-12)
                assert row["change_pct"] == pytest.approx(100 * (high - low) / low, rel=1e-12)


def test_tables_are_keyed_by_the_lab_factors(lab):
    conditions, files = lab
    descriptives = pd.read_csv(files["descriptives"])
    normality = pd.read_csv(files["normality"])
    for table in (descriptives, normality):
        assert {"reference", "gain"} <= set(table.columns) and not {"hcr", "ff"} & set(table.columns)
    # cells in design order: the references as declared (not sorted: inner, centre, outer)
    first = descriptives[(descriptives["direction"] == "left") & (descriptives["phase"] == "curve")
                         & (descriptives["group"] == "novices")]
    assert list(first["reference"]) == [r for r in REFERENCES for _ in GAINS]
    assert list(first["gain"]) == GAINS * 3
    want = conditions.groupby(["direction", "phase", "group", "reference", "gain"])["conflict_time_pct"].agg(["mean", "std", "size"])
    got = descriptives.set_index(["direction", "phase", "group", "reference", "gain"])
    np.testing.assert_allclose(got.loc[want.index, "mean"], want["mean"], rtol=1e-12)
    np.testing.assert_allclose(got.loc[want.index, "sd"], want["std"], rtol=1e-12)
    anova = pd.read_csv(files["anova"])
    assert set(anova["effect"]) == {"group", "reference", "gain", "group:reference", "group:gain", "reference:gain",
                                    "group:reference:gain"}
    pairwise = pd.read_csv(files["pairwise"])
    # the default specs: the first factor overall, at each other factor and at each group
    assert list(pd.unique(pairwise["spec"])) == ["reference", "reference|gain", "reference|group"]
    md = Path(files["thesis_md"]).read_text()
    assert "Within factors reference (3) and gain (3), between factor driver group" in md
    assert "HCR" not in md and "FF" not in md


def test_an_unbalanced_cell_is_named_by_the_lab_factors():
    conditions = lab_conditions()
    drop = (conditions["participant"] == "5") & (conditions["reference"] == "outer") & (conditions["gain"] == 0.8)
    with pytest.raises(PipelineError, match=r"participant 5 has no value for condition reference outer, gain 0.8"):
        run_tables(conditions[~drop], Config(measures=["conflict_time_pct"]), StatsConfig(), Path("/nonexistent/never"),
                   "condition_metrics.csv", design=LAB, force=True)


# -- three within factors: the afex / emmeans fixture ---------------------------------------------
RENAME = {"a": "reference", "b": "gain", "c": "visibility"}
THREE = DesignConfig(groups=["G1", "G2"], within={"reference": ["a1", "a2"], "gain": ["b1", "b2", "b3"],
                                                  "visibility": ["c1", "c2"]},
                     training=[], roles={"reference": "reference", "gain": "gain"})


def _renamed(effect: str) -> str:
    return ":".join(RENAME.get(part, part) for part in effect.split(":"))


@pytest.fixture(scope="module")
def three(tmp_path_factory):
    root = tmp_path_factory.mktemp("three")
    data = pd.read_csv(FIXTURES / "mixed_2x3x2_data.csv").rename(columns={"subject": "participant", **RENAME})
    # the same data in every direction x phase, rescaled (F, p, epsilons do not change under y -> 3 y + 5)
    parts = [data.assign(direction=d, phase=p, conflict_time_pct=data["y"] if i == 0 else 3 * data["y"] + 5)
             for i, (d, p) in enumerate(ANALYSES)]
    conditions = pd.concat(parts, ignore_index=True).drop(columns="y")
    cfg = Config(measures=["conflict_time_pct"], pairwise=["gain|visibility", "gain|group"])
    files = run_tables(conditions, cfg, StatsConfig(), root, "condition_metrics.csv", design=THREE)
    return conditions, files


def test_three_within_factors_equal_afex(three):
    _, files = three
    anova = pd.read_csv(files["anova"])
    afex = pd.read_csv(FIXTURES / "mixed_2x3x2_afex.csv")
    afex["effect"] = afex["effect"].map(_renamed)
    assert len(anova) == 4 * len(afex)
    for direction, phase in ANALYSES:
        got = anova[(anova["direction"] == direction) & (anova["phase"] == phase)].set_index("effect")
        want = afex.set_index("effect")
        assert list(got.index) == list(want.index)  # afex's effect order, the lab's names
        for col in ("F", "p", "pes", "ges", "eps_gg", "p_gg", "eps_hf", "p_hf", "df1", "df2"):
            # afex leaves the sphericity columns of a 1-df effect empty (pipeline.stats: epsilon 1)
            expected = want[col].to_numpy(float)
            if col == "eps_hf":
                expected = np.minimum(expected, 1.0)  # car reports HF eps > 1 but uses min(1, eps) for p
            known = ~np.isnan(expected)
            assert known.sum() >= (4 if col.startswith(("eps", "p_")) else 15), col
            np.testing.assert_allclose(got[col].to_numpy(float)[known], expected[known], rtol=1e-7,
                                       atol=1e-12, err_msg=f"{direction} {phase} {col}")


def test_three_within_pairwise_equal_emmeans(three):
    _, files = three
    pairwise = pd.read_csv(files["pairwise"], dtype={"by": str})
    pairs = pd.read_csv(FIXTURES / "mixed_2x3x2_pairs.csv", dtype=str, keep_default_na=False)
    pairs = pairs[(pairs["adjust"] == "holm") & pairs["spec"].isin(["b|c", "b|group"])]
    pairs = pairs.assign(spec=pairs["spec"].map(lambda s: s.replace("b", "gain").replace("c", "visibility")),
                         by=pairs["by"].str.replace("c=", "visibility="))
    got = pairwise[(pairwise["direction"] == "left") & (pairwise["phase"] == "prepositioning")]
    assert len(got) == len(pairs) == 12
    merged = got.merge(pairs, on=["spec", "by", "level_a", "level_b"], suffixes=("", "_emmeans"))
    assert len(merged) == 12
    for col in ("estimate", "se", "t", "p_adj", "df"):
        np.testing.assert_allclose(merged[col].to_numpy(float), merged[f"{col}_emmeans"].astype(float), rtol=1e-7,
                                   err_msg=col)


def test_three_within_descriptives_and_gain_change(three):
    conditions, files = three
    descriptives = pd.read_csv(files["descriptives"])
    assert len(descriptives) == 4 * 2 * 12  # analyses x groups x 2 x 3 x 2 cells
    change = pd.read_csv(files["gain_change"])
    part = conditions[(conditions["direction"] == "right") & (conditions["phase"] == "curve")]
    per_group = (part.groupby(["group", "gain", "reference", "visibility"])["conflict_time_pct"].mean()
                 .groupby(["group", "gain"]).mean())
    for level in ("b2", "b3"):
        row = change[(change["direction"] == "right") & (change["phase"] == "curve") & (change["group"] == "G2")
                     & (change["gain_to"] == level)].iloc[0]
        assert row["gain_from"] == "b1"
        assert row["change_pct"] == pytest.approx(100 * (per_group["G2", level] / per_group["G2", "b1"] - 1), rel=1e-12)


def test_three_within_interaction_figure_names_the_factors(three):
    import matplotlib

    matplotlib.use("Agg")
    from pipeline.objective.figures import interaction

    conditions, _ = three
    fig = interaction(conditions, "conflict_time_pct", THREE)
    labels = [t.get_text() for legend in fig.legends for t in legend.get_texts()]
    assert "gain = b1, visibility = c1" in labels and len(labels) == 2 + 6  # 2 groups, 3 x 2 traces
    assert fig.axes[2].get_xlabel() == "reference"


# -- no gain role ------------------------------------------------------------------------------------
def test_without_the_gain_role_no_gain_table_and_one_reason(tmp_path):
    from pipeline.config import parse_params
    from pipeline.objective.step import declare

    design = DesignConfig(groups=list(GROUPS), within={"reference": REFERENCES, "gain": GAINS}, training=[],
                          roles={"reference": "reference"})
    files = run_tables(lab_conditions(), Config(measures=["conflict_time_pct"]), StatsConfig(), tmp_path,
                       "condition_metrics.csv", design=design)
    assert "gain_change" not in files and "ff_change" not in files
    assert not (tmp_path / TABLES["gain_change"]).exists() and not (tmp_path / TABLES["ff_change"]).exists()
    assert (tmp_path / TABLES["anova"]).exists()
    assert left_out(design) == {"objective_gain_change.csv": "no gain-change table: design.roles.gain is null"}
    assert left_out(LAB) == {}
    # the stage's declared outputs follow
    params = parse_params({"design": design.model_dump()})
    outs = declare(params).outs
    assert not [o for o in outs if "gain_change" in o or "ff_change" in o]
    with_gain = declare(parse_params({"design": LAB.model_dump()})).outs
    assert any(o.endswith("objective_gain_change.csv") for o in with_gain)
    assert any(o.endswith("objective_ff_change.csv") for o in with_gain)  # the legacy copy, one release


def test_the_stage_prints_why_the_gain_table_is_left_out(tmp_path, capsys):
    from pipeline.config import parse_params
    from pipeline.objective.stage import Paths, run

    design = DesignConfig(groups=list(GROUPS), within={"reference": REFERENCES, "gain": GAINS}, training=[])
    lab_conditions().to_csv(tmp_path / "conditions.csv", index=False)
    params = parse_params({"design": design.model_dump(), "objective": {"measures": ["conflict_time_pct"]}})
    paths = Paths(conditions=str(tmp_path / "conditions.csv"), conflicts=str(tmp_path / "none.parquet"),
                  labels=str(tmp_path / "none.csv"), runs=str(tmp_path / "runs"), tables=str(tmp_path / "t"),
                  figures=str(tmp_path / "f"))
    assert run(params, paths, figures=False) == 0
    err = capsys.readouterr().err
    assert err.count("no gain-change table: design.roles.gain is null") == 1
