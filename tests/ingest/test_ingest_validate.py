"""Every bad input gives a message naming the file, the channel or row, and what to do."""

import re

import numpy as np
import pytest
from hsc_test_drive import SPEED_MPS

from pipeline.errors import PipelineError
from pipeline.ingest import ingest_run
from pipeline.road.geometry import default_road
from pipeline.schema import RunMeta

from .conftest import SHORT_ROAD_DIRECTIONS, LAB, lab_config, to_lab, write_csv_log, write_parquet_log

ROAD = default_road(SHORT_ROAD_DIRECTIONS)
MANUAL = RunMeta(participant="3", day=1, trial=1)
HAPTIC = RunMeta(participant="3", day=2, trial=1, condition={"hcr": "R3L5", "ff": 0.5})


def expect_error(path, pattern, meta=MANUAL, cfg=None):
    with pytest.raises(PipelineError) as info:
        ingest_run(path, meta, cfg or lab_config(), ROAD)
    err = info.value
    text = str(err)
    assert err.file == str(path) and str(path) in text
    assert err.hint, "every error says what to do"
    assert re.search(pattern, text), text
    return err


@pytest.fixture
def lab(short_log):
    return to_lab(short_log)


def test_empty_file(tmp_path):
    path = tmp_path / "empty.csv"
    path.write_bytes(b"")
    expect_error(path, "empty file")


def test_header_only_csv(lab, tmp_path):
    path = tmp_path / "header.csv"
    path.write_text(",".join(lab.columns) + "\n")
    expect_error(path, "no samples")


def test_truncated_csv_last_line_cut(lab, tmp_path):
    path = write_csv_log(lab, tmp_path / "cut.csv")
    data = path.read_bytes()
    path.write_bytes(data[: data.rstrip(b"\n").rfind(b",") - 3])  # cut inside the last row
    err = expect_error(path, r"row \d+.*fields but the header has 12 \(truncated")
    assert err.row == len(lab)


def test_ragged_row_in_the_middle(lab, tmp_path):
    path = write_csv_log(lab, tmp_path / "ragged.csv")
    lines = path.read_text().splitlines()
    lines[101] += ",7"  # data row 101 gets a 13th field
    path.write_text("\n".join(lines) + "\n")
    err = expect_error(path, r"row 101.*13 fields")
    assert err.row == 101


def test_missing_channel_names_channel_and_column(lab, tmp_path):
    path = write_csv_log(lab.drop(columns=["SteeringWheelAngle"]), tmp_path / "nosteer.csv")
    err = expect_error(path, r"missing channel.*steer \(looked for column 'SteeringWheelAngle'\)")
    assert err.column == "steer"


def test_haptic_run_needs_the_controller_torques(lab, tmp_path):
    path = write_csv_log(lab.drop(columns=["FFTorque", "FBTorque"]), tmp_path / "notorque.csv")
    expect_error(path, r"haptic.*torque_ff.*torque_fb", meta=HAPTIC)
    assert len(ingest_run(path, MANUAL, lab_config(), ROAD)) == len(lab)  # fine for a manual run


def test_non_numeric_cell(lab, tmp_path):
    bad = lab.astype({"DriverTorque": object})
    bad.loc[100, "DriverTorque"] = "abc"
    path = write_csv_log(bad, tmp_path / "text.csv")
    err = expect_error(path, r"row 101, column 'torque_driver'.*'abc'")
    assert err.row == 101


@pytest.mark.parametrize("kind, shift, pattern", [("duplicated", 1, "duplicated time"), ("decreasing", 2, "time decreases")])
def test_time_not_increasing(lab, tmp_path, kind, shift, pattern):
    bad = lab.copy()
    bad.loc[500, "Time_ms"] = bad.loc[500 - shift, "Time_ms"]
    path = write_parquet_log(bad, tmp_path / f"{kind}.parquet")
    err = expect_error(path, rf"row 501, column 't'.*{pattern}")
    assert err.row == 501


def test_sampling_rate_far_off(lab, tmp_path):
    path = write_parquet_log(lab.iloc[::2], tmp_path / "50hz.parquet")
    expect_error(path, r"column 't'.*median sampling rate 50 Hz, but 100 Hz")


def test_long_nan_gap_names_channel_and_rows(lab, tmp_path):
    bad = lab.copy()
    bad.loc[1000:1099, "SteeringWheelAngle"] = np.nan  # 100 samples = 1 s > 0.2 s
    path = write_csv_log(bad, tmp_path / "gap.csv")
    err = expect_error(path, r"row 1001-1100, column 'steer'.*100 missing samples \(1 s\)")
    assert err.column == "steer"


def test_short_nan_gap_is_interpolated_linearly(lab, short_log, tmp_path):
    bad = lab.copy()
    bad.loc[200:209, "Distance_km"] = np.nan  # 0.1 s of a channel linear in time
    path = write_csv_log(bad, tmp_path / "shortgap.csv")
    df = ingest_run(path, MANUAL, lab_config(), ROAD)
    np.testing.assert_allclose(df["station"].iloc[200:210], SPEED_MPS * short_log["t"].iloc[200:210], rtol=1e-12)


@pytest.mark.parametrize("channel", ["steer", "psi"])
def test_degrees_declared_as_radians(lab, tmp_path, channel):
    path = write_parquet_log(lab, tmp_path / "deg.parquet")  # lab columns are in degrees
    cfg = lab_config()
    columns = {**cfg.columns, channel: cfg.columns[channel].model_copy(update={"unit": "rad"})}
    err = expect_error(path, rf"column '{channel}'.*declared in rad.*looks like degrees", cfg=cfg.model_copy(update={"columns": columns}))
    assert err.column == channel
    assert LAB[channel][1] == "deg"


def test_unknown_format(tmp_path):
    path = tmp_path / "log.xlsx"
    path.write_bytes(b"PK\x03\x04")
    expect_error(path, "unknown log format")


def test_damaged_parquet(lab, tmp_path):
    path = write_parquet_log(lab, tmp_path / "damaged.parquet")
    path.write_bytes(path.read_bytes()[:200])
    expect_error(path, "cannot read Parquet")
