"""With every analysis option of issue 16 at its default, fixed logs give the tables of before.

The reference tables in tests/fixtures/options_regression/ were written by the code before the
options existed (make_reference.py there). The same tiny synthetic experiment is generated
again here with that code's HCR settings (steady-state steering angle, tangent heading, zero
centreline), so that only the analysis is compared. The one default that changes a column on
purpose is ``metrics.srr_window: whole_run``: ``srr_per_min`` is compared under
``srr_window: window`` (today's reference behaviour).
"""

import importlib.util
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures" / "options_regression"
OLD_HCR = {"steer_model": "steady_state", "reference_heading": "tangent", "centreline": "zero"}


def _reference_module():
    spec = importlib.util.spec_from_file_location("make_reference", FIXTURES / "make_reference.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


REF = _reference_module()


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    return REF.generate_logs(tmp_path_factory.mktemp("logs"), OLD_HCR)


def _round_trip(frame: pd.DataFrame, tmp: Path) -> pd.DataFrame:
    # the reference was written to CSV; compare like with like
    path = tmp / "t.csv"
    frame.to_csv(path, index=False, float_format="%.17g")
    return pd.read_csv(path)


def _assert_same(new: pd.DataFrame, name: str, tmp: Path, skip: tuple[str, ...] = ()) -> None:
    old = pd.read_csv(FIXTURES / name)
    new = _round_trip(new, tmp)
    columns = [c for c in old.columns if c not in skip]
    assert len(new) == len(old), name
    pd.testing.assert_frame_equal(new[columns], old[columns], check_exact=False, rtol=1e-12, atol=1e-12,
                                  check_dtype=False, obj=name)


def test_defaults_reproduce_the_tables_of_before(logs, tmp_path):
    tables = REF.analyse(logs)
    for name in REF.TABLES:
        _assert_same(tables[name], name, tmp_path, skip=("srr_per_min",))
    # the new columns are there, and the srr default does change the reversal rate
    curve = tables["curve_metrics.csv"]
    assert {"lane_exceedances", "lane_exceedance_s", "steering_entropy"} <= set(curve.columns)
    old_srr = pd.read_csv(FIXTURES / "curve_metrics.csv")["srr_per_min"].to_numpy()
    assert not np.allclose(curve["srr_per_min"].to_numpy(), old_srr)


def test_srr_window_reproduces_the_reversal_rates_of_before(logs, tmp_path):
    tables = REF.analyse(logs, {"metrics": {"srr_window": "window"}})
    _assert_same(tables["curve_metrics.csv"], "curve_metrics.csv", tmp_path)
    _assert_same(tables["condition_metrics.csv"], "condition_metrics.csv", tmp_path)
