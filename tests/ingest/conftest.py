"""Test logs in a lab's own column names and units, written in each supported format."""

import importlib.util
import sys
from pathlib import Path

import h5py
import numpy as np
import pandas as pd
import pytest
import scipy.io

_NAME = "hsc_test_drive"
if _NAME not in sys.modules:
    _spec = importlib.util.spec_from_file_location(_NAME, Path(__file__).resolve().parent / "drive_helper.py")
    _module = importlib.util.module_from_spec(_spec)
    sys.modules[_NAME] = _module
    _spec.loader.exec_module(_module)

from hsc_test_drive import drive_log  # noqa: E402

from pipeline.ingest.config import Config  # noqa: E402

#: canonical channel -> (lab column, lab unit, factor lab unit -> SI), factors typed by hand
LAB = {
    "t": ("Time_ms", "ms", 1e-3),
    "station": ("Distance_km", "km", 1e3),
    "x": ("PosX", "m", 1.0),
    "y": ("PosY", "m", 1.0),
    "psi": ("Heading", "deg", np.pi / 180),
    "lateral": ("LatOffset_cm", "cm", 1e-2),
    "curvature": ("RoadCurvature", "1/km", 1e-3),
    "steer": ("SteeringWheelAngle", "deg", np.pi / 180),
    "torque_driver": ("DriverTorque", "mNm", 1e-3),
    "torque_hsc": ("HSCTorque", "Nm", 1.0),
    "torque_ff": ("FFTorque", "Ncm", 1e-2),
    "torque_fb": ("FBTorque", "Nm", 1.0),
}
SHORT_S = 27.0  # through the first curve (10.8 s to 16.8 s), ending before the second (27.6 s)
#: the road of the short logs: the first curve of the default road (ingest refuses a log that misses a curve)
SHORT_ROAD_DIRECTIONS = "L"


def lab_config(**overrides) -> Config:
    columns = {ch: {"column": col, "unit": unit} for ch, (col, unit, _) in LAB.items()}
    return Config(columns=columns, workers=1, **overrides)


def to_lab(df: pd.DataFrame) -> pd.DataFrame:
    """A canonical (SI) log in the lab's names and units."""
    return pd.DataFrame({LAB[ch][0]: df[ch].to_numpy() / LAB[ch][2] for ch in df.columns})


def write_csv_log(lab: pd.DataFrame, path: Path) -> Path:
    lab.to_csv(path, index=False)
    return path


def write_parquet_log(lab: pd.DataFrame, path: Path) -> Path:
    lab.to_parquet(path, index=False)
    return path


def write_mat5_log(lab: pd.DataFrame, path: Path) -> Path:
    """MATLAB v5: the channels as fields of a struct ``data`` (column vectors)."""
    scipy.io.savemat(path, {"data": {c: lab[c].to_numpy()[:, None] for c in lab.columns}, "fs": 100.0})
    return path


def write_mat73_log(lab: pd.DataFrame, path: Path, struct: str | None = None) -> Path:
    """MATLAB v7.3 as MATLAB writes it: a 512-byte header, then HDF5 with arrays transposed.

    An N x 1 column vector is the HDF5 dataset of shape (1, N); a char variable (uint16,
    MATLAB_class 'char') and an N x 3 matrix (stored (3, N)) must be ignored by the reader.
    """
    with h5py.File(path, "w", userblock_size=512) as fh:
        group = fh.create_group(struct) if struct else fh
        if struct:
            group.attrs["MATLAB_class"] = np.bytes_("struct")
        for c in lab.columns:
            ds = group.create_dataset(c, data=lab[c].to_numpy()[None, :])
            ds.attrs["MATLAB_class"] = np.bytes_("double")
        note = fh.create_dataset("note", data=np.frombuffer("lab A".encode("utf-16-le"), dtype=np.uint16)[:, None])
        note.attrs["MATLAB_class"] = np.bytes_("char")
        fh.create_dataset("matrix", data=np.zeros((3, len(lab)))).attrs["MATLAB_class"] = np.bytes_("double")
    header = b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: Mon Jan  1 00:00:00 2024 HDF5 schema 1.00 ."
    with open(path, "r+b") as fh:
        fh.write(header.ljust(116) + b"\x00" * 8 + b"\x00\x02IM")
    return path


WRITERS = {"csv": write_csv_log, "parquet": write_parquet_log, "mat5": write_mat5_log, "mat73": write_mat73_log}
SUFFIX = {"csv": ".csv", "parquet": ".parquet", "mat5": ".mat", "mat73": ".mat"}


@pytest.fixture(scope="session")
def short_log() -> pd.DataFrame:
    return drive_log(duration_s=SHORT_S, haptic=True)
