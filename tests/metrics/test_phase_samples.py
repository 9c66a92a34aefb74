"""The flat phase layout (PhaseSamples) against the per-phase reference functions.

The curve metrics reduce every phase of a run over one flat array; each reduction here is
checked against the documented function applied to the phase's own slice, on phases that
overlap, touch the run's ends and are empty.
"""

import numpy as np
import pytest

from pipeline.metrics.conflict import DEFINITIONS, ConflictParams, get_definition, phase_conflict
from pipeline.metrics.phase_metrics import conflict_tables
from pipeline.metrics.layout import curve_windows, flat_window_torques, phase_samples, window_torques
from pipeline.metrics.driving import lane_exceedances, sd_lateral_position

N = 400
# curve 2's prepositioning overlaps curve 1's curve phase; curve 3 starts at sample 0 with
# an empty prepositioning; curve 4 is past the run's end (both phases empty)
SEGMENTS = {
    "i_prep_start": np.array([20, 90, 0, N]),
    "i_curve_start": np.array([60, 130, 0, N]),
    "i_curve_end": np.array([120, 200, 35, N]),
}


@pytest.fixture
def layout():
    windows = curve_windows(SEGMENTS, N)
    return windows, phase_samples(SEGMENTS)


def _slices():
    out = []
    for i0, i1, i2 in zip(*SEGMENTS.values()):
        out += [slice(i0, i1), slice(i1, i2)]
    return out


def test_rows_are_the_phases_in_table_order(layout):
    _, phases = layout
    values = np.arange(N, dtype=float)
    flat = phases.take(values)
    assert phases.length.tolist() == [sl.stop - sl.start for sl in _slices()]
    pos = 0
    for sl, n in zip(_slices(), phases.length):
        assert flat[pos:pos + n].tolist() == values[sl].tolist()
        pos += n
    assert pos == flat.size


def test_reductions_equal_numpy_on_each_slice(layout):
    _, phases = layout
    rng = np.random.default_rng(0)
    x = rng.normal(size=N)
    flat = phases.take(x)
    for got, func, empty in ((phases.sum(flat), np.sum, 0.0), (phases.reduce(np.maximum, flat), np.max, np.nan),
                             (phases.reduce(np.minimum, flat), np.min, np.nan)):
        want = [func(x[sl]) if sl.stop > sl.start else empty for sl in _slices()]
        np.testing.assert_allclose(got, want, rtol=1e-14, atol=0)


def test_lane_exceedances_and_sd_of_segments_equal_those_of_each_slice(layout):
    """``starts`` (segments laid end to end) gives what the function gives on each phase alone."""
    _, phases = layout
    rng = np.random.default_rng(1)
    lateral = np.cumsum(rng.normal(scale=0.2, size=N))
    lateral[100] = np.nan  # a NaN sample neither exceeds nor counts in the SD
    flat = phases.take(lateral)
    n, d = lane_exceedances(flat, 10.0, 3.6, 1.8, starts=phases.first)
    count, duration = phases.per_row(n, 0.0), phases.per_row(d, 0.0)
    sd = phases.per_row(sd_lateral_position(flat, starts=phases.first))
    for k, sl in enumerate(_slices()):
        if sl.stop == sl.start:
            assert count[k] == 0 and duration[k] == 0
            continue
        want_n, want_d = lane_exceedances(lateral[sl], 10.0, 3.6, 1.8)
        assert (count[k], duration[k]) == (want_n, pytest.approx(want_d))
        if sl.stop - sl.start > 1:
            assert sd[k] == pytest.approx(float(sd_lateral_position(lateral[sl])), rel=1e-13)
    assert count.sum() > 0  # the walk crosses the lane edges: the comparison is not of zeros


def test_lane_exceedances_of_rows_are_those_of_each_row():
    """The 2-D form (one row a window, NaN padding) equals the function on each row alone,
    hand-counted on the first row."""
    rows = np.array([[0.95, 0.0, -1.0, -1.2, np.nan], [1.0, 1.0, 0.0, 0.95, 0.0], [0.0] * 5])
    count, duration = lane_exceedances(rows, 10.0)
    assert count.tolist() == [2, 2, 0] and duration.tolist() == pytest.approx([0.3, 0.3, 0.0])
    for row, c in zip(rows, count):
        assert lane_exceedances(row, 10.0)[0] == c
    assert lane_exceedances(rows.T, 10.0, axis=0)[0].tolist() == [2, 2, 0]
    assert lane_exceedances(np.zeros((3, 0)), 10.0)[0].tolist() == [0, 0, 0]


@pytest.mark.parametrize("max_window", ["curve_window", "run"])
@pytest.mark.parametrize("torque", ["mean_in_conflict", "time_weighted"])
@pytest.mark.parametrize("flat", [False, True], ids=["windows", "flat"])
def test_conflict_tables_equal_phase_conflict_per_window(layout, max_window, torque, flat):
    """Both layouts of the torques (2-D windows, windows end to end) give each definition's
    phase_conflict of the 2-D windows."""
    windows, phases = layout
    rng = np.random.default_rng(2)
    channels = {"t": np.arange(N) / 100.0, **{c: rng.normal(size=N) for c in ("torque_driver", "torque_hsc", "torque_ff", "torque_fb")}}
    torques = window_torques(channels, windows)
    params = ConflictParams(max_window=max_window, torque=torque)
    got = conflict_tables(flat_window_torques(channels, phases) if flat else torques, phases, params)
    assert set(got) == set(DEFINITIONS)
    for name, columns in got.items():
        indicator = get_definition(name)(torques, params)
        prep = phase_conflict(indicator, torques.driver, torques.prep, torque)
        curve = phase_conflict(indicator, torques.driver, torques.curve, torque)
        for column, values in columns.items():
            want = np.stack([prep[column], curve[column]], axis=1).reshape(-1)
            np.testing.assert_allclose(values, want, rtol=1e-12, atol=1e-12, err_msg=f"{name} {column}")
        assert np.nanmax(columns["conflict_time_pct"]) > 0


@pytest.mark.parametrize("max_window", ["curve_window", "run"])
def test_flat_indicators_are_the_window_indicators_on_the_windows_samples(layout, max_window):
    windows, phases = layout
    rng = np.random.default_rng(5)
    channels = {c: rng.normal(size=N) for c in ("torque_driver", "torque_hsc", "torque_ff", "torque_fb")}
    channels["torque_ff"][90:130] = 0.0  # a window part without feedforward
    torques, flat = window_torques(channels, windows), flat_window_torques(channels, phases)
    assert flat.driver.shape == (phases.length.sum(),)
    params = ConflictParams(max_window=max_window)
    for name, definition in DEFINITIONS.items():
        want, got = definition(torques, params), definition(flat, params)
        np.testing.assert_array_equal(got.mask, want.mask[torques.valid], err_msg=name)
        np.testing.assert_array_equal(got.opponent, want.opponent[torques.valid], err_msg=name)
        assert got.mask.any() and not got.mask.all(), name


def test_manual_run_has_nan_conflicts_in_every_row(layout):
    windows, phases = layout
    channels = {"t": np.arange(N) / 100.0, "torque_driver": np.ones(N)}
    got = conflict_tables(window_torques(channels, windows), phases, ConflictParams())
    for columns in got.values():
        for values in columns.values():
            assert values.shape == (8,) and np.isnan(values).all()


def _wavy_run(n, seed=0):
    rng = np.random.default_rng(seed)
    t = np.cumsum(rng.uniform(0.009, 0.011, n))  # jittered: numpy.gradient's non-uniform path
    station = 22.0 * t + 0.01 * rng.normal(size=n).cumsum()
    lateral = 0.4 * np.sin(0.7 * t) + 0.01 * rng.normal(size=n)
    curvature = 0.004 * np.sin(0.1 * t)
    return t, station, lateral, curvature


@pytest.mark.parametrize("segments", [
    SEGMENTS,
    # two curves one sample apart (their reaches overlap), the last phase ends at the run's end
    {"i_prep_start": np.array([5, 101]), "i_curve_start": np.array([50, 150]), "i_curve_end": np.array([100, N])},
    # blocks separated by exactly one sample outside both reaches; a one-sample phase at sample 1
    {"i_prep_start": np.array([1, 2, 200]), "i_curve_start": np.array([1, 150, 240]), "i_curve_end": np.array([2, 195, 398])},
])
def test_phase_kinematics_equal_the_whole_run_kinematics_bit_for_bit(segments):
    from pipeline.metrics.layout import phase_kinematics
    from pipeline.metrics.driving import frenet_kinematics

    run = _wavy_run(N)
    phases = phase_samples(segments)
    got = phase_kinematics(*run, phases)
    whole = frenet_kinematics(*run)
    for name in ("heading_error_rad", "heading_error_rate_radps", "speed_mps", "yaw_rate_radps", "lateral_acc_mps2",
                 "lateral_rate_mps", "along_rate_mps"):
        np.testing.assert_array_equal(getattr(got, name), phases.take(getattr(whole, name)), err_msg=name)


def test_phase_kinematics_of_a_short_run_fall_back_to_the_whole_run():
    from pipeline.metrics.layout import phase_kinematics
    from pipeline.metrics.driving import frenet_kinematics

    run = _wavy_run(2)
    phases = phase_samples({"i_prep_start": np.array([0]), "i_curve_start": np.array([1]), "i_curve_end": np.array([2])})
    np.testing.assert_array_equal(phase_kinematics(*run, phases).speed_mps, frenet_kinematics(*run).speed_mps)


def test_the_flat_layout_is_the_windows_valid_samples_row_by_row(layout):
    """conflict_tables relies on it: a 2-D layout's valid samples, row-major, are the flat layout."""
    windows, phases = layout
    values = np.random.default_rng(4).normal(size=N)
    np.testing.assert_array_equal(windows.take(values)[windows.prep | windows.curve], phases.take(values))
    np.testing.assert_array_equal(windows.prep[windows.prep | windows.curve],
                                  np.repeat(np.arange(phases.length.size) % 2 == 0, phases.length))


def test_a_curve_phase_before_its_prepositioning_is_an_error():
    from pipeline.errors import PipelineError

    bad = {"i_prep_start": np.array([50]), "i_curve_start": np.array([40]), "i_curve_end": np.array([90])}
    for make in (lambda: curve_windows(bad, N), lambda: phase_samples(bad)):
        with pytest.raises(PipelineError, match=r"curve 1 a phase that ends before it starts .*curve phase from 40 to 90") as err:
            make()
        assert "hsc segment" in err.value.hint


def test_phase_kinematics_gathers_only_the_fields_asked_for():
    from pipeline.metrics.layout import phase_kinematics

    run = _wavy_run(N)
    phases = phase_samples(SEGMENTS)
    every = phase_kinematics(*run, phases)
    some = phase_kinematics(*run, phases, fields=("lateral_rate_mps", "lateral_acc_mps2"))
    np.testing.assert_array_equal(some.lateral_rate_mps, every.lateral_rate_mps)
    np.testing.assert_array_equal(some.lateral_acc_mps2, every.lateral_acc_mps2)
    assert some.speed_mps is None and some.heading_error_rad is None
    short = phase_samples({"i_prep_start": np.array([0]), "i_curve_start": np.array([1]), "i_curve_end": np.array([2])})
    assert phase_kinematics(*_wavy_run(2), short, fields=("speed_mps",)).yaw_rate_radps is None
    with pytest.raises(ValueError, match="speed_mp"):
        phase_kinematics(*run, phases, fields=("speed_mp",))


def test_rows_without_a_controller_are_nan_and_the_others_their_own(layout):
    """haptic_rows (runs with and without a controller laid end to end): the rows kept are the
    conflict of those windows alone, the others NaN; the 2-D layout cannot drop rows."""
    windows, phases = layout
    rng = np.random.default_rng(4)
    channels = {c: rng.normal(size=N) for c in ("torque_driver", "torque_hsc", "torque_ff", "torque_fb")}
    flat = flat_window_torques(channels, phases)
    params = ConflictParams()
    haptic = np.array([True, True, False, False, True, True, False, False])  # curves 1 and 3 of 4
    got = conflict_tables(flat, phases, params, haptic_rows=haptic)
    kept, kept_phases = flat.of_rows(haptic)
    alone = conflict_tables(kept, kept_phases, params)
    all_rows = conflict_tables(flat, phases, params)
    for name in DEFINITIONS:
        for column in got[name]:
            assert np.isnan(got[name][column][~haptic]).all()
            np.testing.assert_array_equal(got[name][column][haptic], alone[name][column])
            # a window's conflict is its own: keeping others or not does not change it
            np.testing.assert_array_equal(got[name][column][haptic], all_rows[name][column][haptic])
    with pytest.raises(ValueError, match="flat layout"):
        conflict_tables(window_torques(channels, windows), phases, params, haptic_rows=haptic)
