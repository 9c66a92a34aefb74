"""The preview driver: class parameter sets, prepositioning onset, conflict, fast propagation."""

from dataclasses import replace

import numpy as np
import pytest

from pipeline.classify.rules import classify_run
from pipeline.config import parse_params
from pipeline.hcr.profiles import Profile, road_reference
from pipeline.metrics.conflict import thesis_conflict_mask
from pipeline.road.geometry import default_road
from pipeline.segment.curves import segment_run
from pipeline.synth.driver import CLASS_SHAPES, class_driver, class_shape, knot_profile
from pipeline.synth.generate import allocate, draw_population, latin_square_order, run_driver_params
from pipeline.synth.run_log import Controller, Loop, simulate_run

PARAMS = parse_params({})
ROAD = default_road("LRRL")
LOOP = Loop(PARAMS.sim)
V = PARAMS.road.speed_mps


def conflict_time_pct(df, road):
    """Thesis conflict time over every curve's prepositioning + curve window (independent loop)."""
    pct = []
    for c in road.curves.itertuples():
        t0 = c.station_start / V
        win = (df["t"] >= t0 - 5) & (df["t"] < t0 + 6)
        mask = thesis_conflict_mask(df["torque_driver"][win].to_numpy(), df["torque_hsc"][win].to_numpy(), 0.1)
        pct.append(100 * mask.mean())
    return float(np.mean(pct))


@pytest.mark.parametrize("cls", list(CLASS_SHAPES.index))
def test_each_class_parameter_set_is_classified_as_its_class(cls):
    got = []
    for seed in (1, 2):
        df = simulate_run(ROAD, class_driver(cls, cls), LOOP, seed=seed)
        seg = segment_run(df, PARAMS.segment, ROAD)
        got += classify_run(df, seg, PARAMS.classify)["class"].tolist()
    assert np.mean(np.array(got) == cls) >= 0.9, got


def test_knot_profile_passes_its_knots_and_stays_between_them():
    kt, ku = class_shape(2).knots()
    assert np.allclose(knot_profile(kt, kt, ku), ku)
    t = np.linspace(kt[0], kt[-1], 2001)
    u = knot_profile(t, kt, ku)
    assert u.max() <= ku.max() + 1e-12 and u.min() >= ku.min() - 1e-12


def test_prepositioning_starts_3_to_7_s_before_curve_start():
    cfg = PARAMS.synth
    rng = np.random.default_rng(5)
    drivers, _ = draw_population(cfg, cfg.scales["small"], rng)
    onsets = []
    for d in drivers[:6]:
        run_d = run_driver_params(d, ROAD.curves, rng, cfg)
        run_d = replace(run_d, steering=replace(run_d.steering, noise_rad=0.0))  # the model's own timing
        df = simulate_run(ROAD, run_d, LOOP, seed=0)
        for c in ROAD.curves.itertuples():
            t0 = c.station_start / V
            before = df[(df["t"] <= t0) & (df["t"] >= t0 - 9)]
            lat = before["lateral"].to_numpy()
            # onset: last time before curve start at which the deviation was below 5 % of the
            # deviation at curve start (a class-4 curve has no prepositioning to time)
            if abs(lat[-1]) < 0.15:
                continue
            quiet = np.flatnonzero(np.abs(lat) <= 0.05 * abs(lat[-1]))
            onsets.append(t0 - before["t"].to_numpy()[quiet[-1]])
    assert len(onsets) >= 12
    assert 3.0 <= min(onsets) and max(onsets) <= 7.0, onsets


def _reference_of(driver, road):
    grid = np.arange(-5 * V, 6 * V + 0.25, 0.5)
    prof = {d: Profile(grid, np.sign(1 if d == "left" else -1) * knot_profile(grid / V, *driver.shape_for(0, d).knots()))
            for d in ("left", "right")}
    hcfg = PARAMS.hcr.model_copy(update={"taper_m": 60.0})
    return road_reference(prof["left"], prof["right"], road, hcfg, PARAMS.sim.vehicle, V)


def test_driver_whose_path_is_the_reference_has_near_zero_conflict():
    driver = class_driver(3, 5)
    ref = _reference_of(driver, ROAD)
    df = simulate_run(ROAD, driver, LOOP, seed=3, controller=Controller(ref, 0.92))
    assert conflict_time_pct(df, ROAD) < 3.0


def test_non_adapting_driver_conflicts_more_than_an_adapting_one():
    driver = class_driver(2, 2)
    far_ref = _reference_of(class_driver(6, 6), ROAD)
    stubborn = simulate_run(ROAD, driver.with_adaptation(0.0), LOOP, seed=4, controller=Controller(far_ref, 0.5))
    adapter = simulate_run(ROAD, driver.with_adaptation(1.0), LOOP, seed=4, controller=Controller(far_ref, 0.5))
    c0, c1 = conflict_time_pct(stubborn, ROAD), conflict_time_pct(adapter, ROAD)
    assert c0 > 20.0 and c0 > 4 * c1, (c0, c1)
    # the adapting driver ends up on the reference, the stubborn one near its own path
    lat_ref = np.interp(adapter["station"], far_ref["station"], far_ref["lateral"])
    assert np.abs(adapter["lateral"] - lat_ref).max() < np.abs(stubborn["lateral"] - lat_ref).max() / 2


def test_controller_off_and_driver_alone_agree():
    """Sharing with a zero controller share and no reference = the manual run, sample for sample."""
    driver = class_driver(3, 5)
    manual = simulate_run(ROAD, driver, LOOP, seed=7)
    zero_ref = _reference_of(class_driver(4, 4), ROAD).assign(lateral=0.0, psi=lambda d: d["psi"] * 0, steer=0.0)
    loop_off = replace(LOOP, k_co_hsc=0.0)
    haptic_off = simulate_run(ROAD, driver, loop_off, seed=7, controller=Controller(zero_ref, 0.0))
    # with k_co_hsc = 0 the controller cannot act: the car must drive the manual path
    assert np.allclose(manual["lateral"], haptic_off["lateral"], atol=1e-9)


def test_allocation_follows_the_mix():
    labels = allocate({"a": 0.5, "b": 0.3, "c": 0.2}, 85)
    counts = {k: labels.count(k) for k in "abc"}
    assert sum(counts.values()) == 85
    for k, share in {"a": 0.5, "b": 0.3, "c": 0.2}.items():
        assert abs(counts[k] - share * 85) < 1


def test_latin_square_orders_are_balanced():
    hcrs = ["R4L4", "R3L5", "R2L1", "Personalised"]
    orders = [latin_square_order(hcrs, [0.5, 0.92], i) for i in range(4)]
    for order in orders:
        assert sorted(order) == sorted((h, g) for h in hcrs for g in [0.5, 0.92])
    # every HCR in every position once over 4 drivers, and each HCR follows each other once
    hcr_rows = [[h for h, _ in order][::2] for order in orders]
    for pos in range(4):
        assert sorted(r[pos] for r in hcr_rows) == sorted(hcrs)
    pairs = [(r[i], r[i + 1]) for r in hcr_rows for i in range(3)]
    assert len(set(pairs)) == len(pairs) == 12
