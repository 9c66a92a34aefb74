"""A straightforward ``scipy.integrate.solve_ivp`` implementation of the same continuous model.

Written equation by equation from METHOD.md section 10 (tyre forces instead of the
a-coefficients, every filter as its own ODE), with no use of the block / interconnection code,
so that it independently checks :func:`pipeline.sim.scenario.simulate`. The inputs are
continuous: road curvature at the exact station V t, the reference interpolated linearly in
station. Slow (an adaptive Runge-Kutta step calling Python per evaluation); for verification
and the benchmark only.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
from scipy.integrate import solve_ivp

from pipeline.road.geometry import Road
from pipeline.sim.config import ControllerConfig, DriverConfig, DriverTuningConfig, VehicleConfig, WheelConfig


def simulate_ode(
    road: Road,
    tuning: DriverTuningConfig | None,
    reference: pd.DataFrame | None,
    controller: ControllerConfig | None,
    wheel: WheelConfig,
    dt_s: float,
    duration_s: float,
    *,
    driver: DriverConfig | None = None,
    vehicle: VehicleConfig | None = None,
    derivative_filter_rad_s: float = 20.0,
    rtol: float = 1e-9,
    atol: float = 1e-12,
    reference_steer_model: str = "steady_state",
    reference_steer_lowpass_hz: float | None = 2.0,
) -> pd.DataFrame:
    """Same loop as ``simulate`` (Saleh driver of ``tuning`` or none; controller or none),
    integrated with ``solve_ivp`` (RK45) and sampled on t = 0, dt, ..., duration."""
    from pipeline.sim.scenario import reference_signals  # the HCR's derived heading / wheel angle

    v = vehicle or VehicleConfig()
    drv = driver or DriverConfig()
    V, l_s = v.V, v.l_s
    n = int(round(duration_s / dt_s)) + 1
    t_eval = np.arange(n) * dt_s
    if reference is not None:
        s_ref = reference["station"].to_numpy(dtype=float)
        ref = reference_signals(reference, road, v, s_ref, reference_steer_model, reference_steer_lowpass_hz)
        lat_r, psi_r, steer_r = ref["reference_lateral"], ref["reference_psi"], ref["reference_steer"]
    else:
        s_ref = np.array([0.0, 1.0])
        lat_r = psi_r = steer_r = np.zeros(2)
    if controller is None:
        k_dr, k_fdc, k_lohs = 1.0, 0.0, 0.0
    elif controller.sharing == "complement":
        k_dr, k_fdc, k_lohs = 1.0 - controller.K_LoHS, 1.0, controller.K_LoHS
    else:
        k_dr, k_fdc, k_lohs = controller.thesis_k_co_dr, controller.thesis_k_co_fdc, controller.K_LoHS
    d_far = math.sqrt(drv.far_point_delta_m**2 + 2 * drv.far_point_delta_m * drv.far_point_radius_m)
    wf = derivative_filter_rad_s
    J, Bw, Kw = wheel.J_w, wheel.B_w, wheel.K_w
    inverse_ff = controller is not None and controller.feedforward == "inverse_wheel"
    wc = controller.ff_lowpass_rad_s if controller is not None else 1.0

    def torques(t, x):
        beta, r, psi_L, y_L, x_ll, x_p, d_des, m1, m2, delta, delta_dot, l1, l2 = x
        station = V * t
        kappa = float(road.curvature(station))
        if tuning is not None:
            theta_near = y_L / l_s + psi_L
            lead = tuning.T_L / tuning.T_l
            lead_lag = lead * theta_near + (1 - lead) * x_ll
            u = tuning.K_p * d_far * kappa - tuning.K_c / V * lead_lag
            u_delayed = 2 * x_p - u if drv.tau_p_s > 0 else u
            rate1 = wf * (d_des - m1)          # filtered d(steer_desired)/dt
            rate2 = wf * (rate1 - m2)          # filtered second derivative
            t_dr = J * rate2 + Bw * rate1 + Kw * d_des
        else:
            theta_near = lead_lag = u = u_delayed = rate1 = rate2 = t_dr = 0.0
        lat_ref = np.interp(station, s_ref, lat_r)
        psi_ref = np.interp(station, s_ref, psi_r)
        steer_ref = np.interp(station, s_ref, steer_r)
        if controller is not None:
            lateral = y_L - l_s * psi_L
            t_fb = controller.K_SoHF * (controller.K_s * (lat_ref - lateral)
                                        + controller.K_psi_per_deg * math.degrees(psi_ref - psi_L))
            if inverse_ff:
                d1 = wc * (l1 - l2)                      # s l2
                d2 = wc * (wc * (steer_ref - l1) - d1)   # s^2 l2
                t_ff = k_lohs * (J * d2 + Bw * d1 + Kw * l2)
            else:
                t_ff = k_lohs * steer_ref
            t_loha = controller.K_LoHA * (steer_ref - delta)
        else:
            t_fb = t_ff = t_loha = 0.0
        return dict(kappa=kappa, theta_near=theta_near, u=u, u_delayed=u_delayed, rate1=rate1, t_dr=t_dr,
                    t_ff=t_ff, t_fb=t_fb, t_hsc=t_ff + t_fb + t_loha, steer_ref=steer_ref)

    def rhs(t, x):
        beta, r, psi_L, y_L, x_ll, x_p, d_des, m1, m2, delta, delta_dot, l1, l2 = x
        q = torques(t, x)
        kappa = q["kappa"]
        delta_road = delta / v.R_s
        f_front = 2 * v.c_f * (delta_road - beta - v.l_f * r / V)
        f_rear = 2 * v.c_r * (-beta + v.l_r * r / V)
        dx = np.zeros(13)
        dx[0] = (f_front + f_rear) / (v.M * V) - r
        dx[1] = (v.l_f * f_front - v.l_r * f_rear) / v.J
        dx[2] = r - V * kappa
        dx[3] = V * beta + l_s * r + V * psi_L - l_s * V * kappa
        if tuning is not None:
            dx[4] = (q["theta_near"] - x_ll) / tuning.T_l
            dx[5] = (q["u"] - x_p) * 2 / drv.tau_p_s if drv.tau_p_s > 0 else 0.0
            dx[6] = (q["u_delayed"] - d_des) / drv.neuromuscular_s
            dx[7] = q["rate1"]
            dx[8] = wf * (q["rate1"] - m2)
        dx[9] = delta_dot
        dx[10] = (k_dr * q["t_dr"] + k_fdc * q["t_hsc"] - Bw * delta_dot - Kw * delta) / J
        dx[11] = wc * (q["steer_ref"] - l1)
        dx[12] = wc * (l1 - l2)
        return dx

    sol = solve_ivp(rhs, (0.0, t_eval[-1]), np.zeros(13), t_eval=t_eval, rtol=rtol, atol=atol, method="RK45")
    X = sol.y.T
    q = [torques(t, x) for t, x in zip(t_eval, X)]
    station = V * t_eval
    return pd.DataFrame({
        "t": t_eval, "station": station, "lateral": X[:, 3] - l_s * X[:, 2],
        "psi": road.heading(station) + X[:, 2], "steer": X[:, 9],
        "torque_driver": [d["t_dr"] for d in q], "torque_hsc": [d["t_hsc"] for d in q],
        "torque_ff": [d["t_ff"] for d in q], "torque_fb": [d["t_fb"] for d in q],
        "beta": X[:, 0], "r": X[:, 1],
    })
