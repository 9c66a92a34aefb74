"""The generated experiment: deterministic, labelled synthetic, groups from the classifier."""

import numpy as np
import pandas as pd
import pytest

from pipeline.classify.rules import classify_run
from pipeline.classify.drivers import driver_classes, driver_labels
from pipeline.config import parse_params
from pipeline.errors import PipelineError
from pipeline.road.geometry import default_road
from pipeline.schema import read_run, read_run_meta
from pipeline.segment.curves import segment_run
from pipeline.synth.generate import generate_experiment

TINY = {"synth": {"scale": "tiny", "scales": {
    "tiny": {"n_day1": 6, "n_day2_r3l5": 2, "n_day2_cutters": 2, "directions": "LR",
             "class_mix": {"R3L5": 0.4, "R2L1": 0.4, "R2L2": 0.2}},
}}, "design": {"roles": {"reference": "hcr", "gain": "ff"}}}
PARAMS = parse_params(TINY)


@pytest.fixture(scope="module")
def two_generations(tmp_path_factory):
    a = tmp_path_factory.mktemp("a")
    b = tmp_path_factory.mktemp("b")
    runs_a = generate_experiment(PARAMS, a, seed=11, workers=2)
    runs_b = generate_experiment(PARAMS, b, seed=11, workers=1)
    return a, b, runs_a, runs_b


def test_same_seed_gives_identical_data_whatever_the_worker_count(two_generations):
    a, b, runs_a, runs_b = two_generations
    pd.testing.assert_frame_equal(runs_a, runs_b)
    for name in ("runs.csv", "participants.csv", "intended_classes.csv"):
        assert (a / name).read_bytes() == (b / name).read_bytes()
    for f in runs_a["file"]:
        da, ma = read_run(a / f)
        db, mb = read_run(b / f)
        assert ma == mb
        assert np.array_equal(da.to_numpy(), db.to_numpy())


def test_another_seed_gives_other_data(two_generations, tmp_path):
    a, _, runs_a, _ = two_generations
    other = generate_experiment(PARAMS, tmp_path, seed=12, workers=1)
    f = runs_a["file"].iloc[1]
    assert not np.array_equal(read_run(a / f)[0]["lateral"].to_numpy(), read_run(tmp_path / f)[0]["lateral"].to_numpy())
    assert (other["day"] == 1).sum() == (runs_a["day"] == 1).sum()


def test_everything_is_labelled_synthetic(two_generations):
    a, _, runs, _ = two_generations
    files = sorted(p.name for p in a.glob("*.parquet"))
    assert files == sorted(runs["file"])
    assert all("synthetic" in f for f in files)
    assert runs["synthetic"].all()
    assert all(read_run_meta(a / f).synthetic for f in files)
    assert pd.read_csv(a / "participants.csv")["synthetic"].all()
    assert "SYNTHETIC" in (a / "README.txt").read_text()


def test_design_counts_and_conditions(two_generations):
    a, _, runs, _ = two_generations
    day1 = runs[runs["day"] == 1]
    assert len(day1) == 6 * 3 and (day1.groupby("participant")["training"].sum() == 1).all()
    day2 = runs[runs["day"] == 2]
    assert day2["participant"].nunique() == 4
    for _, part in day2.groupby("participant"):
        measured = part[~part["training"]]
        assert sorted(zip(measured["hcr"], measured["ff"])) == sorted(
            (h, g) for h in ["R4L4", "R3L5", "R2L1", "Personalised"] for g in [0.5, 0.92])
        train = part[part["training"]]
        assert sorted(train["hcr"].fillna("manual")) == ["R4L4", "manual"]
    participants = pd.read_csv(a / "participants.csv", dtype={"participant": str})
    assert set(participants.columns) >= {"participant", "group", "intended_right_class", "intended_left_class",
                                         "adaptation", "synthetic", "age", "gender", "licence_years"}
    assert ((participants["adaptation"] >= 0) & (participants["adaptation"] <= 1)).all()
    assert (participants["licence_years"] <= participants["age"] - 18).all()


def test_day2_groups_follow_the_classifier_rerun_on_the_written_day1_logs(two_generations):
    a, _, runs, _ = two_generations
    road = default_road("LR")
    tables = []
    for r in runs[runs["day"] == 1].itertuples():
        df, meta = read_run(a / r.file)
        cl = classify_run(df, segment_run(df, PARAMS.segment, road), PARAMS.classify)
        tables.append(cl.assign(participant=meta.participant, day=1, trial=meta.trial, training=meta.training))
    labels = driver_labels(driver_classes(pd.concat(tables))).set_index("participant")["label"]
    day2 = runs[runs["day"] == 2].drop_duplicates("participant")
    for r in day2.itertuples():
        if r.group == "R3L5":
            assert labels[str(r.participant)] == "R3L5"
        elif labels[str(r.participant)] not in ("R2L1", "R2L2", "R1L1"):
            # a fill-in from other curve-cutting labels is allowed only when reported
            assert runs.attrs["warnings"] and labels[str(r.participant)][1] in "12" and labels[str(r.participant)][3] in "12"


def test_without_the_roles_the_demo_refuses_before_simulating(tmp_path):
    params = parse_params({"synth": TINY["synth"]})  # design.roles null/null
    with pytest.raises(PipelineError, match=r"design\.roles\.reference and design\.roles\.gain") as err:
        generate_experiment(params, tmp_path, seed=11, workers=1)
    assert err.value.column == "design.roles"
    assert not list(tmp_path.glob("*.parquet"))


def test_the_roles_name_the_manifest_columns(two_generations, tmp_path):
    # the same experiment with the factors named otherwise and the gain written first
    a, _, runs_a, _ = two_generations
    lab = parse_params({**TINY, "design": {
        "within": {"authority": [0.5, 0.92], "trajectory": ["R4L4", "R3L5", "R2L1", "Personalised"]},
        "roles": {"reference": "trajectory", "gain": "authority"},
        "training": [{"trajectory": "R4L4", "authority": 0.92}]}})
    runs = generate_experiment(lab, tmp_path, seed=11, workers=2)
    assert list(runs.columns) == ["file", "participant", "day", "authority", "trajectory", "trial", "training",
                                  "synthetic", "group", "order"]
    expected = runs_a.rename(columns={"hcr": "trajectory", "ff": "authority"})[list(runs.columns)]
    # the same runs; a run's file name spells its condition in the design's order (0.5-R3L5)
    pd.testing.assert_frame_equal(runs.drop(columns="file"), expected.drop(columns="file"))
    assert "synthetic_p1_d2_0.92-R4L4_train1.parquet" in set(runs["file"])
    written = pd.read_csv(tmp_path / "runs.csv")
    assert list(written.columns) == list(runs.columns)
    for fa, fb in zip(runs_a["file"].iloc[[0, 19, -1]], runs["file"].iloc[[0, 19, -1]]):
        da, ma = read_run(a / fa)
        db, mb = read_run(tmp_path / fb)
        assert np.array_equal(da.to_numpy(), db.to_numpy())
        assert mb.condition == {"authority": ma.level("ff"), "trajectory": ma.level("hcr")}
        assert list(mb.condition) == ["authority", "trajectory"]
