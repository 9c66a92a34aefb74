"""hsc sensitivity: the headline quantities under each alternative reading.

Hand-made tables check each quantity against values computed by hand; a small synthetic
experiment (generated once per module, analysed by the classify and metrics stages' own
functions) checks that the default reading reproduces the stages' tables and that a reading's
values equal a direct run of those stages with that option set.
"""

import os
from pathlib import Path

import numpy as np
import pandas as pd

import pytest
import yaml

from pipeline.config import parse_params
from pipeline.errors import PipelineError
from pipeline.sensitivity.headline import class_quantities, compare, condition_quantities, gain_change
from pipeline.sensitivity.readings import Reading, largest_changes, plan

ROOT = Path(__file__).resolve().parents[2]


def _q(table, quantity, subset):
    rows = table[(table["quantity"] == quantity) & (table["subset"] == subset)]
    assert len(rows) == 1, (quantity, subset, len(rows))
    return float(rows["value"].iloc[0])


# -- hand-made tables ------------------------------------------------------------------------------
def test_class_quantities_by_hand():
    classes = pd.DataFrame(dict(
        participant=["1", "1", "2", "2", "3", "3"], direction=["right", "left"] * 3,
        dominant_class=[3, 5, 3, 4, 2, 0], consistency=[1.0, 0.5, 0.75, 1.0, 0.5, 0.0], n_curves=[4, 4, 4, 4, 4, 0]))
    labels = pd.DataFrame(dict(participant=["1", "2", "3"], label=["R3L5", "R3L4", "R2L0"]))
    q = class_quantities(classes, labels, ["R3L5", "R4L4"])
    assert _q(q, "label_share", "label=R3L5") == pytest.approx(1 / 3)
    assert _q(q, "label_count", "label=R3L5") == 1
    assert _q(q, "label_count", "label=R4L4") == 0
    assert _q(q, "class_share", "direction=right, class=3") == pytest.approx(2 / 3)
    assert _q(q, "class_share", "direction=left, class=0") == pytest.approx(1 / 3)
    assert _q(q, "class_share", "direction=left, class=7") == 0
    # driver 3's left direction has no classified curve: left the mean out
    assert _q(q, "consistency", "direction=left") == pytest.approx((0.5 + 1.0) / 2)
    assert _q(q, "consistency", "direction=right") == pytest.approx((1.0 + 0.75 + 0.5) / 3)
    assert _q(q, "consistency", "direction=all") == pytest.approx((1.0 + 0.5 + 0.75 + 1.0 + 0.5) / 5)


def test_gain_change_by_hand():
    from pipeline.experiment import DesignConfig

    rows = [("1", "a", 0.5, 2.0), ("2", "a", 0.5, 4.0), ("1", "b", 0.5, 6.0), ("2", "b", 0.5, 6.0),
            ("1", "a", 0.9, 3.0), ("2", "a", 0.9, 3.0), ("1", "b", 0.9, 3.0), ("2", "b", 0.9, 3.0)]
    c = pd.DataFrame(rows, columns=["participant", "hcr", "ff", "m"]).assign(group="g", direction="left", phase="curve")
    design = DesignConfig(groups=["g"], within={"hcr": ["a", "b"], "ff": [0.5, 0.9]}, training=[],
                          roles={"reference": "hcr", "gain": "ff"})
    q = gain_change(c, "m", design)
    # L = mean over HCRs of the participant means: ((2 + 4)/2 + 6) / 2 = 4.5; H = 3
    assert _q(q, "gain_change", "measure=m, direction=left, phase=curve, group=g") == pytest.approx(100 * (3 - 4.5) / 4.5)
    assert _q(q, "gain_change", "measure=m, direction=left, phase=curve, group=all") == pytest.approx(100 * (3 - 4.5) / 4.5)
    # the levels as declared: the first is the base, whatever their numeric order
    reversed_design = design.model_copy(update={"within": {"hcr": ["a", "b"], "ff": [0.9, 0.5]}})
    assert _q(gain_change(c, "m", reversed_design), "gain_change",
              "measure=m, direction=left, phase=curve, group=g") == pytest.approx(100 * (4.5 - 3) / 3)


def test_gain_change_of_three_levels_and_other_names():
    """reference x gain with three gains: one set of rows per gain level after the first, the level in
    the subset; checked against pandas."""
    from pipeline.experiment import DesignConfig

    rng = np.random.default_rng(8)
    rows = [dict(participant=str(p), group="A" if p < 3 else "B", reference=r, gain=g, direction=d, phase="curve",
                 m=10 + 5 * g + i + rng.normal(0, 1))
            for p in range(7) for i, r in enumerate(["inner", "centre", "outer"]) for g in (0.2, 0.5, 0.8)
            for d in ("left", "right")]
    c = pd.DataFrame(rows)
    design = DesignConfig(groups=["A", "B"], within={"reference": ["inner", "centre", "outer"], "gain": [0.2, 0.5, 0.8]},
                          training=[], roles={"reference": "reference", "gain": "gain"})
    q = gain_change(c, "m", design)
    assert len(q) == 2 * 2 * 3 and set(q["quantity"]) == {"gain_change"}
    for direction in ("left", "right"):
        for group in ("A", "B", "all"):
            part = c[c.direction == direction]
            part = part if group == "all" else part[part.group == group]
            per = part.groupby(["gain", "reference"])["m"].mean().groupby("gain").mean()
            for level in (0.5, 0.8):
                subset = f"measure=m, direction={direction}, phase=curve, gain={level:g}, group={group}"
                assert _q(q, "gain_change", subset) == pytest.approx(100 * (per[level] - per[0.2]) / per[0.2], rel=1e-12)
    # without the gain role: no rows
    assert gain_change(c, "m", design.model_copy(update={"roles": design.roles.model_copy(update={"gain": None})})).empty


def test_condition_quantities_means_and_anova_against_pingouin():
    """Condition means by hand; the ANOVA's FF effect (one within factor of two levels x group)
    against pingouin's mixed ANOVA on the same data averaged over HCR."""
    pg = pytest.importorskip("pingouin")
    from pipeline.experiment import DesignConfig
    from pipeline.stats.config import Config as StatsConfig

    rng = np.random.default_rng(3)
    rows = []
    for p in range(10):
        group = "A" if p < 5 else "B"
        for hcr in ["x", "y"]:
            for ff in [0.5, 0.92]:
                for direction in ["left", "right"]:
                    for phase in ["prepositioning", "curve"]:
                        rows.append(dict(participant=str(p), group=group, hcr=hcr, ff=ff, direction=direction, phase=phase,
                                         m=5 + (ff > 0.6) * 1.5 + (hcr == "y") * 0.4 + (group == "B") + rng.normal(0, 1)))
    c = pd.DataFrame(rows)
    design = DesignConfig(groups=["A", "B"], within={"hcr": ["x", "y"], "ff": [0.5, 0.92]}, training=[])
    q = condition_quantities(c, ["m"], StatsConfig(), design)
    assert "gain_change" not in set(q["quantity"])  # no gain role declared
    cell = c[(c.direction == "left") & (c.phase == "curve") & (c.hcr == "y") & (c.ff == 0.92)]
    assert _q(q, "condition_mean", "measure=m, direction=left, phase=curve, hcr=y, ff=0.92") == pytest.approx(cell["m"].sum() / 10)
    part = c[(c.direction == "right") & (c.phase == "prepositioning")]
    # with two HCR levels the FF main effect of the 2-way design equals the 1-way ANOVA on the HCR means
    ref = pg.mixed_anova(part.groupby(["participant", "group", "ff"], as_index=False)["m"].mean(),
                         dv="m", within="ff", subject="participant", between="group")
    f_ff = float(ref.loc[ref["Source"] == "ff", "F"].iloc[0])
    p_group = float(ref.loc[ref["Source"] == "group", "p_unc" if "p_unc" in ref else "p-unc"].iloc[0])
    assert _q(q, "anova_F", "measure=m, direction=right, phase=prepositioning, effect=ff") == pytest.approx(f_ff, rel=1e-9)
    assert _q(q, "anova_p", "measure=m, direction=right, phase=prepositioning, effect=group") == pytest.approx(p_group, rel=1e-9)
    assert not q["subset"].str.contains("effect=group:").any() and not q["subset"].str.contains(":hcr").any()


def test_compare_change_and_percent():
    default = pd.DataFrame(dict(quantity=["a", "b", "label_count", "label_count"], subset=["s", "s", "label=X", "label=Y"],
                                value=[2.0, -4.0, 0.0, 0.0]))
    reading = pd.DataFrame(dict(quantity=["a", "b", "label_count", "label_count"], subset=["s", "s", "label=X", "label=Y"],
                                value=[3.0, -5.0, 2.0, 0.0]))
    out = compare(default, reading, "x.y=z").set_index(["quantity", "subset"])
    assert out.loc[("a", "s"), "change"] == 1.0 and out.loc[("a", "s"), "change_pct"] == pytest.approx(50.0)
    assert out.loc[("b", "s"), "change_pct"] == pytest.approx(-25.0)  # relative to |default|
    assert np.isnan(out.loc[("label_count", "label=X"), "change_pct"])  # from 0
    assert out.loc[("label_count", "label=Y"), "change_pct"] == 0.0
    assert (out["reading"] == "x.y=z").all()


def test_plan_recomputes_only_what_a_reading_changes():
    assert plan(Reading.parse("classify.dominant_tie=unresolved")) == {"class_summary"}
    assert plan(Reading.parse("classify.band_entry=literal_table")) == {"classify_runs", "class_summary"}
    assert plan(Reading.parse("metrics.day2_runs=last")) == {"aggregate"}
    assert plan(Reading.parse("metrics.srr_window=window")) == {"metric_runs", "aggregate"}
    assert plan(Reading.parse("segment.curve_window=to_curve_end")) == {"classify_runs", "class_summary", "metric_runs",
                                                                        "aggregate"}
    assert Reading.parse("segment.curve_s=8").value == 8.0


@pytest.mark.parametrize("reading, message", [
    ("hcr.centreline=driver_model", "not an analysis section"),
    ("metrics.day2_runs=middle", "metrics.day2_runs=middle"),
    ("metrics.workers=2", "not an analysis option"),
    ("metrics.day2_runs", "section.key=value"),
])
def test_a_bad_reading_is_an_error_naming_it(reading, message):
    with pytest.raises(PipelineError, match=r"sensitivity\.readings"):
        parse_params({"sensitivity": {"readings": [reading]}})
    with pytest.raises(PipelineError, match=message.replace(".", r"\.")):
        parse_params({"sensitivity": {"readings": [reading]}})


def test_declared_only_when_enabled_with_every_section_it_reads():
    from pipeline.sensitivity.step import declare

    assert declare(parse_params({})) is None  # a new project: off
    demo = parse_params(yaml.safe_load((ROOT / "params.yaml").read_text()))
    stage = declare(demo)
    assert stage is not None and demo.sensitivity.enabled
    assert {"sensitivity", "classify", "segment", "metrics", "road", "ingest", "design", "stats", "figures"} <= set(stage.params)
    assert "data/processed/runs" in stage.deps and "data/processed/curves.csv" in stage.deps


def test_largest_changes_ranks_from_zero_first():
    t = pd.DataFrame(dict(quantity=["q"] * 4, subset=["a", "b", "c", "a"], reading=["r", "r", "r", "default"],
                          value=[1.0, 3.0, 2.0, 1.0], default_value=[1.0, 2.0, 0.0, 1.0], change=[0.0, 1.0, 2.0, 0.0],
                          change_pct=[0.0, 50.0, np.nan, 0.0]))
    top = largest_changes(t, per_reading=5)
    assert top["subset"].tolist() == ["c", "b"]  # no-change rows and the default left out
    p = pd.DataFrame(dict(quantity=["anova_p", "anova_p", "q"], subset=["e1", "e2", "x"], reading="r",
                          value=[1e-9, 0.2, 2.0], default_value=[1e-18, 0.01, 1.0], change=[1e-9, 0.19, 1.0],
                          change_pct=[1e11, 1900.0, 100.0]))
    # the flip of e2 (.01 -> .2) first; e1's huge relative change of a tiny p left out
    top = largest_changes(p, per_reading=5, alpha=0.05)
    assert top["subset"].tolist() == ["e2", "x"]
    assert np.isnan(top["change_pct"].iloc[0]) and top["change_pct"].iloc[1] == 100.0


# -- a small synthetic experiment ------------------------------------------------------------------
READINGS = ["classify.band_entry=literal_table", "classify.dominant_tie=unresolved", "metrics.conflict_max_window=run",
            "metrics.day2_runs=last", "segment.curve_window=to_curve_end"]


@pytest.fixture(scope="module")
def experiment(tmp_path_factory):
    """Small synthetic logs, ingested, classified and measured by the stages' own functions."""
    from pipeline.classify.tables import run_classify
    from pipeline.ingest.canonical import ingest_manifest
    from pipeline.metrics.tables import run_metrics
    from pipeline.road.geometry import road_from_config
    from pipeline.synth.generate import generate_experiment

    raw = yaml.safe_load((ROOT / "params.yaml").read_text())
    raw["synth"]["scale"] = "small"
    raw["road"]["directions"] = raw["synth"]["scales"]["small"]["directions"]
    raw["sensitivity"]["readings"] = READINGS
    raw["sensitivity"]["workers"] = 2
    raw["metrics"]["workers"] = 2
    params = parse_params(raw)
    root = tmp_path_factory.mktemp("sensitivity")
    # the experiment's own cache folder, shared by the tests that reuse its runs (not a per-test one)
    os.environ["HSC_CACHE_DIR"] = str(root / "cache")
    generate_experiment(params, root / "raw", workers=2)
    processed = root / "processed"
    summary = ingest_manifest(root / "raw/runs.csv", root / "raw/participants.csv", processed / "runs", params.ingest,
                              params.road, progress=False, design=params.design)
    assert summary.ok, summary.text()
    road = road_from_config(params.road, params.ingest.frame)
    run_classify(processed / "runs", processed / "curves.csv", params.classify, params.segment, road, params.road)
    run_metrics(processed / "runs", processed / "curve_metrics.parquet", params.metrics, params.segment, params.road,
                params.metrics.conflict_definition, workers=2)
    from pipeline.sensitivity.readings import sensitivity_table

    table = sensitivity_table(processed / "runs", params, processed)
    return params, root, processed, table


def _rows(table, reading, quantity):
    return table[(table["reading"] == reading) & (table["quantity"] == quantity)]


def test_default_gain_change_from_the_condition_table(experiment):
    """The demo's params name ff the gain role: the default's gain_change rows are the pooled means'
    change from its first level (pandas on condition_metrics.csv)."""
    params, _, processed, table = experiment
    gain = params.design.roles.gain
    first, last = params.design.within[gain][0], params.design.within[gain][-1]
    others = [f for f in params.design.factors if f != gain]
    conditions = pd.read_csv(processed / "condition_metrics.csv", dtype={"participant": str})
    rows = _rows(table, "default", "gain_change")
    assert len(rows) == len(params.sensitivity.measures) * 4 * (conditions["group"].nunique() + 1)
    part = conditions[(conditions.direction == "right") & (conditions.phase == "curve")]
    per = part.groupby([gain, *others])["conflict_time_pct"].mean().groupby(gain).mean()
    subset = "measure=conflict_time_pct, direction=right, phase=curve, group=all"
    assert _q(rows, "gain_change", subset) == pytest.approx(100 * (per[last] - per[first]) / per[first], rel=1e-12)


def test_default_reading_reproduces_the_stages_tables(experiment):
    params, _, processed, table = experiment
    labels = pd.read_csv(processed / "driver_labels.csv", dtype={"participant": str})
    classes = pd.read_csv(processed / "driver_classes.csv", dtype={"participant": str})
    share = (labels["label"] == "R3L5").mean()
    assert _q(_rows(table, "default", "label_share"), "label_share", "label=R3L5") == pytest.approx(share)
    assert _q(_rows(table, "default", "label_count"), "label_count", "label=R4L4") == (labels["label"] == "R4L4").sum()
    for direction, part in classes.groupby("direction"):
        for c, n in part["dominant_class"].value_counts().items():
            assert _q(table[table.reading == "default"], "class_share", f"direction={direction}, class={c}") == pytest.approx(n / len(part))
    used = classes[classes["n_curves"] > 0]
    assert _q(table[table.reading == "default"], "consistency", "direction=all") == pytest.approx(used["consistency"].mean())
    conditions = pd.read_csv(processed / "condition_metrics.csv", dtype={"participant": str})
    means = _rows(table, "default", "condition_mean")
    measure = "conflict_time_pct"
    for (direction, phase, hcr, ff), part in conditions.groupby(["direction", "phase", "hcr", "ff"]):
        subset = f"measure={measure}, direction={direction}, phase={phase}, hcr={hcr}, ff={ff:g}"
        assert _q(means, "condition_mean", subset) == pytest.approx(part[measure].mean(), rel=1e-12)
    from pipeline.objective.anova import objective_anovas

    anova, _ = objective_anovas(conditions, [measure], params.stats.correction, params.stats.alpha, design=params.design)
    row = anova[(anova.direction == "left") & (anova.phase == "curve") & (anova.effect == "hcr")].iloc[0]
    assert _q(_rows(table, "default", "anova_F"), "anova_F", f"measure={measure}, direction=left, phase=curve, effect=hcr") \
        == pytest.approx(row["F"], rel=1e-12)
    default = table[table["reading"] == "default"]
    undefined = default["value"].isna()  # e.g. an FF change from a mean of 0
    assert (default.loc[~undefined, "change"] == 0).all() and default.loc[undefined, "change"].isna().all()
    assert (default.loc[~undefined, "value"] == default.loc[~undefined, "default_value"]).all()
    assert table["synthetic"].all()


def test_a_classification_reading_equals_the_classify_stage_with_that_option(experiment, tmp_path):
    from pipeline.classify.tables import run_classify
    from pipeline.road.geometry import road_from_config

    params, _, processed, table = experiment
    cfg = params.classify.model_copy(update={"band_entry": "literal_table"})
    tables = run_classify(processed / "runs", tmp_path / "curves.csv", cfg, params.segment,
                          road_from_config(params.road, params.ingest.frame), params.road, reuse=False)
    labels = tables["driver_labels"]
    rows = table[table["reading"] == "classify.band_entry=literal_table"]
    assert _q(rows, "label_share", "label=R3L5") == pytest.approx((labels["label"] == "R3L5").mean())
    assert _q(rows, "label_count", "label=R4L4") == (labels["label"] == "R4L4").sum()
    classes = tables["driver_classes"]
    right = classes[classes["direction"] == "right"]
    assert _q(rows, "class_share", "direction=right, class=4") == pytest.approx((right["dominant_class"] == 4).mean())
    # a classification reading changes no condition quantity: it has none
    assert not rows["quantity"].isin(["condition_mean", "anova_F"]).any()


def test_a_metrics_reading_equals_the_metrics_stage_with_that_option(experiment, tmp_path):
    from pipeline.metrics.tables import run_metrics

    params, _, processed, table = experiment
    cfg = params.metrics.model_copy(update={"conflict_max_window": "run"})
    written = run_metrics(processed / "runs", tmp_path / "curve_metrics.parquet", cfg, params.segment, params.road,
                          cfg.conflict_definition, workers=2, reuse=False)
    conditions = pd.read_csv(written["condition_metrics"], dtype={"participant": str})
    rows = table[table["reading"] == "metrics.conflict_max_window=run"]
    means = conditions.groupby(["direction", "phase", "hcr", "ff"])["conflict_time_pct"].mean()
    for (direction, phase, hcr, ff), value in means.items():
        subset = f"measure=conflict_time_pct, direction={direction}, phase={phase}, hcr={hcr}, ff={ff:g}"
        assert _q(rows, "condition_mean", subset) == pytest.approx(value, rel=1e-12)
        default = rows.loc[rows["subset"] == subset, "default_value"].iloc[0]
        assert rows.loc[rows["subset"] == subset, "change"].iloc[0] == pytest.approx(value - default)
    assert not rows["quantity"].isin(["label_share", "consistency"]).any()


def test_day2_runs_reading_aggregates_the_last_trial(experiment):
    from pipeline.metrics.aggregate import aggregate_conditions

    params, _, processed, table = experiment
    curves = pd.read_parquet(processed / "curve_metrics.parquet")
    # the last trial of each participant x condition, chosen here by hand
    data = curves[curves["hcr"].notna() & ~curves["training"]]
    last = data[data["trial"] == data.groupby(["participant", "hcr", "ff"])["trial"].transform("max")]
    cond = aggregate_conditions(last, params.metrics.aggregate)
    rows = table[table["reading"] == "metrics.day2_runs=last"]
    for (direction, phase, hcr, ff), value in cond.groupby(["direction", "phase", "hcr", "ff"])["conflict_torque_nm"].mean().items():
        subset = f"measure=conflict_torque_nm, direction={direction}, phase={phase}, hcr={hcr}, ff={ff:g}"
        assert _q(rows, "condition_mean", subset) == pytest.approx(value, rel=1e-12)


def test_a_second_run_reuses_every_run_and_gives_the_same_table(experiment, capfd, monkeypatch):
    from pipeline.sensitivity.readings import sensitivity_table

    params, root, processed, table = experiment
    monkeypatch.setenv("HSC_CACHE_DIR", str(root / "cache"))
    capfd.readouterr()
    again = sensitivity_table(processed / "runs", params, processed)
    err = capfd.readouterr().err
    n_runs = len(list((processed / "runs").glob("*.parquet")))
    assert err.count(f"0 run(s) computed, {n_runs} up to date") == 3  # default + the two metrics-run readings
    pd.testing.assert_frame_equal(again, table)
    cached = sorted(p.name for p in (root / "cache/sensitivity").iterdir())
    assert "classify_dominant_tie_unresolved_curves.parquet" not in cached  # no per-run work for a tie rule


def test_figure_at_print_width_with_readable_text(experiment, tmp_path):
    from matplotlib.text import Text

    from pipeline.figures.style import MIN_FONT_PT
    from pipeline.sensitivity.figures import family_summary, sensitivity_figure, write_figures

    params, _, _, table = experiment
    fig = sensitivity_figure(table, params.stats.alpha, True, params.figures)
    assert fig.get_size_inches()[0] * 25.4 == pytest.approx(params.figures.width_mm.double)
    fig.canvas.draw()
    small = [t.get_text() for t in fig.findobj(Text) if t.get_visible() and t.get_text().strip()
             and t.get_fontsize() < MIN_FONT_PT - 1e-9]
    assert not small
    summary = family_summary(table, params.stats.alpha)
    assert set(summary["reading"]) == set(READINGS)
    files = write_figures(table, tmp_path, params.stats.alpha, True, params.figures)
    assert [f.name for f in files] == ["sensitivity_synthetic.png"]


def test_report_shows_the_largest_changes_in_its_sensitivity_section(tmp_path):
    from pipeline.report.build import build_report

    (tmp_path / "reports/tables").mkdir(parents=True)
    (tmp_path / "data/processed/runs").mkdir(parents=True)
    pd.DataFrame({"run_id": ["r1"], "participant": ["1"], "day": [1], "synthetic": [False]}).to_csv(
        tmp_path / "data/processed/runs/index.csv", index=False)
    rows = [("label_share", "label=R3L5", "default", 0.4, 0.4), ("label_share", "label=R3L5", "classify.x=1", 0.3, 0.4),
            ("consistency", "direction=all", "classify.x=1", 0.81, 0.8),
            ("anova_F", "measure=m, direction=left, phase=curve, effect=hcr", "metrics.y=2", 7.0, 7.0)]
    t = pd.DataFrame(rows, columns=["quantity", "subset", "reading", "value", "default_value"])
    t = t.assign(change=t["value"] - t["default_value"], change_pct=100 * (t["value"] - t["default_value"]) / t["default_value"],
                 synthetic=False)
    t.to_csv(tmp_path / "reports/tables/sensitivity.csv", index=False)
    text = build_report(tmp_path, parse_params({}), tmp_path / "reports/index.html")
    section = text[text.index('id="sensitivity"'):]
    assert "table-sensitivity" in section and "three quantities that changed most" in section
    table = section[section.index("<table>"):section.index("</table>")]
    # the two changed rows of classify.x=1, largest relative change first; nothing of the unchanged reading
    assert table.index("label=R3L5") < table.index("direction=all") and "metrics.y=2" not in table
