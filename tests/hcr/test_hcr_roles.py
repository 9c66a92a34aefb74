"""The hcr stage through the design's reference role (issue 23): a reference factor of any name,
class-average references derived from its class-pair levels, and nothing built without the role."""

import numpy as np
import pandas as pd
import pytest

from pipeline.classify.config import Config as ClassifyConfig
from pipeline.classify.tables import run_classify
from pipeline.config import parse_params
from pipeline.experiment import DesignConfig
from pipeline.hcr.config import Config as HcrConfig
from pipeline.hcr.profiles import CurveProfiles, profile_grid
from pipeline.hcr.references import NOTES_NAME, build_references, derived_class_pairs, run_hcr
from pipeline.road.config import Config as RoadConfig
from pipeline.road.geometry import road_from_config
from pipeline.schema import RunMeta, write_run
from pipeline.segment.config import Config as SegmentConfig
from pipeline.sim.config import VehicleConfig

V = 22.22
#: inward-offset waypoints over the curve phase (6 s) per class
SHAPES = {3: [0.3, 0.3], 5: [-0.3, -0.3], 2: [-0.3, 0.3], 1: [-0.3, 0.3, -0.3]}


def make_run(road, classes_by_direction, dt=0.01):
    """Lateral: the class shape in each curve phase, ramped in over the 2 s before curve start."""
    t = np.arange(0, road.length_m / V, dt)
    s = V * t
    lat = np.zeros_like(t)
    for row in road.curves.itertuples():
        sign = 1.0 if row.direction == "left" else -1.0
        w = SHAPES[classes_by_direction[row.direction]]
        tc = t - row.station_start / V
        phase = (tc >= 0) & (tc < 6)
        lat[phase] = sign * np.interp(tc[phase] / 6 * (len(w) - 1), np.arange(len(w)), w)
        ramp = (tc >= -2) & (tc < 0)
        lat[ramp] = sign * w[0] * (tc[ramp] + 2) / 2
    return pd.DataFrame({"t": t, "station": s, "lateral": lat, "curvature": road.curvature(s)})


def lab_design(levels, reference="trajectory") -> DesignConfig:
    # the gain written first: the design's order, not the roles, orders the columns
    return DesignConfig(groups=["A"], within={"authority": [0.4, 0.8], "trajectory": levels},
                        roles={"reference": reference, "gain": "authority"}, training=[])


@pytest.fixture()
def lab(tmp_path):
    """Two day-1 drivers (R3L5, R2L1) and a haptic run each, the factors named trajectory and authority."""
    road_cfg = RoadConfig(directions="LRRL")
    road = road_from_config(road_cfg)
    runs = tmp_path / "runs"
    manual = {"authority": None, "trajectory": None}
    for p, classes in (("1", {"right": 3, "left": 5}), ("2", {"right": 2, "left": 1})):
        for trial in (1, 2):
            write_run(make_run(road, classes), RunMeta(p, 1, trial, condition=manual), runs / f"{p}_{trial}.parquet")
        write_run(make_run(road, classes), RunMeta(p, 2, 1, condition={"authority": 0.4, "trajectory": "R3L5"}, group="A"),
                  runs / f"{p}_h.parquet")
    return tmp_path, road, road_cfg


def _stage(tmp, road, road_cfg, design, cfg=None):
    out = tmp / "processed" / "curves.csv"
    seg = SegmentConfig()
    run_classify(tmp / "runs", out, ClassifyConfig(), seg, road, road_cfg, design=design)
    return run_hcr(out, tmp / "runs", tmp / "hcr", cfg or HcrConfig(), seg, road, road_cfg, VehicleConfig(),
                   optimality_out=tmp / "tables" / "hcr_optimality.csv", design=design)


def test_class_pairs_default_to_the_reference_levels_that_are_class_labels():
    assert derived_class_pairs(["R4L4", "R3L5", "R2L1", "Personalised"]) == ["R4L4", "R3L5", "R2L1"]
    assert derived_class_pairs(["inner", "centre", "outer"]) == []
    assert derived_class_pairs(["R8L1", "R0L4", "r3l5", "R3L5x", "R3L5"]) == ["R3L5"]  # classes are 1..7
    assert HcrConfig().class_pairs is None


def test_a_reference_factor_of_another_name(lab):
    tmp, road, road_cfg = lab
    result = _stage(tmp, road, road_cfg, lab_design(["R4L4", "R3L5"]))
    index = result["index"]
    assert list(index.columns[:2]) == ["trajectory", "kind"]
    # the class averages of the factor's class-pair levels only (no thesis R2L1), the centreline, one per driver
    assert sorted(index["file"]) == ["centreline.parquet", "class_R3L5.parquet", "class_R4L4.parquet",
                                     "personalised_p1.parquet", "personalised_p2.parquet"]
    assert (index["status"] == "ok").all()
    written = pd.read_csv(tmp / "hcr" / "index.csv", dtype=str)
    assert list(written["trajectory"]) == ["centreline", "R4L4", "R3L5", "Personalised", "Personalised"]
    # R3L5 = driver 1's curves (class 5 left: -0.3 outer; class 3 right: -0.3 inner), as built by hand
    ref = pd.read_parquet(tmp / "hcr" / "class_R3L5.parquet")
    for k in (0, 1):
        s0 = road.curves["station_start"].iloc[k]
        inside = (ref["station"] > s0 + 10) & (ref["station"] < s0 + 120)
        np.testing.assert_allclose(ref.loc[inside, "lateral"], -0.3, atol=1e-6)
    # the optimality table names the level by the factor and the file as reference_file; no
    # Personalised level in the design: no personalised rows
    opt = pd.read_csv(tmp / "tables" / "hcr_optimality.csv", dtype={"participant": str})
    assert list(opt.columns) == ["trajectory", "participant", "reference_file", "direction", "min_tlc_s",
                                 "max_lat_acc_mps2", "synthetic"]
    assert sorted(set(opt["reference_file"])) == ["centreline", "class_R3L5", "class_R4L4"]
    assert not (tmp / "hcr" / NOTES_NAME).exists()


def test_a_factor_named_reference_keeps_its_column(lab):
    tmp, road, road_cfg = lab
    for f in (tmp / "runs").glob("*.parquet"):  # the same runs with the factor named `reference`
        from pipeline.schema import read_run

        df, meta = read_run(f)
        cond = {("reference" if k == "trajectory" else k): v for k, v in meta.condition.items()}
        write_run(df, RunMeta(meta.participant, meta.day, meta.trial, condition=cond, group=meta.group), f)
    design = DesignConfig(groups=["A"], within={"reference": ["R3L5", "Personalised"], "authority": [0.4, 0.8]},
                          roles={"reference": "reference", "gain": "authority"}, training=[])
    result = _stage(tmp, road, road_cfg, design)
    opt = pd.read_csv(tmp / "tables" / "hcr_optimality.csv", dtype={"participant": str})
    assert list(opt.columns[:3]) == ["reference", "participant", "reference_file"]
    # a Personalised level: the drivers' own references are in the table, one per driver and direction
    personal = opt[opt["reference"] == "Personalised"]
    assert sorted(personal["participant"].unique()) == ["1", "2"] and len(personal) == 4
    assert set(result["index"]["reference"]) == {"centreline", "R3L5", "Personalised"}


def test_levels_that_are_no_class_labels_build_no_class_average_and_warn_nothing(lab):
    tmp, road, road_cfg = lab
    for f in (tmp / "runs").glob("*_h.parquet"):
        from pipeline.schema import read_run

        df, meta = read_run(f)
        write_run(df, RunMeta(meta.participant, 2, 1, condition={"authority": 0.4, "trajectory": "centre"}, group="A"), f)
    result = _stage(tmp, road, road_cfg, lab_design(["inner", "centre", "outer"]))
    index = result["index"]
    assert "class_average" not in set(index["kind"])
    assert (index["status"] == "ok").all()  # nothing failed, so the stage warns about nothing
    assert sorted(index["kind"]) == ["centreline", "personalised", "personalised"]


def test_the_thesis_defaults_derive_the_demo_pairs():
    grid = profile_grid(0.5, V, 5.0, 6.0)
    profiles = CurveProfiles(pd.DataFrame(columns=["participant", "day", "training", "class", "direction"]), grid,
                             np.zeros((0, grid.size)))
    classes = pd.DataFrame(columns=["participant", "direction", "dominant_class"])
    thesis = DesignConfig()
    _, index = build_references(profiles, classes, HcrConfig(), reference="hcr", levels=thesis.within["hcr"])
    rows = index[index["kind"] == "class_average"].set_index("hcr")["status"]
    assert list(rows.index) == ["R4L4", "R3L5", "R2L1"]
    assert rows["R4L4"] == "ok"  # the centreline in both directions needs no curve
    assert rows["R2L1"].startswith("no usable day-1 curves")
    # an explicit list wins over the levels
    _, index = build_references(profiles, classes, HcrConfig(class_pairs=["R4L4"]), reference="hcr",
                                levels=thesis.within["hcr"])
    assert list(index.loc[index["kind"] == "class_average", "hcr"]) == ["R4L4"]


def test_without_a_reference_role_nothing_is_built_and_the_notes_say_why(lab):
    tmp, road, road_cfg = lab
    design = DesignConfig(groups=["A"], within={"authority": [0.4, 0.8], "trajectory": ["R4L4", "R3L5"]},
                          roles={"reference": None, "gain": "authority"}, training=[])
    # what an earlier run with the role wrote must not outlive it
    _stage(tmp, road, road_cfg, lab_design(["R4L4", "R3L5"]))
    assert (tmp / "tables" / "hcr_optimality.csv").exists() and list((tmp / "hcr").glob("*.parquet"))
    result = _stage(tmp, road, road_cfg, design)
    assert result["index"].empty and len(result["notes"]) == 1
    assert "design.roles.reference is null" in result["notes"][0]
    assert (tmp / "hcr" / NOTES_NAME).read_text().strip() == result["notes"][0]
    assert not list((tmp / "hcr").glob("*.parquet")) and not (tmp / "hcr" / "index.csv").exists()
    assert not (tmp / "tables" / "hcr_optimality.csv").exists()
    # the classify stage says why its shares are empty
    notes = (tmp / "processed" / "classify_notes.txt").read_text()
    assert "design.roles.reference is null" in notes
    assert pd.read_csv(tmp / "processed" / "reclassification_shares.csv").empty
    # with the role again, the notes go
    _stage(tmp, road, road_cfg, lab_design(["R4L4", "R3L5"]))
    assert not (tmp / "hcr" / NOTES_NAME).exists() and not (tmp / "processed" / "classify_notes.txt").exists()


def test_the_stage_declares_only_its_notes_folder_without_the_role():
    from pipeline.hcr.step import FIGURES_DIR, OPTIMALITY, OUT_DIR, declare

    with_role = parse_params({"design": {"roles": {"reference": "hcr", "gain": "ff"}}})
    without = parse_params({"design": {"roles": {"reference": None, "gain": "ff"}}})
    assert declare(with_role).outs == (OUT_DIR, FIGURES_DIR, OPTIMALITY)
    assert declare(without).outs == (OUT_DIR,)
