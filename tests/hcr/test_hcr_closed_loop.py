"""A centreline HCR driven by the simulator's FDCA controller alone (driver off, K_LoHS = 1)."""

import numpy as np
import pytest

from pipeline.hcr.config import Config
from pipeline.hcr.hcr import centreline_profile, profile_grid, road_reference
from pipeline.road.geometry import default_road
from pipeline.sim.config import Config as SimConfig
from pipeline.sim.simulate import simulate_from_config
from pipeline.sim.vehicle import steady_state_sideslip

V = 22.22


def drive_centreline(road, heading):
    sim = SimConfig()
    grid = profile_grid(0.5, V, 5.0, 6.0)
    ref = road_reference(centreline_profile(grid), centreline_profile(grid), road, Config(reference_heading=heading),
                         vehicle=sim.vehicle, speed_mps=V)
    return ref, simulate_from_config(sim, road, None, ref, 1.0, road.length_m / V - 1)


def test_yaw_heading_is_tangent_minus_steady_state_sideslip():
    road = default_road("L")
    ref_t, _ = drive_centreline(road, "tangent")
    grid = profile_grid(0.5, V, 5.0, 6.0)
    ref_y = road_reference(centreline_profile(grid), centreline_profile(grid), road, Config(reference_heading="yaw"),
                           vehicle=SimConfig().vehicle, speed_mps=V)
    beta = steady_state_sideslip(road.curvature(ref_t["station"].to_numpy()), SimConfig().vehicle)
    assert np.allclose(ref_y["psi"], ref_t["psi"] - beta)


@pytest.mark.xfail(strict=True, reason="the FDCA's steady-state feedforward lags in the clothoids: the car "
                   "leaves the centreline by up to 0.25 m (0.18 m with the yaw heading); see docs/classification.md")
def test_centreline_hcr_driven_by_the_controller_alone_stays_within_10_cm():
    _, run = drive_centreline(default_road("LR"), "tangent")
    assert np.max(np.abs(run["lateral"])) <= 0.1


def test_centreline_hcr_driven_by_the_controller_alone_returns_to_the_centre_on_straights():
    road = default_road("LR")
    for heading in ("tangent", "yaw"):
        _, run = drive_centreline(road, heading)
        s, lat = run["station"].to_numpy(), run["lateral"].to_numpy()
        # before the first curve the car is exactly on the centreline
        assert np.all(lat[s < road.curves["station_start"].iloc[0]] == 0)
        # 150 m after each curve (7 s) it is back within 5 cm; it never leaves the lane half
        for end in road.curves["station_end"]:
            after = (s > end + 150) & (s < end + 200)
            assert np.max(np.abs(lat[after])) < 0.05
        assert np.max(np.abs(lat)) < 0.3
