"""The thesis's scenario grid (METHOD.md section 10): driver tuning x HCR tuning x K_LoHS.

Each HCR is the driver model of that tuning driving the scenario curve alone, recorded against
station; every driver tuning then drives the curve with the FDCA controller tracking every HCR
at every feedforward gain. Conflict uses the thesis definition over the whole scenario window.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from pipeline.errors import PipelineError
from pipeline.sim.config import Config
from pipeline.sim.scenario import (
    reference_from_run,
    run_conflict,
    saleh_driver,
    scenario_duration_s,
    simulate_from_config,
    single_curve_road,
)

TABLE_COLUMNS = ["driver", "hcr", "k_lohs", "conflict_time_pct", "conflict_torque_nm", "conflict_torque_all_nm",
                 "mean_abs_driver_torque_nm", "mean_abs_hsc_torque_nm"]
TUNING_LABEL = {"centreline": "centreline", "curve_cutting": "curve cutting", "counter_curve_cutting": "counter curve cutting"}


@dataclass(frozen=True)
class GridResult:
    """The grid table, the driver-alone runs (= HCRs) and the shared runs by (driver, hcr, k)."""

    table: pd.DataFrame
    alone: dict[str, pd.DataFrame]
    shared: dict[tuple[str, str, float], pd.DataFrame]


def simulation_grid(cfg: Config) -> GridResult:
    """Run the 3 x 3 x 2 grid (or whatever ``grid_*`` lists) on the single scenario curve."""
    for name in [*cfg.grid_drivers, *cfg.grid_hcrs]:
        saleh_driver(cfg, name)  # clear error for an unknown tuning before any run
    road = single_curve_road(cfg)
    duration = scenario_duration_s(cfg)
    tunings = list(dict.fromkeys([*cfg.grid_drivers, *cfg.grid_hcrs]))
    alone = {name: simulate_from_config(cfg, road, name, None, None, duration, extra_channels=("torque_wheel",))
             for name in tunings}
    rows = []
    shared = {}
    for drv in cfg.grid_drivers:
        for hcr in cfg.grid_hcrs:
            reference = reference_from_run(alone[hcr], cfg.hcr_reference)
            for k in cfg.grid_k_lohs:
                run = simulate_from_config(cfg, road, drv, reference, k, duration, extra_channels=("torque_wheel",))
                shared[(drv, hcr, float(k))] = run
                rows.append({"driver": drv, "hcr": hcr, "k_lohs": float(k), **run_conflict(run, cfg.weber_fraction)})
    table = pd.DataFrame(rows, columns=TABLE_COLUMNS)
    if table[TABLE_COLUMNS[3:]].isna().any().any():
        raise PipelineError("the simulation grid produced NaN metrics", hint="check the sim parameters")
    return GridResult(table, alone, shared)


# -- figures -------------------------------------------------------------------------------------
def scenario_figure(result: GridResult, driver: str, hcr: str, k_lohs: float):
    """Lateral position (driver alone, HCR, shared) and torques (driver, controller, total)."""
    import matplotlib.pyplot as plt

    from pipeline.figures.style import SIGNAL_COLOR, apply, mark_synthetic

    apply()
    run = result.shared[(driver, hcr, float(k_lohs))]
    alone = result.alone[driver]
    reference = result.alone[hcr]
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(6.5, 5.2), sharex=False)
    ax1.plot(alone["station"], alone["lateral"], color="#D55E00", ls="--", label=f"driver alone ({TUNING_LABEL.get(driver, driver)})")
    ax1.plot(reference["station"], reference["lateral"], color="#0072B2", ls=":", lw=1.8, label=f"HCR ({TUNING_LABEL.get(hcr, hcr)})")
    ax1.plot(run["station"], run["lateral"], color="#000000", label="shared control")
    in_curve = run["curvature"].abs() > 0
    if in_curve.any():
        ax1.axvspan(run.loc[in_curve, "station"].min(), run.loc[in_curve, "station"].max(), color="#999999", alpha=0.12, label="curve")
    ax1.set_xlabel("station [m]")
    ax1.set_ylabel("lateral position [m] (+ left)")
    ax1.legend(loc="best", ncol=2)
    ax2.plot(run["t"], run["torque_driver"], color=SIGNAL_COLOR["torque_driver"], label="driver torque $T_{dr}$")
    ax2.plot(run["t"], run["torque_hsc"], color=SIGNAL_COLOR["torque_hsc"], label="controller torque $T_{fdca}$")
    ax2.plot(run["t"], run["torque_wheel"], color="#000000", ls="--",
             label=f"total on wheel ({run.attrs['k_co_dr']:.2f} $T_{{dr}}$ + {run.attrs['k_co_fdc']:.2f} $T_{{fdca}}$)")
    ax2.set_xlabel("time [s]")
    ax2.set_ylabel("torque [Nm] (+ left)")
    ax2.legend(loc="best")
    fig.suptitle(f"Offline simulation (synthetic): driver {TUNING_LABEL.get(driver, driver)}, "
                 f"HCR {TUNING_LABEL.get(hcr, hcr)}, K$_{{LoHS}}$ = {k_lohs:g}")
    fig.tight_layout()
    mark_synthetic(fig, True)
    return fig


def grid_figure(table: pd.DataFrame):
    """Conflict time and conflict torque as driver x HCR heat maps, one column per K_LoHS."""
    import matplotlib.pyplot as plt

    from pipeline.figures.style import apply, mark_synthetic

    apply()
    gains = sorted(table["k_lohs"].unique())
    drivers = list(dict.fromkeys(table["driver"]))
    hcrs = list(dict.fromkeys(table["hcr"]))
    metrics = [("conflict_time_pct", "conflict time [%]", "Reds"), ("conflict_torque_nm", "conflict torque [Nm]", "Purples")]
    fig, axes = plt.subplots(len(metrics), len(gains), figsize=(4.6 * len(gains), 3.2 * len(metrics)), squeeze=False)
    for r, (col, label, cmap) in enumerate(metrics):
        vmax = max(float(table[col].max()), 1e-9)
        for c, k in enumerate(gains):
            ax = axes[r][c]
            sub = table[table["k_lohs"] == k].pivot(index="driver", columns="hcr", values=col).reindex(index=drivers, columns=hcrs)
            im = ax.imshow(sub.to_numpy(), cmap=cmap, vmin=0, vmax=vmax)
            for i in range(len(drivers)):
                for j in range(len(hcrs)):
                    val = sub.iat[i, j]
                    ax.text(j, i, f"{val:.2f}" if col.endswith("nm") else f"{val:.1f}", ha="center", va="center",
                            color="white" if val > 0.6 * vmax else "black", fontsize=8)
            ax.set_xticks(range(len(hcrs)), [TUNING_LABEL.get(h, h) for h in hcrs], rotation=20, ha="right")
            ax.set_yticks(range(len(drivers)), [TUNING_LABEL.get(d, d) for d in drivers])
            ax.set_xlabel("HCR (driver-alone run of tuning)")
            if c == 0:
                ax.set_ylabel("driver tuning")
            ax.set_title(f"{label}, K$_{{LoHS}}$ = {k:g}")
            ax.grid(False)
            fig.colorbar(im, ax=ax, label=label, shrink=0.8, pad=0.03)
    fig.suptitle("Offline simulation grid (synthetic): thesis conflict over the scenario window")
    fig.tight_layout()
    mark_synthetic(fig, True)
    return fig


def run_simulation_grid(cfg: Config, out_dir: str | Path = "reports", figures: bool = True) -> pd.DataFrame:
    """Run the grid and write ``tables/simulation_conflicts.csv``, ``figures/simulation/*`` and
    ``figures/simulation_grid.{png,pdf}`` under ``out_dir``; returns the table."""
    from pipeline.io import save_figure, write_csv

    out_dir = Path(out_dir)
    result = simulation_grid(cfg)
    write_csv(result.table, out_dir / "tables" / "simulation_conflicts.csv", float_format="%.6g")
    if figures:
        for (drv, hcr, k) in result.shared:
            gain = f"{k:g}".replace(".", "p")  # no dot: save_figure appends the suffix
            save_figure(scenario_figure(result, drv, hcr, k), out_dir / "figures" / "simulation" / f"sim_{drv}__hcr_{hcr}__k{gain}")
        save_figure(grid_figure(result.table), out_dir / "figures" / "simulation_grid")
    return result.table


def describe_grid(table: pd.DataFrame) -> str:
    """The grid table as aligned text (for the CLI)."""
    return table.to_string(index=False, float_format=lambda v: f"{v:.3f}")


__all__ = ["GridResult", "simulation_grid", "run_simulation_grid", "grid_figure", "scenario_figure", "describe_grid",
           "TABLE_COLUMNS"]
