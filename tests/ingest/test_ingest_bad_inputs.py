"""Nothing implausible gets in (issue 13): one test per kind of bad input."""

import numpy as np
import pytest
import scipy.io

from pipeline.errors import PipelineError
from pipeline.ingest import ingest_manifest, ingest_run, read_manifest
from pipeline.road.config import Config as RoadConfig
from pipeline.road.geometry import default_road
from pipeline.schema import RunMeta

from .conftest import SHORT_ROAD_DIRECTIONS, lab_config, to_lab, write_csv_log, write_parquet_log
from .test_ingest_validate import expect_error

ROAD = default_road(SHORT_ROAD_DIRECTIONS)
MANUAL = RunMeta(participant="3", day=1, trial=1)


@pytest.fixture
def lab(short_log):
    return to_lab(short_log)


@pytest.mark.parametrize("value", [np.inf, -np.inf])
def test_infinite_value_in_a_torque_channel(lab, tmp_path, value):
    bad = lab.copy()
    bad.loc[700, "DriverTorque"] = value
    path = write_csv_log(bad, tmp_path / "inf.csv")  # pandas writes inf / -inf
    err = expect_error(path, r"row 701, column 'torque_driver'.*non-finite value")
    assert err.row == 701


def test_duplicated_column_csv(lab, tmp_path):
    path = tmp_path / "dup.csv"
    body = lab.assign(Zero=0.0)
    text = body.to_csv(index=False).replace(",Zero", ",SteeringWheelAngle", 1)  # a second, all-zero steer column
    path.write_text(text)
    err = expect_error(path, r"column 'SteeringWheelAngle'.*occurs twice \(positions 8 and 13\)")
    assert err.column == "SteeringWheelAngle"


def test_duplicated_column_parquet(lab, tmp_path):
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.Table.from_pandas(lab, preserve_index=False)
    table = table.append_column("DriverTorque", pa.array(np.zeros(len(lab))))
    path = tmp_path / "dup.parquet"
    pq.write_table(table, path)
    expect_error(path, r"'DriverTorque' occurs twice")


def test_duplicated_column_mat(lab, tmp_path):
    path = tmp_path / "dup.mat"
    data = {c: lab[c].to_numpy()[:, None] for c in lab.columns}
    scipy.io.savemat(path, {"data": data, "other": {"DriverTorque": np.zeros((len(lab), 1))}})
    expect_error(path, r"'DriverTorque' occurs twice in the MATLAB file \(data.DriverTorque and other.DriverTorque\)")


def test_logged_lateral_in_cm_declared_as_m(lab, tmp_path):
    path = write_parquet_log(lab, tmp_path / "cm.parquet")  # LatOffset_cm holds centimetres
    cfg = lab_config()
    columns = {**cfg.columns, "lateral": cfg.columns["lateral"].model_copy(update={"unit": "m"})}
    err = expect_error(path, r"column 'lateral'.*\|lateral\| = .* m \(logged\) exceeds ingest.max_abs_lateral_m = 10 m.*wrong unit",
                       cfg=cfg.model_copy(update={"columns": columns}))
    assert err.row is not None


def test_derived_lateral_in_a_wrong_frame(short_log, tmp_path):
    # x, y logged in a frame shifted 40 m sideways, no ingest.frame: the derived lateral is ~40 m
    log = short_log.drop(columns=["station", "lateral", "curvature"]).assign(y=short_log["y"] + 40.0)
    path = write_csv_log(to_lab(log), tmp_path / "frame.csv")
    expect_error(path, r"\(derived from x, y and the road\) exceeds.*ingest.frame")
    cfg = lab_config(frame={"origin_m": (0.0, 40.0)})  # the frame fixes it
    df = ingest_run(path, MANUAL, cfg, ROAD)
    np.testing.assert_allclose(df["lateral"], short_log["lateral"], atol=1e-6)


def test_log_covering_fewer_curves_than_the_road(lab, tmp_path):
    path = write_parquet_log(lab.iloc[:51], tmp_path / "half_second.parquet")  # 0.5 s
    err = expect_error(path, r"covers 0 of the road's 1 curves")
    assert err.column == "station"
    training = RunMeta(participant="3", day=2, trial=1, training=True)
    expect_error(path, r"covers 0 of the road's 1 curves", meta=training)  # training runs too
    full = write_parquet_log(lab, tmp_path / "full.parquet")
    with pytest.raises(PipelineError, match=r"covers 1 of the road's 4 curves.*curve\(s\) 2, 3, 4 not driven"):
        ingest_run(full, MANUAL, lab_config(), default_road("LRRL"))


def test_text_file_named_mat(tmp_path):
    path = tmp_path / "log.mat"
    path.write_text("t,steer\n0,0\n0.01,0\n")
    expect_error(path, r"not a MATLAB file")


def _manifest(tmp_path, rows):
    (tmp_path / "participants.csv").write_text("participant,group\n1,R3L5\n../../../x,R3L5\n")
    runs = tmp_path / "runs.csv"
    runs.write_text("file,participant,day,hcr,ff,trial,training\n" + "".join(r + "\n" for r in rows))
    return runs


def test_same_file_under_two_trials(tmp_path):
    for name in ["a.csv", "b.csv"]:
        (tmp_path / name).write_text("t\n0\n")
    runs = read_manifest(_manifest(tmp_path, ["a.csv,1,1,,,1,0", "a.csv,1,1,,,2,0", "b.csv,1,1,,,3,0"]))
    assert [r.error is None for r in runs] == [False, False, True]
    assert "also listed as run(s) ['p1_d1_manual_t2']" in str(runs[0].error)
    assert runs[0].error.row == 1 and runs[1].error.row == 2 and runs[0].error.column == "file"


def test_same_file_in_two_manifests(short_log, tmp_path):
    write_csv_log(to_lab(short_log), tmp_path / "a.csv")
    (tmp_path / "extra").mkdir()
    first = _manifest(tmp_path, ["a.csv,1,1,,,1,0"])
    (tmp_path / "extra" / "participants.csv").write_text("participant,group\n1,R3L5\n")
    (tmp_path / "extra" / "runs.csv").write_text("file,participant,day,hcr,ff,trial,training\n../a.csv,1,1,,,2,0\n")
    summary = ingest_manifest([first, tmp_path / "extra" / "runs.csv"], None, tmp_path / "out", lab_config(),
                              RoadConfig(directions=SHORT_ROAD_DIRECTIONS), progress=False)
    assert len(summary.failures) == 2 and not summary.ingested
    assert not list((tmp_path / "out").glob("*.parquet"))  # nothing written for either


@pytest.mark.parametrize("column, value", [("participant", "../../../x"), ("participant", ".."), ("hcr", "R2/L1"), ("hcr", "..")])
def test_names_that_become_file_names_are_refused(tmp_path, column, value):
    (tmp_path / "a.csv").write_text("t\n0\n")
    participant = value if column == "participant" else "1"
    if column == "participant":
        (tmp_path / "participants.csv").write_text(f"participant,group\n{value},R3L5\n")
    else:
        (tmp_path / "participants.csv").write_text("participant,group\n1,R3L5\n")
    hcr, ff, day = (value, "0.5", 2) if column == "hcr" else ("", "", 1)
    runs = tmp_path / "runs.csv"
    runs.write_text(f"file,participant,day,hcr,ff,trial,training\na.csv,{participant},{day},{hcr},{ff},1,0\n")
    (run,) = read_manifest(runs)
    assert run.meta is None and run.error.column == column
    assert "cannot be part of a file name" in str(run.error) and run.error.hint


def test_a_bad_run_writes_nothing_and_the_others_go_on(lab, tmp_path):
    bad = lab.copy()
    bad.loc[5, "HSCTorque"] = np.inf
    write_csv_log(lab, tmp_path / "good.csv")
    write_csv_log(bad, tmp_path / "bad.csv")
    runs = _manifest(tmp_path, ["good.csv,1,1,,,1,0", "bad.csv,1,1,,,2,0"])
    summary = ingest_manifest(runs, None, tmp_path / "out", lab_config(), RoadConfig(directions=SHORT_ROAD_DIRECTIONS), progress=False)
    assert summary.ingested == ["p1_d1_manual_t1"] and len(summary.failures) == 1
    assert "row 6, column 'torque_hsc'" in summary.failures[0].what
    assert sorted(p.name for p in (tmp_path / "out").glob("*.parquet")) == ["p1_d1_manual_t1.parquet"]
