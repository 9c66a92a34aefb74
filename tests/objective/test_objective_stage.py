"""Canonical runs -> hsc metrics -> hsc objective: tables and figures."""

import numpy as np
import pandas as pd
import pytest

from pipeline.metrics.config import Config as MetricsConfig
from pipeline.metrics.tables import run_metrics
from pipeline.objective.config import Config
from pipeline.objective.tables import TABLES, run_figures, run_tables
from pipeline.road.config import Config as RoadConfig
from pipeline.road.geometry import road_from_config
from pipeline.segment.config import Config as SegmentConfig
from pipeline.stats.anova import mixed_anova
from pipeline.stats.config import Config as StatsConfig


def _load_synthetic_runs():
    # the helper lives with the metrics tests; tests/ is not a package, so load it by path
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "metrics" / "synthetic_runs.py"
    spec = importlib.util.spec_from_file_location("metrics_synthetic_runs", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


_runs = _load_synthetic_runs()
DIRECTIONS, write_known_runs = _runs.DIRECTIONS, _runs.write_known_runs

CONDITIONS = [(h, f) for h in ["R4L4", "R3L5", "R2L1", "Personalised"] for f in (0.5, 0.92)]
PARTICIPANTS = {"1": "R3L5", "2": "R3L5", "3": "R3L5", "4": "curve_cutters", "5": "curve_cutters", "6": "curve_cutters"}
ROAD = RoadConfig(directions=DIRECTIONS)


def scale(p, hcr, ff):
    # driver torque differs per participant and condition (deterministic, irregular)
    return 0.3 + ((int(p) * 7 + len(hcr) * 3 + int(ff * 100)) % 11) / 10


def every(p, hcr, ff):
    return [2, 4, 5, 10, 20][(int(p) + len(hcr) + int(ff * 10)) % 5]


def signals(p, hcr, ff):
    return {"driver_scale": scale(p, hcr, ff), "oppose_every": every(p, hcr, ff), "fb_nm": 0.1 * scale(p, hcr, ff) + 0.2}


@pytest.fixture(scope="module")
def stage(tmp_path_factory):
    root = tmp_path_factory.mktemp("obj")
    write_known_runs(root / "runs", PARTICIPANTS, CONDITIONS, signals_of=signals, day1=False, training=False)
    run_metrics(root / "runs", root / "curve_metrics.parquet", MetricsConfig(), SegmentConfig(), ROAD, workers=2)
    conditions = pd.read_csv(root / "condition_metrics.csv", dtype={"participant": str})
    conflicts = pd.read_parquet(root / "curve_conflict_definitions.parquet")
    written = run_tables(conditions, Config(), StatsConfig(), root / "tables", "condition_metrics.csv", conflicts)
    return root, conditions, written


def test_sixteen_analyses_equal_direct_anova(stage):
    root, conditions, written = stage
    anova = pd.read_csv(written["anova"])
    assert len(anova.groupby(["measure", "direction", "phase"])) == 16
    assert len(anova) == 16 * 7
    sub = conditions[(conditions["direction"] == "right") & (conditions["phase"] == "curve")]
    want = mixed_anova(sub, "driver_torque_nm", "participant", ["hcr", "ff"], "group").set_index("effect")
    got = anova[(anova["measure"] == "driver_torque_nm") & (anova["direction"] == "right") & (anova["phase"] == "curve")].set_index("effect")
    np.testing.assert_allclose(got.loc[want.index, "F"], want["F"], rtol=1e-9, atol=1e-9)  # CSV round trip
    # driver torque in the known runs = the scale: the condition value is scale(p, hcr, ff)
    row = conditions[(conditions["participant"] == "4") & (conditions["hcr"] == "R2L1") & (conditions["ff"] == 0.92)]
    np.testing.assert_allclose(row["driver_torque_nm"], scale("4", "R2L1", 0.92), rtol=1e-6)
    np.testing.assert_allclose(row["conflict_time_pct"], 100 / every("4", "R2L1", 0.92))


def test_thesis_table_and_normality_written(stage):
    root, _, written = stage
    thesis = pd.read_csv(written["thesis"])
    assert len(thesis) == 16 * 7 and set(thesis["sig"]) <= {"**", "*", "-"}
    normality = pd.read_csv(written["normality"])
    assert len(normality) == 16 * 2 * 8
    md = (root / "tables" / TABLES["thesis_md"]).read_text()
    assert md.count("## ") == 4 and "SYNTHETIC" in md


def test_definition_comparison_has_every_definition_and_condition(stage):
    _, _, written = stage
    table = pd.read_csv(written["definitions"])
    assert set(table["conflict_definition"]) == {"thesis", "appendix_e_area", "appendix_e_threshold", "feedback"}
    assert (table.groupby("conflict_definition").size() == len(CONDITIONS)).all()
    assert (table.groupby("conflict_definition")["rank"].min() == 1).all()
    # thesis conflict time of a run is 100 / oppose_every (every curve, direction and phase): the
    # condition value is the mean over participants of 100 / every(p, hcr, ff), ranked descending
    thesis = table[table["conflict_definition"] == "thesis"].set_index(["hcr", "ff"])
    want = pd.Series({(h, f): np.mean([100 / every(p, h, f) for p in PARTICIPANTS]) for h, f in CONDITIONS})
    np.testing.assert_allclose(thesis.loc[want.index, "conflict_time_pct"], want, rtol=1e-9)
    want_rank = want.rank(ascending=False, method="min").astype(int)
    assert (thesis.loc[want.index, "rank"] == want_rank).all()


def test_figures_written_and_marked_synthetic(stage, monkeypatch):
    root, conditions, _ = stage
    labels = pd.DataFrame({"participant": list(PARTICIPANTS), "label": ["R3L5"] * 3 + ["R2L1", "R2L2", "R2L1"]})
    labels.to_csv(root / "labels.csv", index=False)
    titles = []
    import pipeline.figures.render as render
    import pipeline.parallel as parallel

    real_render = render._render

    def spy(job):
        make, args, formats, dpi = job

        def recording(*a):
            fig = make(*a)
            titles.append((make.__name__, fig._suptitle.get_text(), [t.get_text() for t in fig.texts]))
            return fig

        return real_render((recording, args, formats, dpi))

    monkeypatch.setattr(render, "_render", spy)
    monkeypatch.setattr(parallel, "default_workers", lambda requested=0: 1)  # draw in this process, seen by the spy
    written = run_figures(conditions, Config(figure_participant="4"), root / "figs", runs_dir=root / "runs",
                          labels_path=root / "labels.csv", metrics_cfg=MetricsConfig(), segment_cfg=SegmentConfig(),
                          road=road_from_config(ROAD))
    names = {p.name for p in written}
    # PNG only by default (figures.formats); synthetic data keep 'synthetic' in the file name
    assert len(names) == 7 and not [n for n in names if not n.endswith(".png")]
    for stem in ["overview_driver_torque_nm", "overview_conflict_time_pct", "overview_conflict_torque_nm",
                 "overview_feedback_torque_nm", "conflict_subgroups", "timeseries_p4", "trajectories_p4"]:
        assert f"{stem}_synthetic.png" in names
    assert len(titles) == 7  # every figure drawn once
    for stem, title, texts in titles:
        assert "synthetic" in title.lower() and "SYNTHETIC DATA" in texts, stem


def test_tables_kept_when_their_data_are_unchanged(stage, monkeypatch):
    """The tables of unchanged data are not recomputed (they were, on every run: the record
    listed the files in another order than the check read them); other data recompute them."""
    import pipeline.objective.tables as stage_module

    root, conditions, _ = stage
    conflicts = pd.read_parquet(root / "curve_conflict_definitions.parquet")
    calls = []
    original = stage_module._write_tables
    monkeypatch.setattr(stage_module, "_write_tables", lambda *a, **k: calls.append(1) or original(*a, **k))
    before = {name: (root / "tables" / name).read_bytes() for name in TABLES.values() if (root / "tables" / name).exists()}
    run_tables(conditions, Config(), StatsConfig(), root / "tables", "condition_metrics.csv", conflicts)
    assert calls == []
    assert {name: (root / "tables" / name).read_bytes() for name in before} == before
    changed = conditions.assign(driver_torque_nm=conditions["driver_torque_nm"] * 1.01)
    run_tables(changed, Config(), StatsConfig(), root / "tables", "condition_metrics.csv", conflicts)
    assert calls == [1]
    run_tables(conditions, Config(), StatsConfig(), root / "tables", "condition_metrics.csv", conflicts)  # restore


def test_deleted_tables_of_unchanged_data_come_back_from_the_cache(stage, monkeypatch):
    """dvc repro deletes the outputs before the stage runs: the tables of the same data are
    copied from the cache folder, byte for byte, not recomputed."""
    import shutil

    import pipeline.objective.tables as stage_module

    root, conditions, _ = stage
    conflicts = pd.read_parquet(root / "curve_conflict_definitions.parquet")
    run_tables(conditions, Config(), StatsConfig(), root / "tables", "condition_metrics.csv", conflicts)
    before = {p.name: p.read_bytes() for p in (root / "tables").iterdir() if p.suffix in (".csv", ".md")}
    shutil.rmtree(root / "tables")
    calls = []
    original = stage_module._write_tables
    monkeypatch.setattr(stage_module, "_write_tables", lambda *a, **k: calls.append(1) or original(*a, **k))
    run_tables(conditions, Config(), StatsConfig(), root / "tables", "condition_metrics.csv", conflicts)
    assert calls == []
    assert {p.name: p.read_bytes() for p in (root / "tables").iterdir() if p.suffix in (".csv", ".md")} == before
