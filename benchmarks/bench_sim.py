"""Speed of the 18-scenario simulation grid vs a straightforward solve_ivp implementation.

Times `pipeline.sim.grid.simulation_grid` (exact discretisation + doubling scan, one core) and
the same 3 driver-alone + 18 shared scenarios integrated by `pipeline.sim.reference.simulate_ode`
(scipy.integrate.solve_ivp, RK45) in this run, and prints the ratio and the max deviation of
the two on lateral position and torques (both input holds). Run: python benchmarks/bench_sim.py
"""

from __future__ import annotations

import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")  # one core, as the target says
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from pipeline.sim import Config, reference_from_run, scenario_duration_s, single_curve_road, wheel_from_config  # noqa: E402
from pipeline.sim.grid import simulation_grid  # noqa: E402
from pipeline.sim.reference import simulate_ode  # noqa: E402

COLUMNS = ("lateral", "steer", "torque_driver", "torque_hsc")


def time_fast(cfg: Config, repeats: int = 5):
    simulation_grid(cfg)  # warm-up (imports, caches)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        result = simulation_grid(cfg)
        times.append(time.perf_counter() - t0)
    return min(times), result


def time_ode(cfg: Config, rtol: float, atol: float):
    road = single_curve_road(cfg)
    duration = scenario_duration_s(cfg)
    wheel = wheel_from_config(cfg)
    t0 = time.perf_counter()
    tunings = list(dict.fromkeys([*cfg.grid_drivers, *cfg.grid_hcrs]))
    alone = {n: simulate_ode(road, cfg.driver.tunings[n], None, None, wheel, cfg.dt_s, duration, driver=cfg.driver,
                             vehicle=cfg.vehicle, derivative_filter_rad_s=cfg.derivative_filter_rad_s, rtol=rtol, atol=atol)
             for n in tunings}
    shared = {}
    for d in cfg.grid_drivers:
        for h in cfg.grid_hcrs:
            ref = reference_from_run(alone[h], cfg.hcr_reference)
            for k in cfg.grid_k_lohs:
                ctrl = cfg.controller.model_copy(update={"K_LoHS": k})
                shared[(d, h, float(k))] = simulate_ode(road, cfg.driver.tunings[d], ref, ctrl, wheel, cfg.dt_s, duration,
                                                        driver=cfg.driver, vehicle=cfg.vehicle,
                                                        derivative_filter_rad_s=cfg.derivative_filter_rad_s, rtol=rtol, atol=atol)
    return time.perf_counter() - t0, shared


def max_deviation(a: dict, b: dict) -> dict[str, float]:
    return {c: max(float(np.max(np.abs(a[k][c].to_numpy() - b[k][c].to_numpy()))) for k in a) for c in COLUMNS}


def main() -> None:
    print("18-scenario grid (3 drivers x 3 HCRs x 2 K_LoHS, 10 s at 100 Hz) + 3 driver-alone runs")
    t_ode, ode = time_ode(Config(), rtol=1e-8, atol=1e-10)
    print(f"solve_ivp (RK45, rtol 1e-8):           {t_ode:8.3f} s")
    for hold in ("zoh", "foh"):
        cfg = Config(input_hold=hold)
        t_fast, result = time_fast(cfg)
        dev = max_deviation(result.shared, ode)
        print(f"fast LTI grid, {hold} ({'target < 1 s'}):   {t_fast:8.3f} s   ratio {t_ode / t_fast:7.0f}x (target >= 10x)")
        print("   max |fast - solve_ivp|: " + ", ".join(f"{c} {v:.2e}" for c, v in dev.items())
              + "  [m, rad, Nm, Nm]")
    # the ODE at a looser tolerance, to compare at an accuracy closer to the fast zoh run
    t_loose, loose = time_ode(Config(), rtol=1e-5, atol=1e-7)
    dev = max_deviation(loose, ode)
    print(f"solve_ivp (RK45, rtol 1e-5):           {t_loose:8.3f} s   max dev from rtol 1e-8: "
          + ", ".join(f"{c} {v:.2e}" for c, v in dev.items()))


if __name__ == "__main__":
    main()
