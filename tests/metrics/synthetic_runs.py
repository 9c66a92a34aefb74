"""Small canonical runs with known signals, for the metrics and objective tests."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from pipeline.road.geometry import default_road
from pipeline.schema import RunMeta, write_run

V_MPS = 22.22
FS_HZ = 100.0
DIRECTIONS = "LR"  # a two-curve road keeps runs short (44 s)


def known_run(haptic: bool = True, driver_scale: float = 1.0, directions: str = DIRECTIONS,
              oppose_every: int = 2, fb_nm: float = 0.5) -> tuple[pd.DataFrame, object]:
    """Drive the default road at V along a lateral sine with alternating driver torque.

    T_hsc = 2 Nm, T_ff = 1.5 Nm, T_fb = ``fb_nm`` (0.5 Nm) everywhere; T_driver = -s on every
    ``oppose_every``-th sample and +s on the others (s = ``driver_scale``): 1 / oppose_every of
    any phase whose length it divides (500 and 600 samples: 2, 4, 5, 10, 20, ...) is thesis
    conflict (when s > 0.2 Nm), each with |T_hsc - T_dr| = 2 + s.
    """
    road = default_road(directions)
    n = int(road.length_m / V_MPS * FS_HZ)
    t = np.arange(n) / FS_HZ
    station = V_MPS * t
    driver = np.where(np.arange(n) % oppose_every == 0, -driver_scale, driver_scale)
    df = pd.DataFrame({
        "t": t,
        "station": station,
        "lateral": 0.5 * np.sin(2 * np.pi * 0.1 * t),
        "curvature": road.curvature(station),
        "steer": np.radians(10 * np.sin(2 * np.pi * 0.25 * t)),
        "torque_driver": driver,
    })
    if haptic:
        df["torque_hsc"] = 2.0
        df["torque_ff"] = 1.5
        df["torque_fb"] = fb_nm
    return df, road


def write_known_runs(folder: Path, participants: dict[str, str], conditions: list[tuple[str, float]],
                     signals_of=lambda p, hcr, ff: {}, day1: bool = True, training: bool = True) -> list[Path]:
    """One day-2 run per participant x condition (+ a training run and a day-1 run each).

    ``participants`` maps id -> group; ``signals_of(participant, hcr, ff)`` gives the keyword
    arguments of :func:`known_run` (driver_scale, oppose_every, fb_nm) of that run.
    """
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for p, group in participants.items():
        for hcr, ff in conditions:
            df, _ = known_run(True, **signals_of(p, hcr, ff))
            meta = RunMeta(participant=p, day=2, trial=1, condition={"hcr": hcr, "ff": ff}, group=group, synthetic=True)
            paths.append(write_run(df, meta, folder / f"{meta.run_id}.parquet"))
        if training:
            df, _ = known_run(True, 5.0)
            meta = RunMeta(participant=p, day=2, trial=1, condition={"hcr": "R4L4", "ff": 0.92}, training=True, group=group, synthetic=True)
            paths.append(write_run(df, meta, folder / f"{meta.run_id}.parquet"))
        if day1:
            df, _ = known_run(False)
            meta = RunMeta(participant=p, day=1, trial=1, condition={"hcr": None, "ff": None}, group=group, synthetic=True)
            paths.append(write_run(df, meta, folder / f"{meta.run_id}.parquet"))
    return paths
