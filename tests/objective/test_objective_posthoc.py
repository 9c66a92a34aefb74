"""Pairwise comparisons, marginal means, descriptives and gain change of the objective stage.

The tables the stage writes from a condition table are recomputed here independently: with
pandas on the condition table and the issue's formulas (issue 12 item 1: z_i = c . y_i, SE from
the pooled within-group variance of z on N - G df), not with the library the stage calls.
"""

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from pipeline.errors import PipelineError
from pipeline.experiment import DesignConfig
from pipeline.objective.config import Config
from pipeline.objective.posthoc import effective_specs, figure_pairwise
from pipeline.objective.tables import TABLES, run_tables
from pipeline.stats.config import Config as StatsConfig

HCRS = ["R4L4", "R3L5", "R2L1", "Personalised"]
FFS = [0.5, 0.92]
GROUPS = {"R3L5": ["1", "2", "3", "4"], "curve_cutters": ["5", "6", "7", "8", "9"]}  # unequal groups
MEASURES = ["conflict_time_pct", "driver_torque_nm"]
#: the demo's design: ff is the gain role (the default design declares no role)
DESIGN = DesignConfig(roles={"reference": "hcr", "gain": "ff"})


def _conditions(groups=GROUPS) -> pd.DataFrame:
    rng = np.random.default_rng(12)
    rows = []
    for group, people in groups.items():
        for p in people:
            base = rng.normal(20, 4)
            for i, hcr in enumerate(HCRS):
                for ff in FFS:
                    for direction in ("left", "right"):
                        for phase in ("prepositioning", "curve"):
                            rows.append(dict(participant=p, group=group, hcr=hcr, ff=ff, direction=direction, phase=phase,
                                             conflict_time_pct=base + 3 * i - 8 * (ff > 0.6) + rng.normal(0, 3),
                                             driver_torque_nm=1 + 0.2 * i + rng.normal(0, 0.3), synthetic=True))
    return pd.DataFrame(rows)


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    root = tmp_path_factory.mktemp("posthoc")
    conditions = _conditions()
    conditions.to_csv(root / "condition_metrics.csv", index=False)
    cfg = Config(measures=MEASURES, pairwise=["hcr", "ff", "hcr|ff", "hcr|group"])
    files = run_tables(conditions, cfg, StatsConfig(), root / "tables", "condition_metrics.csv", design=DESIGN)
    read = pd.read_csv(root / "condition_metrics.csv", dtype={"participant": str})
    return read, {k: pd.read_csv(v) for k, v in files.items() if str(v).endswith(".csv")}


def test_the_new_tables_are_written(written):
    _, tables = written
    for key in ("pairwise", "emmeans", "descriptives", "gain_change", "ff_change"):
        assert key in tables and len(tables[key]), key
    # the legacy copy: the same numbers under the former column names
    legacy = tables["ff_change"].rename(columns={"ff_low": "gain_from", "ff_high": "gain_to", "mean_low": "mean_from",
                                                 "mean_high": "mean_to"})
    pd.testing.assert_frame_equal(legacy, tables["gain_change"])
    assert list(tables["ff_change"].columns[4:8]) == ["ff_low", "ff_high", "mean_low", "mean_high"]
    assert list(tables["pairwise"].columns[:13]) == ["measure", "direction", "phase", "spec", "by", "level_a", "level_b",
                                                     "estimate", "se", "df", "t", "p", "p_adj"]
    assert "apa" in tables["pairwise"]
    # 2 measures x 4 analyses x (6 hcr + 1 ff + 2 x 6 hcr|ff + 2 x 6 hcr|group) pairs
    assert len(tables["pairwise"]) == 2 * 4 * (6 + 1 + 12 + 12)


def _cell_means(conditions, measure, direction, phase):
    part = conditions[(conditions["direction"] == direction) & (conditions["phase"] == phase)]
    return part.pivot_table(index=["participant", "group"], columns=["hcr", "ff"], values=measure).reset_index()


def test_a_main_hcr_contrast_equals_the_issue_formula(written):
    conditions, tables = written
    wide = _cell_means(conditions, "conflict_time_pct", "left", "curve")
    # z_i = participant's mean over ff at R4L4 minus at R2L1
    z = wide[[("R4L4", 0.5), ("R4L4", 0.92)]].mean(axis=1) - wide[[("R2L1", 0.5), ("R2L1", 0.92)]].mean(axis=1)
    frame = pd.DataFrame({"z": z.to_numpy(), "group": wide["group"].to_numpy()})
    g = frame.groupby("group")["z"]
    estimate = g.mean().mean()
    n_g = g.size()
    s2 = ((frame["z"] - g.transform("mean")) ** 2).sum() / (len(frame) - len(n_g))
    se = np.sqrt(s2 / len(n_g) ** 2 * (1 / n_g).sum())
    df = len(frame) - len(n_g)
    t = estimate / se
    p = 2 * stats.t.sf(abs(t), df)
    rows = tables["pairwise"]
    family = rows[(rows["measure"] == "conflict_time_pct") & (rows["direction"] == "left") & (rows["phase"] == "curve")
                  & (rows["spec"] == "hcr")]
    row = family[(family["level_a"] == "R4L4") & (family["level_b"] == "R2L1")].iloc[0]
    assert row["estimate"] == pytest.approx(estimate, rel=1e-9)
    assert row["se"] == pytest.approx(se, rel=1e-9)
    assert row["df"] == df and row["t"] == pytest.approx(t, rel=1e-9)
    assert row["p"] == pytest.approx(p, rel=1e-7)
    # Holm over the 6 pairs of the family: rank r (from 0) of this p among them -> max over the steps
    ps = np.sort(family["p"].to_numpy())
    holm = np.minimum(1, np.maximum.accumulate((6 - np.arange(6)) * ps))
    assert row["p_adj"] == pytest.approx(holm[np.searchsorted(ps, row["p"])], rel=1e-9)
    assert row["apa"] == (f"t({df}) = {t:.2f}, p < .001" if row["p_adj"] < 0.001
                          else f"t({df}) = {t:.2f}, p = {row['p_adj']:.3f}".replace("0.", ".", 1))


def test_a_contrast_at_one_group_uses_that_groups_variance(written):
    conditions, tables = written
    wide = _cell_means(conditions, "driver_torque_nm", "right", "prepositioning")
    wide = wide[wide["group"] == "curve_cutters"]
    z = wide[("R3L5", 0.5)].add(wide[("R3L5", 0.92)]).div(2) - wide[("Personalised", 0.5)].add(wide[("Personalised", 0.92)]).div(2)
    # s^2 is pooled over both groups (df N - G); SE = sqrt(s^2 / n_g)
    all_wide = _cell_means(conditions, "driver_torque_nm", "right", "prepositioning")
    z_all = (all_wide[[("R3L5", 0.5), ("R3L5", 0.92)]].mean(axis=1) - all_wide[[("Personalised", 0.5), ("Personalised", 0.92)]].mean(axis=1))
    resid = z_all - z_all.groupby(all_wide["group"]).transform("mean")
    s2 = (resid ** 2).sum() / (len(all_wide) - 2)
    rows = tables["pairwise"]
    row = rows[(rows["measure"] == "driver_torque_nm") & (rows["direction"] == "right") & (rows["phase"] == "prepositioning")
               & (rows["spec"] == "hcr|group") & (rows["by"] == "group=curve_cutters") & (rows["level_a"] == "R3L5")
               & (rows["level_b"] == "Personalised")].iloc[0]
    assert row["estimate"] == pytest.approx(z.mean(), rel=1e-9)
    assert row["se"] == pytest.approx(np.sqrt(s2 / len(z)), rel=1e-9)


def test_descriptives_recomputed_with_pandas(written):
    conditions, tables = written
    desc = tables["descriptives"]
    expected = conditions.groupby(["direction", "phase", "group", "hcr", "ff"])["conflict_time_pct"].agg(
        n="size", mean="mean", sd="std", median="median",
        iqr=lambda v: v.quantile(0.75) - v.quantile(0.25)).reset_index()
    got = desc[desc["measure"] == "conflict_time_pct"].merge(expected, on=["direction", "phase", "group", "hcr", "ff"],
                                                              suffixes=("", "_pandas"))
    assert len(got) == 2 * 2 * 2 * 4 * 2
    for col in ("n", "mean", "sd", "median", "iqr"):
        np.testing.assert_allclose(got[col], got[f"{col}_pandas"], rtol=1e-12)


def test_gain_change_recomputed_with_pandas(written):
    conditions, tables = written
    change = tables["gain_change"]
    for (direction, phase), part in conditions.groupby(["direction", "phase"]):
        cells = part.groupby(["group", "hcr", "ff"])["conflict_time_pct"].mean()
        per_group = cells.groupby(["group", "ff"]).mean().unstack("ff")  # mean over the HCRs
        for group in [*GROUPS, "all"]:
            low, high = (per_group[0.5].mean(), per_group[0.92].mean()) if group == "all" else per_group.loc[group]
            row = change[(change["measure"] == "conflict_time_pct") & (change["direction"] == direction)
                         & (change["phase"] == phase) & (change["group"] == group)].iloc[0]
            assert (row["gain_from"], row["gain_to"]) == (0.5, 0.92)
            assert row["mean_from"] == pytest.approx(low, rel=1e-12)
            assert row["mean_to"] == pytest.approx(high, rel=1e-12)
            assert row["change_pct"] == pytest.approx(100 * (high - low) / low, rel=1e-12)


def test_one_group_has_no_group_spec_nor_group_rows(tmp_path):
    conditions = _conditions({"drivers": ["1", "2", "3", "4", "5"]})
    design = DesignConfig(groups=["drivers"], roles={"reference": "hcr", "gain": "ff"})
    cfg = Config(measures=["conflict_time_pct"])
    files = run_tables(conditions, cfg, StatsConfig(), tmp_path, "condition_metrics.csv", design=design)
    pairwise = pd.read_csv(files["pairwise"])
    assert set(pairwise["spec"]) == {"hcr", "hcr|ff"}
    assert not pairwise["by"].fillna("").str.contains("group").any()
    change = pd.read_csv(files["gain_change"])
    assert set(change["group"]) == {"all"}
    anova = pd.read_csv(files["anova"])
    assert not anova["effect"].str.contains("group").any()


def test_a_spec_outside_the_design_is_an_error_naming_the_key():
    with pytest.raises(PipelineError, match="objective.pairwise") as err:
        effective_specs(["hcr|speed"], DesignConfig())
    assert "speed" in str(err.value)
    with pytest.raises(PipelineError, match="params.yaml"):
        from pipeline.config import parse_params

        parse_params({"objective": {"pairwise": ["gain"]}})


def test_the_figure_gets_panel_specs_it_can_match(written):
    from pipeline.objective.figures import _spec_words, pairwise_rows

    _, tables = written
    marks = pairwise_rows(figure_pairwise(tables["pairwise"], ["hcr"]), "conflict_time_pct")
    assert len(marks) == 4 * 6  # the 6 hcr pairs of each direction x phase
    assert all({"conflict_time_pct", "hcr"} <= _spec_words(s) for s in marks["spec"])


def test_default_specs_follow_the_design():
    from pipeline.config import parse_params
    from pipeline.objective.posthoc import default_specs, pairwise_specs

    design = {"groups": ["a", "b"], "within": {"assist": ["low", "high"], "gain": [1, 2]}, "training": []}
    params = parse_params({"design": design})  # no hcr in the design: the null default must still load
    assert default_specs(params.design) == ["assist", "assist|gain", "assist|group"]
    assert pairwise_specs(params.objective, params.design) == ["assist", "assist|gain", "assist|group"]
    assert pairwise_specs(Config(), DesignConfig()) == ["hcr", "hcr|ff", "hcr|group"]


def test_tables_from_shared_analysis_subsets_equal_those_made_alone():
    """The stage makes the analyses' subsets once for its three tables (analysis_subsets)."""
    from pipeline.objective.posthoc import analysis_subsets, gain_change, objective_descriptives, objective_posthoc

    conditions, design = _conditions(), DESIGN
    analyses = analysis_subsets(conditions, MEASURES, design)
    assert len(analyses) == len(MEASURES) * 4
    for shared, alone in (
        (objective_posthoc(conditions, MEASURES, ["hcr", "hcr|ff"], "holm", design, analyses),
         objective_posthoc(conditions, MEASURES, ["hcr", "hcr|ff"], "holm", design)),
        ((objective_descriptives(conditions, MEASURES, design, analyses),), (objective_descriptives(conditions, MEASURES, design),)),
        ((gain_change(conditions, MEASURES, design, analyses),), (gain_change(conditions, MEASURES, design),)),
    ):
        for a, b in zip(shared, alone):
            pd.testing.assert_frame_equal(a, b)


def test_an_unbalanced_analysis_is_named_before_any_table_is_made():
    from pipeline.objective.posthoc import analysis_subsets

    conditions = _conditions()
    conditions = conditions.drop(conditions.index[(conditions["participant"] == "3") & (conditions["hcr"] == "R2L1")
                                                  & (conditions["direction"] == "right")])
    with pytest.raises(PipelineError, match="participant 3 has no value"):
        analysis_subsets(conditions, MEASURES, DesignConfig())
