"""Speed of `hsc simulate` with its figures, and of the 18-scenario grid vs solve_ivp.

1. `hsc simulate` as a user runs it (a fresh process, PNG figures): with every figure drawn
   (an empty output folder), with the figures kept (a second run, nothing changed), without
   figures, beside the grid computation alone (`simulation_grid`, in this process) -- all
   measured in this run. Target: <= 3 s with its figures (issue 15).
2. `pipeline.sim.grid.simulation_grid` (exact discretisation + doubling scan, one core) vs the
   same 3 driver-alone + 18 shared scenarios integrated by
   `pipeline.sim.reference.simulate_ode` (scipy.integrate.solve_ivp, RK45): the ratio and the
   max deviation of the two on lateral position and torques (both input holds).

Run: python benchmarks/bench_sim.py  (``--cli-only`` for part 1)
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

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


ROOT = Path(__file__).resolve().parents[1]


def time_cli(args: list[str], cache_dir: str, repeats: int = 3) -> tuple[float, float]:
    """Best (wall, CPU = user + system) time of ``hsc <args>`` in a fresh process (this checkout).

    The CPU time is printed beside the wall time because on a shared machine the wall time
    includes waiting for a core.
    """
    import resource

    env = {**os.environ, "PYTHONPATH": str(ROOT), "HSC_PROGRESS": "0", "HSC_CACHE_DIR": cache_dir}
    best = (float("inf"), float("inf"))
    for _ in range(repeats):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "pipeline.cli", "--params", str(ROOT / "params.yaml"), *args], check=True,
                       env=env, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        wall = time.perf_counter() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        best = min(best, (wall, cpu))
    return best


def time_simulate_cli() -> None:
    cfg = Config()
    simulation_grid(cfg)  # warm-up
    t0 = time.perf_counter()
    simulation_grid(cfg)
    t_grid = time.perf_counter() - t0
    drawn = []
    for _ in range(3):  # every figure drawn: a new, empty output folder and cache folder (its figure store) each time
        with tempfile.TemporaryDirectory() as out, tempfile.TemporaryDirectory() as cache:
            drawn.append(time_cli(["simulate", "--out-dir", out], cache, repeats=1))
    with tempfile.TemporaryDirectory() as out, tempfile.TemporaryDirectory() as cache:
        time_cli(["simulate", "--out-dir", out], cache, repeats=1)
        t_kept = time_cli(["simulate", "--out-dir", out], cache)
        t_none = time_cli(["simulate", "--out-dir", out, "--no-figures"], cache)
    t_drawn = min(drawn)
    print(f"hsc simulate (fresh process, PNG figures; best of 3; load average {os.getloadavg()[0]:.1f})")
    print("                                          wall [s]   CPU [s]")
    print(f"  grid computation alone (in process):   {t_grid:7.3f}")
    print(f"  hsc simulate --no-figures:              {t_none[0]:7.3f}   {t_none[1]:7.3f}")
    print(f"  hsc simulate, figures kept (unchanged): {t_kept[0]:7.3f}   {t_kept[1]:7.3f}")
    print(f"  hsc simulate, every figure drawn:       {t_drawn[0]:7.3f}   {t_drawn[1]:7.3f}   (target <= 3 s)")


def main() -> None:
    time_simulate_cli()
    if "--cli-only" in sys.argv:
        return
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
