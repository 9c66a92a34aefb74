"""Round trips: a log in each format, with lab column names and units, reads back to SI values."""

import math

import numpy as np
import pandas as pd
import pytest
from hsc_test_drive import drive_log

from pipeline.errors import PipelineError
from pipeline.ingest import ingest_run
from pipeline.ingest.readers import read_log
from pipeline.ingest.units import factor_to_si
from pipeline.road.geometry import default_road
from pipeline.schema import CHANNELS, RunMeta, read_run, write_run

from .conftest import SHORT_ROAD_DIRECTIONS, LAB, SUFFIX, WRITERS, lab_config, to_lab, write_mat73_log

ROAD = default_road(SHORT_ROAD_DIRECTIONS)
HAPTIC = RunMeta(participant="3", day=2, trial=1, condition={"hcr": "R3L5", "ff": 0.92})


@pytest.mark.parametrize("fmt", list(WRITERS))
def test_round_trip_each_format(fmt, short_log, tmp_path):
    path = WRITERS[fmt](to_lab(short_log), tmp_path / f"log{SUFFIX[fmt]}")
    df = ingest_run(path, HAPTIC, lab_config(), ROAD)
    assert list(df.columns) == list(CHANNELS)  # every channel, in schema order
    for ch in CHANNELS:
        np.testing.assert_allclose(df[ch], short_log[ch], rtol=1e-12, atol=1e-12, err_msg=f"{fmt}: {ch}")
    assert df.attrs["derived"] == []


def test_mat73_struct_fields_by_name_and_dotted_name(short_log, tmp_path):
    path = write_mat73_log(to_lab(short_log), tmp_path / "log.mat", struct="sim")
    columns, available = read_log(path)
    assert "note" not in available and "matrix" not in available  # char array and matrix are not channels
    assert {"Time_ms", "sim.Time_ms"} <= set(available)
    np.testing.assert_array_equal(columns["sim.SteeringWheelAngle"], to_lab(short_log)["SteeringWheelAngle"])


def test_canonical_names_and_units_need_no_mapping(short_log, tmp_path):
    # a log already in canonical names and SI units: the default (empty) mapping reads it as is
    path = tmp_path / "log.parquet"
    short_log.to_parquet(path)
    from pipeline.ingest.config import Config

    df = ingest_run(path, HAPTIC, Config(), ROAD)
    pd.testing.assert_frame_equal(df, short_log, check_exact=False, rtol=1e-15)


def test_written_run_keeps_float32_precision_that_matters(short_log, tmp_path):
    path = WRITERS["csv"](to_lab(short_log), tmp_path / "log.csv")
    df = ingest_run(path, HAPTIC, lab_config(), ROAD)
    out = write_run(df, HAPTIC, tmp_path / "run.parquet")
    back, meta = read_run(out)
    assert meta == HAPTIC
    np.testing.assert_array_equal(back["t"], df["t"])  # float64 kept exactly
    np.testing.assert_array_equal(back["station"], df["station"])
    # float32: relative error below 2^-24
    np.testing.assert_allclose(back["steer"], short_log["steer"], rtol=2**-23, atol=1e-30)


def test_time_starts_at_zero_and_jittered_stamps_pass(tmp_path):
    log = drive_log(duration_s=20.0, t0_s=3.0, jitter_s=0.003, seed=4)  # through the first curve
    path = WRITERS["parquet"](to_lab(log), tmp_path / "log.parquet")
    df = ingest_run(path, RunMeta(participant="1", day=1, trial=1), lab_config(), ROAD)
    np.testing.assert_allclose(df["t"], log["t"] - log["t"].iloc[0], atol=1e-12)


def test_unit_table_factors():
    assert factor_to_si("steer", "deg") == pytest.approx(math.pi / 180)
    assert factor_to_si("steer", "degrees") == pytest.approx(math.pi / 180)
    assert factor_to_si("station", "km") == 1000.0
    assert factor_to_si("t", "ms") == 0.001
    assert factor_to_si("torque_driver", "mNm") == 0.001
    assert factor_to_si("torque_driver", "kNm") == 1000.0
    assert factor_to_si("torque_driver", "N*m") == 1.0
    assert factor_to_si("curvature", "1/km") == 0.001


def test_unknown_unit_and_wrong_dimension_are_errors():
    with pytest.raises(PipelineError, match=r"unknown unit 'furlong'.*units for a length: m, km, cm, mm"):
        factor_to_si("station", "furlong")
    with pytest.raises(PipelineError, match=r"'deg' .* is an angle, but station is a length"):
        factor_to_si("station", "deg")
    with pytest.raises(PipelineError, match=r"column 'torque_driver'.*'MNm'"):
        factor_to_si("torque_driver", "MNm")  # case matters: mega, not milli


def test_unit_error_in_mapping_names_the_params(short_log, tmp_path):
    path = WRITERS["csv"](to_lab(short_log), tmp_path / "log.csv")
    cfg = lab_config().model_copy(update={"columns": {**lab_config().columns,
                                                      "steer": lab_config().columns["steer"].model_copy(update={"unit": "m"})}})
    with pytest.raises(PipelineError, match=r"params.yaml.*'m' of channel 'steer' \(column 'SteeringWheelAngle'\) is a length"):
        ingest_run(path, HAPTIC, cfg, ROAD)


def test_lab_mapping_matches_factors_typed_by_hand():
    for ch, (_, unit, factor) in LAB.items():
        assert factor_to_si(ch, unit) == pytest.approx(factor, rel=1e-15)
