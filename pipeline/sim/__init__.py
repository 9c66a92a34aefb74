"""Stage: sim -- offline simulation of driver + FDCA haptic controller + steering wheel.

See docs/simulation.md and METHOD.md section 10.

Public names are imported on first use (pipeline._lazy).
"""

from pipeline._lazy import lazy_exports

__getattr__, __all__ = lazy_exports(__name__, {
    'pipeline.sim.config': ['Config', 'ControllerConfig', 'DriverConfig', 'DriverTuningConfig', 'VehicleConfig', 'WheelConfig'],
    'pipeline.sim.lti': ['ClosedLoop', 'LinearBlock', 'assemble', 'discretize', 'propagate', 'run_discrete', 'static_block'],
    'pipeline.sim.scenario': ['DriverModel', 'SalehDriver', 'build_loop', 'reference_from_run', 'reference_signals', 'run_conflict', 'saleh_driver', 'scenario_duration_s', 'simulate', 'simulate_from_config', 'single_curve_road', 'wheel_from_config'],
    'pipeline.sim.vehicle': ['dynamic_steering_wheel_angle', 'path_curvature_transfer', 'steady_state_steering_wheel_angle', 'understeer_gradient', 'vehicle_matrices'],
    'pipeline.sim.grid': ['run_simulation_grid'],
})
