"""The 18-scenario grid: convergence in dt and the qualitative outcomes METHOD.md expects."""

import numpy as np
import pandas as pd
import pytest

from pipeline.cli import main
from pipeline.errors import PipelineError
from pipeline.sim import Config
from pipeline.sim.grid import TABLE_COLUMNS, simulation_grid

NAMES = ["centreline", "curve_cutting", "counter_curve_cutting"]


@pytest.fixture(scope="module")
def table():
    return simulation_grid(Config()).table


def cell(table, driver, hcr, k, col="conflict_time_pct"):
    row = table[(table["driver"] == driver) & (table["hcr"] == hcr) & (table["k_lohs"] == k)]
    assert len(row) == 1
    return float(row[col].iloc[0])


def test_grid_table_shape_and_no_nans(table):
    assert list(table.columns) == TABLE_COLUMNS
    assert len(table) == 18
    assert set(table["driver"]) == set(NAMES) and set(table["hcr"]) == set(NAMES)
    assert sorted(table["k_lohs"].unique()) == [0.5, 0.92]
    assert not table.isna().any().any()
    assert table["conflict_time_pct"].between(0, 100).all()


def test_conflict_converges_when_dt_is_halved(table):
    fine = simulation_grid(Config(dt_s=0.005)).table
    assert np.max(np.abs(fine["conflict_time_pct"] - table["conflict_time_pct"])) < 0.5
    assert np.max(np.abs(fine["conflict_torque_nm"] - table["conflict_torque_nm"])) < 0.005


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("k", [0.5, 0.92])
def test_agreeing_driver_and_hcr_have_no_conflict(table, name, k):
    assert cell(table, name, name, k) < 0.5


def test_conflict_is_asymmetric_curve_cutter_against_counter_curve_cutting_hcr(table):
    # METHOD: a curve-cutting driver with a counter-curve-cutting HCR conflicts much more than
    # the reverse. It holds clearly at K_LoHS = 0.5; at 0.92 both cells are (near) zero.
    forward = cell(table, "curve_cutting", "counter_curve_cutting", 0.5)
    reverse = cell(table, "counter_curve_cutting", "curve_cutting", 0.5)
    assert forward > 10 and forward > 5 * reverse + 1


def test_higher_feedforward_gives_less_conflict_in_most_cells(table):
    pivot = table.pivot_table(index=["driver", "hcr"], columns="k_lohs", values="conflict_time_pct")
    disagree = pivot[[d != h for d, h in pivot.index]]
    assert (disagree[0.92] <= disagree[0.5] + 1e-9).all()
    assert (disagree[0.92] < disagree[0.5]).sum() > len(disagree) / 2


def test_unknown_tuning_in_the_grid_is_an_error():
    with pytest.raises(PipelineError, match="unknown driver tuning 'lazy'"):
        simulation_grid(Config(grid_hcrs=["lazy"]))


def test_cli_writes_the_table(tmp_path, table):
    params = tmp_path / "params.yaml"
    params.write_text("sim: {}\n")
    assert main(["--params", str(params), "simulate", "--out-dir", str(tmp_path), "--no-figures"]) == 0
    written = pd.read_csv(tmp_path / "tables" / "simulation_conflicts.csv")
    assert list(written.columns) == TABLE_COLUMNS
    np.testing.assert_allclose(written["conflict_time_pct"], table["conflict_time_pct"], rtol=1e-5, atol=1e-6)
    params.write_text("sim: {dt_s: -0.01}\n")
    assert main(["--params", str(params), "simulate", "--out-dir", str(tmp_path), "--no-figures"]) == 2
