"""Scenario runner: one closed-loop simulation on a road -> a canonical log (METHOD.md s. 2, 10).

The car advances along the road at the constant speed V (station = station_0 + V t, the small-
angle assumption of the linear bicycle model), so the road curvature and the HCR point the
controller selects by station are known functions of time *before* the run: they are
exogenous inputs, and the whole loop (driver, wheel, car, controller, sharing) is one LTI
system (:mod:`pipeline.sim.lti`), discretised exactly and solved without a per-sample loop.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
import pandas as pd

from pipeline.errors import PipelineError
from pipeline.metrics.conflict import conflict_summary, thesis_conflict_mask
from pipeline.road.geometry import Road
from pipeline.sim.blocks import (
    Sharing,
    controller_blocks,
    driver_torque_block,
    saleh_driver_blocks,
    sharing_block,
    sharing_gains,
    wheel_block,
)
from pipeline.sim.config import Config, ControllerConfig, DriverConfig, DriverTuningConfig, VehicleConfig, WheelConfig
from pipeline.sim.lti import ClosedLoop, LinearBlock, assemble, run_discrete, static_block
from pipeline.sim.vehicle import dynamic_steering_wheel_angle, steady_state_steering_wheel_angle, vehicle_block

CANONICAL_COLUMNS = ("t", "station", "x", "y", "psi", "lateral", "curvature", "steer",
                     "torque_driver", "torque_hsc", "torque_ff", "torque_fb")
#: Exogenous signals every loop receives (a driver model may add its own).
COMMON_EXOGENOUS = ("curvature", "reference_lateral", "reference_psi", "reference_steer")


class DriverModel(Protocol):
    """What the runner needs from a driver model (see docs/simulation.md, "Plugging in a driver").

    ``blocks`` returns linear blocks that together output ``torque_driver`` [Nm] and may read
    any loop signal (vehicle states, ``lateral``, ``steer``, ``steer_rate``, the reference
    signals, ``curvature``) and the driver's own exogenous signals, whose names it lists in
    ``exogenous_names`` and whose samples ``exogenous`` returns on the run's time grid.
    """

    def blocks(self, vehicle: VehicleConfig, wheel: WheelConfig, derivative_filter_rad_s: float) -> list[LinearBlock]: ...

    @property
    def exogenous_names(self) -> tuple[str, ...]: ...

    def exogenous(self, t_s: np.ndarray, station_m: np.ndarray, road: Road) -> dict[str, np.ndarray]: ...


@dataclass(frozen=True)
class SalehDriver:
    """The Saleh et al. (2011) driver with one tuning; ``noise_rad`` (optional, on the time grid)
    is added to its steering command u."""

    tuning: DriverTuningConfig
    driver: DriverConfig = field(default_factory=DriverConfig)
    noise_rad: np.ndarray | None = None

    exogenous_names: tuple[str, ...] = ("driver_noise",)

    def blocks(self, vehicle: VehicleConfig, wheel: WheelConfig, derivative_filter_rad_s: float) -> list[LinearBlock]:
        return [*saleh_driver_blocks(self.tuning, self.driver, vehicle), driver_torque_block(wheel, derivative_filter_rad_s)]

    def exogenous(self, t_s: np.ndarray, station_m: np.ndarray, road: Road) -> dict[str, np.ndarray]:
        if self.noise_rad is None:
            return {"driver_noise": np.zeros_like(t_s)}
        noise = np.asarray(self.noise_rad, dtype=float)
        if noise.shape != t_s.shape:
            raise PipelineError(f"driver noise has {noise.shape[0] if noise.ndim else 0} samples, the run has {t_s.size}",
                                hint="give one noise sample per time step (duration_s / dt_s + 1)")
        return {"driver_noise": noise}


def saleh_driver(cfg: Config, tuning: str, noise_rad: np.ndarray | None = None) -> SalehDriver:
    """The named tuning of ``cfg.driver.tunings`` (error naming the known tunings otherwise)."""
    tunings = cfg.driver.tunings
    if tuning not in tunings:
        raise PipelineError(f"unknown driver tuning {tuning!r}", column="sim.driver.tunings",
                            hint=f"known tunings: {', '.join(tunings)}")
    return SalehDriver(tunings[tuning], cfg.driver, noise_rad)


def wheel_from_config(cfg: Config) -> WheelConfig:
    if cfg.wheel not in cfg.wheel_sets:
        raise PipelineError(f"unknown wheel parameter set {cfg.wheel!r}", column="sim.wheel",
                            hint=f"known sets: {', '.join(cfg.wheel_sets)}")
    return cfg.wheel_sets[cfg.wheel]


def single_curve_road(cfg: Config) -> Road:
    """The scenario road: pre_straight_s of straight, one curve, post_straight_s of straight."""
    V = cfg.vehicle.V
    start = cfg.pre_straight_s * V
    end = start + 2 * cfg.curve_clothoid_m + cfg.curve_arc_m
    curves = pd.DataFrame([dict(curve=1, direction=cfg.curve_direction, station_start=start, station_end=end,
                                radius_m=cfg.curve_radius_m, clothoid_m=cfg.curve_clothoid_m)])
    return Road(curves, length_m=end + cfg.post_straight_s * V)


def scenario_duration_s(cfg: Config) -> float:
    return cfg.pre_straight_s + (2 * cfg.curve_clothoid_m + cfg.curve_arc_m) / cfg.vehicle.V + cfg.post_straight_s


# -- reference (HCR) -----------------------------------------------------------------------------
def reference_signals(reference: pd.DataFrame, road: Road, vehicle: VehicleConfig, station_m: np.ndarray,
                      steer_model: str = "steady_state", steer_lowpass_hz: float | None = 2.0) -> dict[str, np.ndarray]:
    """The HCR point selected by station: reference lateral, relative heading, wheel angle.

    ``reference`` has columns ``station, lateral`` and optionally ``psi`` (world heading
    [rad]) and ``steer`` [rad]. Missing ones are derived from the lateral profile (small
    angles): heading relative to the road = d lateral / d station; path curvature =
    road curvature + d^2 lateral / d station^2, turned into a wheel angle by
    :func:`steady_state_steering_wheel_angle` (``steer_model="steady_state"``) or
    :func:`dynamic_steering_wheel_angle` with ``steer_lowpass_hz`` (``"dynamic"``). Outside
    its station range the reference holds its first / last value.
    """
    if steer_model not in ("steady_state", "dynamic"):
        raise PipelineError(f"unknown steer model {steer_model!r}", column="sim.derived_steer_model",
                            hint="use steady_state or dynamic")
    for col in ("station", "lateral"):
        if col not in reference.columns:
            raise PipelineError(f"reference trajectory has no column '{col}'", column=col,
                                hint="a reference has columns station, lateral (optionally psi, steer)")
    s = reference["station"].to_numpy(dtype=float)
    if s.size < 3:
        raise PipelineError(f"reference trajectory has {s.size} rows; at least 3 are needed", column="station")
    bad = np.flatnonzero(np.diff(s) <= 0)
    if bad.size:
        raise PipelineError("reference stations must be strictly increasing", row=int(bad[0]) + 2, column="station")
    columns = [c for c in ("station", "lateral", "psi", "steer") if c in reference.columns]
    for col in columns:
        vals = reference[col].to_numpy(dtype=float)
        if not np.all(np.isfinite(vals)):
            raise PipelineError("reference trajectory has a missing or infinite value", column=col,
                                row=int(np.flatnonzero(~np.isfinite(vals))[0]) + 1)
    lat = reference["lateral"].to_numpy(dtype=float)
    if "psi" in reference.columns:
        psi_rel = reference["psi"].to_numpy(dtype=float) - road.heading(s)
    else:
        psi_rel = np.gradient(lat, s)
    if "steer" in reference.columns:
        steer = reference["steer"].to_numpy(dtype=float)
    else:
        path_curvature = road.curvature(s) + np.gradient(np.gradient(lat, s), s)
        if steer_model == "dynamic":
            steer = dynamic_steering_wheel_angle(path_curvature, s, vehicle, steer_lowpass_hz)
        else:
            steer = steady_state_steering_wheel_angle(path_curvature, vehicle)
    return {
        "reference_lateral": np.interp(station_m, s, lat),
        "reference_psi": np.interp(station_m, s, psi_rel),
        "reference_steer": np.interp(station_m, s, steer),
    }


# -- the loop ------------------------------------------------------------------------------------
def build_loop(vehicle: VehicleConfig, wheel: WheelConfig, derivative_filter_rad_s: float,
               driver: DriverModel | None, controller: ControllerConfig | None) -> tuple[ClosedLoop, Sharing]:
    """Assemble the closed loop of METHOD.md section 10 as one LTI system.

    driver -> torque_driver; controller -> torque_hsc; wheel driven by
    ``K_co_dr torque_driver + K_co_fdc torque_hsc``; wheel angle -> car -> driver/controller.
    Without a controller the driver drives alone (K_co_dr = 1); without a driver its torque is 0.
    """
    blocks = [vehicle_block(vehicle), wheel_block(wheel)]
    exogenous = list(COMMON_EXOGENOUS)
    if driver is None:
        blocks.append(static_block("no_driver", {"torque_driver": {}}, inputs=()))
    else:
        blocks += driver.blocks(vehicle, wheel, derivative_filter_rad_s)
        exogenous += [e for e in driver.exogenous_names if e not in exogenous]
    if controller is None:
        blocks.append(static_block("no_controller", {"torque_hsc": {}, "torque_ff": {}, "torque_fb": {}}, inputs=()))
        share = Sharing(k_co_dr=1.0, k_co_fdc=0.0)
    else:
        blocks += controller_blocks(controller, wheel, controller.K_LoHS)
        share = sharing_gains(controller, controller.K_LoHS)
    blocks.append(sharing_block(share))
    return assemble(blocks, tuple(exogenous)), share


def simulate(
    road: Road,
    driver: DriverModel | None,
    reference: pd.DataFrame | None,
    controller: ControllerConfig | None,
    wheel: WheelConfig,
    dt_s: float,
    duration_s: float,
    *,
    vehicle: VehicleConfig | None = None,
    derivative_filter_rad_s: float = 20.0,
    input_hold: str = "zoh",
    station_start_m: float = 0.0,
    divergence_lateral_m: float = 20.0,
    extra_channels: tuple[str, ...] = (),
    reference_steer_model: str = "steady_state",
    reference_steer_lowpass_hz: float | None = 2.0,
) -> pd.DataFrame:
    """Simulate driver + FDCA controller + wheel + car on ``road`` from a zero initial state.

    Parameters
    ----------
    road : the road (e.g. :func:`single_curve_road` or ``pipeline.road.default_road()``).
    driver : a :class:`DriverModel` (e.g. :func:`saleh_driver`), or None (driver off: no torque).
    reference : the HCR, columns ``station, lateral`` (optionally ``psi``, ``steer``); may be
        None only without a controller.
    controller : FDCA parameters (its ``K_LoHS`` is used), or None (the driver drives alone).
    wheel : steering-wheel parameters.
    dt_s, duration_s : time step and length of the run [s]; samples t = 0, dt, ..., duration.
    vehicle : car parameters (default: METHOD.md values).
    derivative_filter_rad_s : corner of s/(s/w + 1) in the driver's angle -> torque dynamics.
    input_hold : ``zoh`` or ``foh`` for the exogenous inputs within a step.
    station_start_m : station at t = 0.
    divergence_lateral_m : |lateral| beyond which the run is an error (unstable loop).
    extra_channels : further loop signals to append as columns (e.g. ``torque_wheel``,
        ``steer_desired``, ``beta``, ``r``, ``psi_L``, ``y_L``, ``torque_loha``).
    reference_steer_model, reference_steer_lowpass_hz : wheel angle of a reference without a
        ``steer`` column (see :func:`reference_signals`): ``steady_state`` or ``dynamic``.

    Returns
    -------
    DataFrame with the canonical channels ``t, station, x, y, psi, lateral, curvature, steer,
    torque_driver, torque_hsc, torque_ff, torque_fb`` (torques before the sharing scaling:
    what the driver and the controller produce) and ``extra_channels``; ``attrs`` holds the
    sharing gains ``k_co_dr``, ``k_co_fdc``.
    """
    vehicle = vehicle or VehicleConfig()
    for name, value in (("dt_s", dt_s), ("duration_s", duration_s)):
        if not np.isfinite(value) or value <= 0:
            raise PipelineError(f"{name} = {value} must be a positive number of seconds", column=f"sim.{name}")
    if controller is not None and reference is None:
        raise PipelineError("a controller needs a reference trajectory (HCR)", hint="pass reference=DataFrame(station, lateral)")
    n = int(round(duration_s / dt_s)) + 1
    if n < 2:
        raise PipelineError(f"duration_s = {duration_s} is shorter than one time step dt_s = {dt_s}")
    t = np.arange(n) * dt_s
    station = station_start_m + vehicle.V * t
    curvature = road.curvature(station)

    loop, share = build_loop(vehicle, wheel, derivative_filter_rad_s, driver, controller)
    exo = {"curvature": curvature}
    if reference is not None:
        exo.update(reference_signals(reference, road, vehicle, station, reference_steer_model, reference_steer_lowpass_hz))
    else:
        exo.update({k: np.zeros(n) for k in COMMON_EXOGENOUS[1:]})
    if driver is not None:
        exo.update(driver.exogenous(t, station, road))
    missing = [e for e in loop.exogenous if e not in exo]
    if missing:
        raise PipelineError(f"no samples for exogenous signal(s) {missing}", hint="the driver model's exogenous() must return them")
    w = np.column_stack([np.asarray(exo[e], dtype=float) for e in loop.exogenous])
    _, y = run_discrete(loop, w, dt_s, input_hold)
    sig = {name: y[:, i] for i, name in enumerate(loop.outputs)}

    lateral = sig["lateral"]
    if not np.all(np.isfinite(y)) or np.max(np.abs(lateral)) > divergence_lateral_m:
        eig = loop.eigenvalues()
        unstable = eig[eig.real > 1e-9]
        k = int(np.argmax(~np.isfinite(lateral) | (np.abs(lateral) > divergence_lateral_m)))
        raise PipelineError(
            f"the simulation diverged: |lateral| exceeds {divergence_lateral_m} m at t = {t[k]:.2f} s"
            + (f"; unstable closed-loop poles {np.round(unstable, 3).tolist()}" if unstable.size else ""),
            hint="check the vehicle (e.g. c_r), driver and controller parameters",
        )
    psi = road.heading(station) + sig["psi_L"]
    x, ypos = road.to_world(station, lateral)
    df = pd.DataFrame({
        "t": t, "station": station, "x": x, "y": ypos, "psi": psi, "lateral": lateral, "curvature": curvature,
        "steer": sig["steer"], "torque_driver": sig["torque_driver"], "torque_hsc": sig["torque_hsc"],
        "torque_ff": sig["torque_ff"], "torque_fb": sig["torque_fb"],
    })
    for name in extra_channels:
        if name not in sig:
            raise PipelineError(f"unknown loop signal {name!r}", hint=f"signals: {list(sig)}")
        df[name] = sig[name]
    df.attrs.update(k_co_dr=share.k_co_dr, k_co_fdc=share.k_co_fdc)
    return df


def simulate_from_config(cfg: Config, road: Road, driver: str | DriverModel | None, reference: pd.DataFrame | None,
                         k_lohs: float | None, duration_s: float, **kwargs) -> pd.DataFrame:
    """:func:`simulate` with every model option from the ``sim`` section.

    ``driver`` is a tuning name, a driver model or None; ``k_lohs`` None = no controller.
    """
    drv = saleh_driver(cfg, driver) if isinstance(driver, str) else driver
    ctrl = None if k_lohs is None else cfg.controller.model_copy(update={"K_LoHS": float(k_lohs)})
    kwargs.setdefault("reference_steer_model", cfg.derived_steer_model)
    kwargs.setdefault("reference_steer_lowpass_hz", cfg.derived_steer_lowpass_hz)
    return simulate(road, drv, reference, ctrl, wheel_from_config(cfg), cfg.dt_s, duration_s, vehicle=cfg.vehicle,
                    derivative_filter_rad_s=cfg.derivative_filter_rad_s, input_hold=cfg.input_hold,
                    divergence_lateral_m=cfg.divergence_lateral_m, **kwargs)


def reference_from_run(run: pd.DataFrame, mode: str = "recorded") -> pd.DataFrame:
    """The HCR of a (driver-alone) run against station: ``recorded`` keeps lateral, psi and
    steer; ``derived`` keeps only lateral (heading and wheel angle are then derived)."""
    if mode not in ("recorded", "derived"):
        raise PipelineError(f"unknown HCR reference mode {mode!r}", column="sim.hcr_reference", hint="use recorded or derived")
    cols = ["station", "lateral", "psi", "steer"] if mode == "recorded" else ["station", "lateral"]
    return run[cols].reset_index(drop=True)


def run_conflict(run: pd.DataFrame, weber_fraction: float = 0.1) -> dict[str, float]:
    """Thesis conflict of a whole run: T_driver vs T_fdca before the sharing scaling,
    max|T_hsc| over the whole scenario window (METHOD.md section 7)."""
    td = run["torque_driver"].to_numpy()
    th = run["torque_hsc"].to_numpy()
    mask = thesis_conflict_mask(td, th, weber_fraction, window_max_hsc=float(np.max(np.abs(th))))
    out = conflict_summary(mask, td, th)
    out["mean_abs_driver_torque_nm"] = float(np.mean(np.abs(td)))
    out["mean_abs_hsc_torque_nm"] = float(np.mean(np.abs(th)))
    return out
