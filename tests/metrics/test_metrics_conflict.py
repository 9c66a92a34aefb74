"""Conflict metrics on hand-made torque signals whose conflict time and torque are known exactly."""

import numpy as np
import pytest

from pipeline.errors import PipelineError
from pipeline.metrics.conflict import (
    DEFINITIONS,
    ConflictParams,
    WindowTorques,
    conflict_summary,
    get_definition,
    phase_conflict,
    rescaled_feedforward,
    thesis_conflict_mask,
)


def window(driver, hsc, n_prep, ff=None, fb=None):
    """One curve window (1 row): the first n_prep samples are prepositioning, the rest curve."""
    driver = np.atleast_2d(np.asarray(driver, float))
    hsc = np.atleast_2d(np.asarray(hsc, float))
    n = driver.shape[1]
    col = np.arange(n)[None, :]
    ff = hsc if ff is None else np.atleast_2d(np.asarray(ff, float))
    fb = np.zeros_like(hsc) if fb is None else np.atleast_2d(np.asarray(fb, float))
    return WindowTorques(driver, hsc, ff, fb, col < n_prep, col >= n_prep)


def run(name, w, weber=0.1, frac=0.2):
    ind = get_definition(name)(w, ConflictParams(weber, frac))
    return {ph: {k: float(v[0]) for k, v in phase_conflict(ind, w.driver, getattr(w, ph)).items()} for ph in ("prep", "curve")}


# T_hsc is 2 Nm in prepositioning and 4 Nm in the curve phase: the window max is 4 Nm, so the
# Weber threshold is 0.4 Nm in BOTH phases (0.2 Nm if prepositioning used its own max).
HSC = [2, 2, 2, 2, 2, 4, 4, 4, 4, 4]
DRIVER = [-0.3, -0.5, 0.1, -1.0, 0.0, -0.45, -0.35, 1.0, -2.0, 0.5]


def test_thesis_weber_threshold_binding_and_window_max():
    r = run("thesis", window(DRIVER, HSC, 5))
    # prep: -0.3 is opposite but below 0.4 Nm (binding); -0.5 and -1.0 count; 0.1 same sign; 0 no sign
    assert r["prep"]["conflict_time_pct"] == pytest.approx(40.0)
    assert r["prep"]["conflict_torque_nm"] == pytest.approx((2.5 + 3.0) / 2)
    assert r["prep"]["conflict_torque_all_nm"] == pytest.approx((2.3 + 2.5 + 1.9 + 3.0 + 2.0) / 5)
    # curve: -0.45 (> 0.4) and -2.0 count, -0.35 is below the threshold
    assert r["curve"]["conflict_time_pct"] == pytest.approx(40.0)
    assert r["curve"]["conflict_torque_nm"] == pytest.approx((4.45 + 6.0) / 2)


def test_thesis_threshold_not_binding():
    r = run("thesis", window(DRIVER, HSC, 5), weber=0.0)
    # every opposite-sign sample counts: prep -0.3, -0.5, -1.0; curve -0.45, -0.35, -2.0
    assert r["prep"]["conflict_time_pct"] == pytest.approx(60.0)
    assert r["prep"]["conflict_torque_nm"] == pytest.approx((2.3 + 2.5 + 3.0) / 3)
    assert r["curve"]["conflict_time_pct"] == pytest.approx(60.0)
    assert r["curve"]["conflict_torque_nm"] == pytest.approx((4.45 + 4.35 + 6.0) / 3)


def test_sign_change_inside_a_phase():
    hsc = [1.0, 1.0, -1.0, -1.0, -1.0, 1.0]
    driver = [-1.0, 1.0, 1.0, -1.0, 0.5, 1.0]
    r = run("thesis", window(driver, hsc, 6))  # one phase only (prep)
    # conflict at samples 0 (T_hsc > 0 > T_dr), 2 and 4 (T_hsc < 0 < T_dr)
    assert r["prep"]["conflict_time_pct"] == pytest.approx(50.0)
    assert r["prep"]["conflict_torque_nm"] == pytest.approx((2.0 + 2.0 + 1.5) / 3)


def test_no_conflict_gives_zero_torque():
    r = run("thesis", window([1.0, 2.0, 1.0, 2.0], [1.0, 1.0, 1.0, 1.0], 2))
    assert r["prep"]["conflict_time_pct"] == 0.0 and r["prep"]["conflict_torque_nm"] == 0.0
    assert r["curve"]["conflict_torque_all_nm"] == pytest.approx(0.5)


def test_window_matches_one_dimensional_functions():
    # phase_conflict on a window row == conflict_summary on the phase's samples with the window max
    rng = np.random.default_rng(1)
    driver, hsc = rng.normal(size=40), rng.normal(size=40)
    w = window(driver, hsc, 15)
    ind = get_definition("thesis")(w, ConflictParams(0.1))
    got = phase_conflict(ind, w.driver, w.curve)
    mask = thesis_conflict_mask(driver[15:], hsc[15:], 0.1, window_max_hsc=np.abs(hsc).max())
    want = conflict_summary(mask, driver[15:], hsc[15:])
    for k, v in want.items():
        assert got[k][0] == pytest.approx(v)


def test_rows_are_independent_windows():
    # two curves stacked: the second row's window max must not leak into the first
    w = WindowTorques(np.array([[-0.3, -0.3], [-0.3, -0.3]]), np.array([[1.0, 1.0], [10.0, 10.0]]),
                      np.zeros((2, 2)), np.zeros((2, 2)), np.array([[True, False]] * 2), np.array([[False, True]] * 2))
    ind = get_definition("thesis")(w, ConflictParams(0.1))
    assert ind.mask.tolist() == [[True, True], [False, False]]


def test_padded_samples_never_count():
    w = window([[-1.0, -1.0, np.nan]], [[1.0, 1.0, np.nan]], 1)
    w = WindowTorques(w.driver, w.hsc, w.ff, w.fb, w.prep, w.curve & np.array([[True, True, False]]))
    r = phase_conflict(get_definition("thesis")(w, ConflictParams()), w.driver, w.curve)
    assert r["conflict_time_pct"][0] == pytest.approx(100.0)


def test_appendix_e_area_by_hand():
    # ff scaled by max|T_dr| / max|T_ff| = 1 / 2 -> [0, .5, 1, .5]; gap [0, 0, 0, .5] > 0.1 * 1 at sample 3
    w = window([0.0, 0.5, 1.0, 1.0], [9.0, 9.0, 9.0, 9.0], 2, ff=[0.0, 1.0, 2.0, 1.0])
    np.testing.assert_allclose(rescaled_feedforward(w)[0], [0.0, 0.5, 1.0, 0.5])
    r = run("appendix_e_area", w)
    assert r["prep"]["conflict_time_pct"] == 0.0
    assert r["curve"]["conflict_time_pct"] == pytest.approx(50.0)
    assert r["curve"]["conflict_torque_nm"] == pytest.approx(0.5)
    assert r["curve"]["conflict_torque_all_nm"] == pytest.approx(0.25)


def test_appendix_e_threshold_by_hand():
    # prep: driver holds -1 Nm against +1 Nm -> all conflict (level = 1 Nm).
    # curve: thesis conflict at -1.1, -1.3, -2, -0.5; only |T_dr| > 1.2 Nm stays: -1.3 and -2
    driver = [-1.0] * 5 + [-1.1, -1.3, -2.0, -0.5, 1.0]
    w = window(driver, [1.0] * 10, 5)
    r = run("appendix_e_threshold", w)
    assert r["prep"]["conflict_time_pct"] == pytest.approx(100.0)
    assert r["curve"]["conflict_time_pct"] == pytest.approx(40.0)
    assert r["curve"]["conflict_torque_nm"] == pytest.approx((2.3 + 3.0) / 2)
    assert run("thesis", w)["curve"]["conflict_time_pct"] == pytest.approx(80.0)


def test_feedback_definition_by_hand():
    # T_hsc agrees with the driver everywhere; only the feedback part opposes at samples 1 and 2
    driver = [1.0, 1.0, 1.0, 1.0]
    fb = [0.5, -0.5, -2.0, 0.1]  # max |fb| = 2 -> threshold 0.2 Nm, driver 1 Nm exceeds it
    w = window(driver, [3.0] * 4, 2, fb=fb)
    r = run("feedback", w)
    assert run("thesis", w)["prep"]["conflict_time_pct"] == 0.0
    assert r["prep"]["conflict_time_pct"] == pytest.approx(50.0)
    assert r["prep"]["conflict_torque_nm"] == pytest.approx(1.5)
    assert r["curve"]["conflict_time_pct"] == pytest.approx(50.0)
    assert r["curve"]["conflict_torque_nm"] == pytest.approx(3.0)


def test_registry_names_and_unknown_name():
    assert {"thesis", "appendix_e_area", "appendix_e_threshold", "feedback"} <= set(DEFINITIONS)
    with pytest.raises(PipelineError, match="thesis"):
        get_definition("nope")


def test_results_shared_between_definitions_do_not_leak_between_parameters_or_arrays():
    """WindowTorques.memo: the thesis indicator and the torques' window maxima are computed once
    per window layout and parameters; other parameters and other arrays get their own."""
    w = window(DRIVER, HSC, 5)
    strict, loose = ConflictParams(weber_fraction=0.3), ConflictParams(weber_fraction=0.1)
    fresh = lambda p: get_definition("thesis")(window(DRIVER, HSC, 5), p).mask  # noqa: E731
    for p in (strict, loose, strict):
        np.testing.assert_array_equal(get_definition("thesis")(w, p).mask, fresh(p))
        np.testing.assert_array_equal(get_definition("appendix_e_threshold")(w, p).mask,
                                      get_definition("appendix_e_threshold")(window(DRIVER, HSC, 5), p).mask)
    assert fresh(strict).sum() < fresh(loose).sum()
    assert float(w.window_max_abs(w.hsc)[0, 0]) == 4.0
    assert float(w.window_max_abs(w.hsc * 3)[0, 0]) == 12.0  # not a field of w: not remembered
    assert float(w.window_max_abs(w.driver)[0, 0]) == 2.0
