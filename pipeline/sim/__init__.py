"""Stage: sim -- offline simulation of driver + FDCA haptic controller + steering wheel.

See docs/simulation.md and METHOD.md section 10. The heavy part (figures) is imported lazily.
"""

from pipeline.sim.config import Config, ControllerConfig, DriverConfig, DriverTuningConfig, VehicleConfig, WheelConfig
from pipeline.sim.lti import ClosedLoop, LinearBlock, assemble, discretize, propagate, run_discrete, static_block
from pipeline.sim.simulate import (
    DriverModel,
    SalehDriver,
    build_loop,
    reference_from_run,
    reference_signals,
    run_conflict,
    saleh_driver,
    scenario_duration_s,
    simulate,
    simulate_from_config,
    single_curve_road,
    wheel_from_config,
)
from pipeline.sim.vehicle import (
    dynamic_steering_wheel_angle,
    path_curvature_transfer,
    steady_state_steering_wheel_angle,
    understeer_gradient,
    vehicle_matrices,
)


def run_simulation_grid(cfg, out_dir="reports", figures=True):
    """See :func:`pipeline.sim.grid.run_simulation_grid`."""
    from pipeline.sim.grid import run_simulation_grid as _run

    return _run(cfg, out_dir, figures)


__all__ = [
    "Config", "ControllerConfig", "DriverConfig", "DriverTuningConfig", "VehicleConfig", "WheelConfig",
    "ClosedLoop", "LinearBlock", "assemble", "discretize", "propagate", "run_discrete", "static_block",
    "DriverModel", "SalehDriver", "build_loop", "reference_from_run", "reference_signals", "run_conflict",
    "saleh_driver", "scenario_duration_s", "simulate", "simulate_from_config", "single_curve_road",
    "wheel_from_config", "steady_state_steering_wheel_angle", "dynamic_steering_wheel_angle", "path_curvature_transfer", "understeer_gradient", "vehicle_matrices",
    "run_simulation_grid",
]
