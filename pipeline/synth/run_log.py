"""One synthetic run: exogenous signals of the road, the driver and the controller -> canonical log.

:func:`simulate_run` is a pure function: (road, driver, loop settings, controller, seed) in, a
DataFrame with the canonical channels of METHOD.md section 2 out.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from pipeline.road.geometry import Road
from pipeline.sim.blocks import Sharing
from pipeline.sim.vehicle import steady_state_steering_wheel_angle
from pipeline.synth.closed_loop import EXOGENOUS, closed_loop, simulate_loop
from pipeline.synth.driver import DriverParams, band_limited_noise, desired_lateral, second_derivative


@dataclass(frozen=True)
class Loop:
    """Everything of a run's closed loop except the driver: the sim section and synth's choices.

    ``k_co_driver``/``k_co_hsc``: shares of driver and controller torque on the wheel. The
    synthetic driver pushes through its arm, so both act physically: 1 and 1 (see
    docs/synthetic_data.md; the sim's ``complement`` sharing exists for the Saleh driver,
    whose output is an angle that already covers the whole curve).
    """

    sim: object  # pipeline.sim.config.Config
    wheel: str = "experiment"
    feedforward: str = "inverse_wheel"
    k_co_driver: float = 1.0
    k_co_hsc: float = 1.0

    @property
    def speed_mps(self) -> float:
        return self.sim.vehicle.V

    @property
    def dt_s(self) -> float:
        return self.sim.dt_s


@dataclass(frozen=True)
class Controller:
    """The FDCA controller of a haptic run: its reference along the road and its gain K_LoHS.

    ``reference`` has columns ``station, lateral, psi, steer`` (world heading; as
    :func:`pipeline.hcr.road_reference` returns).
    """

    reference: pd.DataFrame
    k_lohs: float


def _wrap(angle: np.ndarray) -> np.ndarray:
    return (angle + np.pi) % (2 * np.pi) - np.pi


def simulate_run(road: Road, driver: DriverParams, loop: Loop, *, seed: int = 0,
                 controller: Controller | None = None) -> pd.DataFrame:
    """Canonical log of one run of ``driver`` over the whole ``road`` (from rest on the centreline).

    Day-1 (manual) runs have no ``torque_hsc/ff/fb`` channels. On a haptic run the driver's
    desired path is moved towards the controller's reference by ``driver.adaptation``.
    """
    V, dt_s = loop.speed_mps, loop.dt_s
    steer_p = driver.steering
    n = int(np.floor(road.length_m / V / dt_s)) + 1
    t = np.arange(n) * dt_s
    station = V * t
    rng = np.random.default_rng(seed)
    ref = controller.reference if controller is not None else None

    def desired(s: np.ndarray) -> np.ndarray:
        y = desired_lateral(s, road, driver, V)
        if ref is not None and driver.adaptation > 0:
            y_ref = np.interp(s, ref["station"], ref["lateral"])
            y = (1.0 - driver.adaptation) * y + driver.adaptation * y_ref
        return y

    step = V * dt_s
    # target at the look-ahead time: the desired path extrapolated along its own tangent, so
    # the feedback sees the predicted tracking error e + T_p e' and the path's curvature is left
    # to the feedforward (otherwise it would be counted twice)
    y_now = desired(station)
    w = {name: np.zeros(n) for name in EXOGENOUS}
    w["curvature"] = road.curvature(station)
    w["y_preview"] = y_now + V * steer_p.preview_s * np.gradient(y_now, step)
    s_ff = station + V * steer_p.feedforward_preview_s
    kappa_path = road.curvature(s_ff) + second_derivative(desired(s_ff), step)
    w["delta_ff"] = steady_state_steering_wheel_angle(kappa_path, loop.sim.vehicle)
    w["driver_noise"] = band_limited_noise(n, dt_s, steer_p.noise_rad, steer_p.noise_cutoff_hz, rng)
    if ref is not None:
        w["reference_lateral"] = np.interp(station, ref["station"], ref["lateral"])
        w["reference_psi"] = _wrap(np.interp(station, ref["station"], np.unwrap(ref["psi"])) - road.heading(station))
        w["reference_steer"] = np.interp(station, ref["station"], ref["steer"])

    system = closed_loop(loop.sim, loop.wheel, steer_p, None if controller is None else controller.k_lohs,
                         loop.feedforward, Sharing(loop.k_co_driver, loop.k_co_hsc))
    logged = ("lateral", "psi_L", "steer", "torque_driver") + (("torque_hsc", "torque_ff", "torque_fb") if ref is not None else ())
    sim = simulate_loop(system, np.column_stack([w[k] for k in EXOGENOUS]), dt_s, loop.sim.input_hold, logged)
    lateral = sim["lateral"]
    x, y = road.to_world(station, lateral)
    out = {
        "t": t, "station": station, "x": x, "y": y,
        "psi": road.heading(station) + sim["psi_L"],
        "lateral": lateral, "curvature": w["curvature"], "steer": sim["steer"],
        "torque_driver": sim["torque_driver"],
    }
    if controller is not None:
        out["torque_hsc"] = sim["torque_hsc"]
        out["torque_ff"] = sim["torque_ff"]
        out["torque_fb"] = sim["torque_fb"]
    return pd.DataFrame(out)
