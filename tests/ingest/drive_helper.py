"""Test logs: a car driven along the default road at constant speed (tests only, not the package).

The car's station is exactly ``speed * t`` (so a curve starting at station s is reached at
``t = s / speed``), its lateral offset a smooth sine of station, and x, y come from
``road.to_world``. Loaded by the conftest of each test folder that needs it.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from pipeline.road.geometry import Road, default_road

SPEED_MPS = 22.22
RATE_HZ = 100.0
LATERAL_AMPLITUDE_M = 0.4
LATERAL_WAVELENGTH_M = 700.0
STEERING_RATIO = 16.0
WHEELBASE_M = 2.612


def drive_log(
    road: Road | None = None,
    duration_s: float | None = None,
    t0_s: float = 0.0,
    speed_mps: float = SPEED_MPS,
    rate_hz: float = RATE_HZ,
    jitter_s: float = 0.0,
    haptic: bool = False,
    seed: int = 0,
) -> pd.DataFrame:
    """A canonical log (SI units) of a drive from ``t0_s`` for ``duration_s`` (default: the road).

    ``jitter_s`` displaces every timestamp uniformly by up to +-jitter_s (< half a period,
    so time stays increasing); the car is at ``speed * t`` at each logged time.
    """
    road = road if road is not None else default_road()
    rng = np.random.default_rng(seed)
    if duration_s is None:
        duration_s = road.length_m / speed_mps - t0_s
    n = int(np.floor(duration_s * rate_hz)) + 1
    t = t0_s + np.arange(n) / rate_hz
    if jitter_s:
        assert jitter_s < 0.5 / rate_hz
        t = t + rng.uniform(-jitter_s, jitter_s, n)
    station = speed_mps * t
    phase = 2 * np.pi * station / LATERAL_WAVELENGTH_M
    lateral = LATERAL_AMPLITUDE_M * np.sin(phase)
    dlateral_ds = LATERAL_AMPLITUDE_M * 2 * np.pi / LATERAL_WAVELENGTH_M * np.cos(phase)
    x, y = road.to_world(station, lateral)
    curvature = road.curvature(station)
    psi = road.heading(station) + np.arctan(dlateral_ds)
    steer = STEERING_RATIO * WHEELBASE_M * curvature + 0.05 * np.sin(2 * np.pi * t / 3.0)
    torque_driver = 60.0 * curvature + 0.3 * np.sin(2 * np.pi * t / 4.0)
    out = dict(t=t, station=station, x=x, y=y, psi=psi, lateral=lateral, curvature=curvature,
               steer=steer, torque_driver=torque_driver)
    if haptic:
        torque_ff = 0.5 * 60.0 * curvature
        torque_fb = -0.2 * np.sin(2 * np.pi * t / 5.0)
        out.update(torque_hsc=torque_ff + torque_fb, torque_ff=torque_ff, torque_fb=torque_fb)
    return pd.DataFrame(out)
