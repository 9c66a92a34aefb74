"""Lab export formats: whitespace text, SimCreator/SimObserver .dat, decimal comma, units row,
header-less files, separator detection, channel scale/sign, and the JOAN preset."""

import math

import numpy as np
import pandas as pd
import pytest

from pipeline.errors import PipelineError
from pipeline.ingest import ingest_run
from pipeline.ingest.config import Config
from pipeline.ingest.presets import clock_to_seconds
from pipeline.road.geometry import default_road
from pipeline.schema import RunMeta

from .conftest import LAB, SHORT_ROAD_DIRECTIONS, lab_config, to_lab

ROAD = default_road(SHORT_ROAD_DIRECTIONS)
MANUAL = RunMeta(participant="3", day=1, trial=1)
HAPTIC = RunMeta(participant="3", day=2, trial=1, condition={"hcr": "R3L5", "ff": 0.92})


def assert_canonical(df, log, channels=None):
    for ch in channels or log.columns:
        np.testing.assert_allclose(df[ch], log[ch], rtol=1e-9, atol=1e-9, err_msg=ch)


def _lines(lab, sep, decimal=".", fmt="%.15g"):
    text = lab.to_csv(index=False, sep=sep, float_format=fmt)
    if decimal == ",":
        text = text.replace(".", ",")
    return text.splitlines()


def test_whitespace_delimited_text(short_log, tmp_path):
    lab = to_lab(short_log)
    path = tmp_path / "log.txt"
    # aligned columns, several spaces and a tab, as fixed-width exports are
    rows = ["  ".join(f"{c:>20s}" for c in lab.columns)] + ["\t".join(f"{v:20.15g}" for v in row) for row in lab.to_numpy()[:, :]]
    path.write_text("\n".join(rows) + "\n")
    assert_canonical(ingest_run(path, HAPTIC, lab_config(), ROAD), short_log)


def test_simcreator_dat_with_dot_as_missing(short_log, tmp_path):
    lab = to_lab(short_log)
    lines = _lines(lab, " ")
    cells = lines[101].split(" ")
    cells[list(lab.columns).index("DriverTorque")] = "."  # SimObserver's missing value
    lines[101] = " ".join(cells)
    path = tmp_path / "log.dat"
    path.write_text("\n".join(lines) + "\n")
    df = ingest_run(path, HAPTIC, lab_config(), ROAD)
    assert_canonical(df, short_log.drop(columns=["torque_driver"]))
    # the missing sample (row 101) is interpolated between its neighbours
    expected = 0.5 * (short_log["torque_driver"][99] + short_log["torque_driver"][101])
    assert df["torque_driver"][100] == pytest.approx(expected, rel=1e-12)


def test_decimal_comma_semicolon_and_units_row(short_log, tmp_path):
    lab = to_lab(short_log)
    lines = _lines(lab, ";", decimal=",")
    units = ";".join(f"[{LAB[ch][1]}]" for ch in short_log.columns)
    path = tmp_path / "log.csv"
    path.write_text("\n".join([lines[0], units, *lines[1:]]) + "\n")
    assert_canonical(ingest_run(path, HAPTIC, lab_config(), ROAD), short_log)  # all detected


def test_header_less_file_with_column_names_in_params(short_log, tmp_path):
    lab = to_lab(short_log)
    path = tmp_path / "log.csv"
    path.write_text("\n".join(_lines(lab, ",")[1:]) + "\n")
    assert_canonical(ingest_run(path, HAPTIC, lab_config(column_names=list(lab.columns)), ROAD), short_log)


def test_one_column_file_names_the_option(tmp_path):
    path = tmp_path / "log.csv"
    path.write_text("t\n0\n0.01\n")
    with pytest.raises(PipelineError, match=r"one column.*ingest.csv_delimiter"):
        ingest_run(path, MANUAL, Config(), ROAD)


def test_ambiguous_separator_names_the_option(tmp_path):
    path = tmp_path / "log.csv"
    path.write_text("a;b,c;d\n1;2,3;4\n5;6,7;8\n")
    with pytest.raises(PipelineError, match=r"ambiguous separator.*ingest.csv_delimiter"):
        ingest_run(path, MANUAL, Config(), ROAD)


def test_scale_and_sign_after_the_unit(short_log, tmp_path):
    # steering logged in degrees at the road wheels, positive clockwise: ratio 16, sign -1
    log = short_log.copy()
    log["steer"] = -np.degrees(short_log["steer"]) / 16.0
    path = tmp_path / "log.parquet"
    pd.DataFrame({"t": log["t"], "x": log["x"], "y": log["y"], "wheel": log["steer"],
                  "torque_driver": log["torque_driver"]}).to_parquet(path)
    cfg = Config(columns={"steer": {"column": "wheel", "unit": "deg", "scale": 16.0, "sign": -1}})
    df = ingest_run(path, MANUAL, cfg, ROAD)
    np.testing.assert_allclose(df["steer"], short_log["steer"], rtol=1e-12, atol=1e-15)


# -- JOAN -----------------------------------------------------------------------------------

def _joan_file(path, short_log, old_clock=False):
    """Written as tud-hri/joan's DataRecorderProcess writes it (modules/datarecorder/
    datarecorder_process.py): header ', '.join('.'.join(variable)), rows ', '.join(str(value));
    the ego vehicle's transform is a list [x, y, z, yaw, pitch, roll] in CARLA's left-handed
    frame (y right, yaw clockwise, degrees); the SensoDrive angle and torque positive clockwise."""
    variables = [["Carla Interface", "time"],
                 ["Carla Interface", "agents", "Ego Vehicle_1", "transform"],
                 ["Carla Interface", "agents", "Ego Vehicle_1", "applied_input"],
                 ["Hardware Manager", "inputs", "SensoDrive_1", "steering_angle"],
                 ["Hardware Manager", "inputs", "SensoDrive_1", "measured_torque"],
                 ["Hardware Manager", "inputs", "SensoDrive_1", "reverse"]]
    if old_clock:
        variables = variables[1:]
    lines = [", ".join(".".join(v) for v in variables)]
    t0_ns = 1.6e18 + 123456789.0
    for row in short_log.itertuples():  # one line per recorder tick, as JOAN writes it
        transform = [row.x, -row.y, 0.0, -math.degrees(row.psi), 0.0, 0.0]
        values = [t0_ns + row.t * 1e9, transform, [-row.steer / math.radians(450), 0.0, 0.0, 0.0, 0.3],
                  -row.steer, -row.torque_driver, False]
        if old_clock:
            values = values[1:]
        lines.append(", ".join(str(v) for v in values))
    if old_clock:  # the older recorder's first column: strftime('%H%M%S%f') of the tick's clock time
        stamps = [f"{int(14 * 3600 + 25 * 60 + 30 + t) // 3600:02d}{(int(14 * 3600 + 25 * 60 + 30 + t) // 60) % 60:02d}"
                  f"{int(14 * 3600 + 25 * 60 + 30 + t) % 60:02d}{round((t % 1) * 1e6):06d}" for t in short_log["t"]]
        lines = ["time, " + lines[0]] + [f"{s}, {line}" for s, line in zip(stamps, lines[1:])]
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.mark.parametrize("old_clock", [False, True], ids=["time_ns", "clock_string"])
def test_joan_preset_on_a_joan_recorder_file(short_log, tmp_path, old_clock):
    log = short_log.iloc[:2700]
    path = _joan_file(tmp_path / "joan.csv", log, old_clock)
    df = ingest_run(path, MANUAL, Config(preset="joan"), ROAD)
    assert sorted(df.attrs["derived"]) == ["curvature", "lateral", "station"]
    np.testing.assert_allclose(df["t"], log["t"] - log["t"].iloc[0], atol=2e-6)
    np.testing.assert_allclose(df["station"], log["station"], atol=1e-6)
    np.testing.assert_allclose(df["lateral"], log["lateral"], atol=1e-6)
    np.testing.assert_allclose(df["psi"], log["psi"], atol=1e-9)
    np.testing.assert_allclose(df["steer"], log["steer"], rtol=1e-12)
    np.testing.assert_allclose(df["torque_driver"], log["torque_driver"], rtol=1e-12)


def test_joan_pattern_matching_two_agents_is_an_error(short_log, tmp_path):
    path = _joan_file(tmp_path / "joan.csv", short_log.iloc[:10])
    text = path.read_text().replace("Carla Interface.agents.Ego Vehicle_1.applied_input", "Carla Interface.agents.Ego Vehicle_2.transform")
    path.write_text(text)
    with pytest.raises(PipelineError, match=r"matches 2 columns.*ingest.columns"):
        ingest_run(path, MANUAL, Config(preset="joan"), ROAD)


def test_clock_strings_to_seconds():
    # 14:25:30.123456, 14:25:30.133456, 23:59:59.995, 00:00:00.005 (after midnight)
    got = clock_to_seconds(np.array([142530123456, 142530133456, 235959995000, 5000], dtype=float))
    np.testing.assert_allclose(got, [51930.123456, 51930.133456, 86399.995, 86400.005], rtol=0, atol=1e-9)
