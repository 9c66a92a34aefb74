from typing import Annotated, Literal

from pydantic import Field, model_validator

from pipeline._config_base import StageConfig


def _full_mix() -> dict[str, float]:
    # shares of intended class pairs on day 1, shaped like the thesis's day-1 result: R3L5 about
    # a third, right curves mostly 2 and 3, left curves mostly 5 and 2, a couple of R1L1, no R4L4
    return {"R3L5": 0.33, "R2L5": 0.12, "R2L2": 0.12, "R2L1": 0.12, "R3L2": 0.08, "R3L3": 0.05,
            "R2L3": 0.04, "R1L1": 0.03, "R6L5": 0.04, "R3L6": 0.03, "R5L5": 0.02, "R3L7": 0.02}


def _small_mix() -> dict[str, float]:
    return {"R3L5": 0.40, "R2L1": 0.25, "R2L2": 0.17, "R1L1": 0.08, "R2L5": 0.10}


class ScaleConfig(StageConfig):
    """Size of a synthetic experiment."""

    n_day1: int = Field(gt=0, description="number of day-1 drivers")
    n_day2_r3l5: int = Field(ge=1, description="day-2 drivers of group R3L5 (classified R3L5 on day 1)")
    n_day2_cutters: int = Field(ge=1, description="day-2 curve cutters (classified R2L1, R2L2 filling, one R1L1 if available)")
    directions: str | None = Field(None, pattern="^[LR]+$", description="curve directions of the road; null = the road section's road")
    class_mix: dict[str, Annotated[float, Field(ge=0, le=1)]] = Field(description="share of each intended class pair R<right>L<left> among day-1 drivers")


class Config(StageConfig):
    """Synthetic thesis-scale experiment generated with the simulation (labelled synthetic)."""

    seed: int = Field(2020, ge=0, description="random seed; the dataset is a deterministic function of it")
    out_dir: str = Field("data/raw/synthetic", description="folder of the synthetic raw logs, runs.csv and participants.csv")
    scale: str = Field("full", description="default size: a key of scales (full, small)")
    scales: dict[str, ScaleConfig] = Field(
        default_factory=lambda: {
            "full": ScaleConfig(n_day1=85, n_day2_r3l5=16, n_day2_cutters=16, directions=None, class_mix=_full_mix()),
            "small": ScaleConfig(n_day1=12, n_day2_r3l5=4, n_day2_cutters=4, directions="LRRL", class_mix=_small_mix()),
        },
        description="named sizes: full = the thesis (85 day-1 drivers, 16 + 16 on day 2, 12 curves); small = for tests (12 drivers, 4 + 4, 4 curves, all 8 conditions)",
    )
    workers: int = Field(2, ge=1, description="processes simulating runs in parallel")
    wheel: str = Field("experiment", description="steering-wheel parameter set of the sim section (a key of sim.wheel_sets); the thesis experiment's re-identified wheel")
    feedforward: Literal["identity", "inverse_wheel"] = Field("inverse_wheel", description="F(s) of the controller's feedforward (as sim.controller.feedforward); the thesis experiment used the inverse wheel dynamics")
    k_co_driver: float = Field(1.0, ge=0, description="share of the driver torque on the wheel; 1 = physical sum (the preview driver pushes through its arm, see docs/synthetic_data.md)")
    k_co_hsc: float = Field(1.0, ge=0, description="share of the controller torque on the wheel; 1 = physical sum")
    ff_gains: list[Annotated[float, Field(gt=0, le=1)]] = Field(default_factory=lambda: [0.5, 0.92], min_length=1, description="feedforward gains K_LoHS of the day-2 conditions")
    hcrs: list[str] = Field(default_factory=lambda: ["R4L4", "R3L5", "R2L1", "Personalised"], description="day-2 reference trajectories; R4L4 = centreline, R<r>L<l> = class average of day-1 drivers of that label, Personalised = the driver's own day-1 mean")
    training_hcr: str = Field("R4L4", description="HCR of the haptic day-2 training run")
    training_ff: float = Field(0.92, gt=0, le=1, description="K_LoHS of the haptic day-2 training run")
    driver_offset_sd: float = Field(0.25, ge=0, description="between-driver variation: sd of the log of each driver's scaling of the class offsets (pre, apex, exit) [-]")
    curve_jitter_m: float = Field(0.06, ge=0, description="curve-to-curve variation: sd of a per-curve shift of each offset knot [m]")
    off_class_mean: float = Field(0.32, ge=0, lt=1, description="mean share of a driver's curves driven with a neighbouring class's shape (per-driver share ~ Beta with this mean)")
    off_class_concentration: float = Field(8.0, gt=0, description="a + b of the per-driver Beta distribution of that share (larger = drivers more alike)")
    onset_range_s: tuple[Annotated[float, Field(ge=0)], Annotated[float, Field(ge=0)]] = Field((4.0, 7.0), description="range of a driver's prepositioning onset (first knot of the desired profile) before curve start (uniform; per-curve values are clipped to it) [s]; the measured onset of the lateral deviation comes 0.3-1 s later (the smooth ramp, the car's lag)")
    onset_jitter_s: float = Field(0.3, ge=0, description="sd of the per-curve variation of the onset [s]")
    pre_hold_range_s: tuple[Annotated[float, Field(ge=0)], Annotated[float, Field(ge=0)]] = Field((0.2, 1.0), description="range of the time before curve start at which the prepositioning offset is reached (uniform) [s]")
    gain_spread: float = Field(0.15, ge=0, lt=1, description="relative spread of each driver's steering gains and noise level (uniform +-) [-]")
    adaptation_beta: tuple[Annotated[float, Field(gt=0)], Annotated[float, Field(gt=0)]] = Field((2.0, 2.0), description="Beta(a, b) of the drivers' adaptation to the controller's reference (0 = ignores it, 1 = adopts it)")

    @model_validator(mode="after")
    def _scale_is_defined(self):
        if self.scale not in self.scales:
            raise ValueError(f"scale {self.scale!r} is not a key of scales {sorted(self.scales)}")
        return self
