"""The thesis's scenario grid (METHOD.md section 10): driver tuning x HCR tuning x K_LoHS.

Each HCR is the driver model of that tuning driving the scenario curve alone, recorded against
station; every driver tuning then drives the curve with the FDCA controller tracking every HCR
at every feedforward gain. Conflict uses the thesis definition over the whole scenario window.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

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


@dataclass(frozen=True)
class GridResult:
    """The grid table, the driver-alone runs (= HCRs) and the shared runs by (driver, hcr, k)."""

    table: pd.DataFrame
    alone: dict[str, pd.DataFrame]
    shared: dict[tuple[str, str, float], pd.DataFrame]


def simulation_grid(cfg: Config, progress: bool = False) -> GridResult:
    """Run the 3 x 3 x 2 grid (or whatever ``grid_*`` lists) on the single scenario curve.

    ``progress`` shows a bar over the runs on stderr (when it is a terminal or
    ``HSC_PROGRESS=1``; :func:`pipeline.parallel.progress_shown`).
    """
    from pipeline.parallel import progress_bar

    for name in [*cfg.grid_drivers, *cfg.grid_hcrs]:
        saleh_driver(cfg, name)  # clear error for an unknown tuning before any run
    road = single_curve_road(cfg)
    duration = scenario_duration_s(cfg)
    tunings = list(dict.fromkeys([*cfg.grid_drivers, *cfg.grid_hcrs]))
    scenarios = [(drv, hcr, float(k)) for drv in cfg.grid_drivers for hcr in cfg.grid_hcrs for k in cfg.grid_k_lohs]
    bar = progress_bar(None, total=len(tunings) + len(scenarios), desc="simulate", unit="run", progress=progress)
    alone = {}
    for name in tunings:
        alone[name] = simulate_from_config(cfg, road, name, None, None, duration, extra_channels=("torque_wheel",))
        bar.update()
    references = {hcr: reference_from_run(alone[hcr], cfg.hcr_reference) for hcr in cfg.grid_hcrs}
    rows = []
    shared = {}
    for drv, hcr, k in scenarios:
        run = simulate_from_config(cfg, road, drv, references[hcr], k, duration, extra_channels=("torque_wheel",))
        shared[(drv, hcr, k)] = run
        rows.append({"driver": drv, "hcr": hcr, "k_lohs": k, **run_conflict(run, cfg.weber_fraction)})
        bar.update()
    bar.close()
    table = pd.DataFrame(rows, columns=TABLE_COLUMNS)
    if table[TABLE_COLUMNS[3:]].isna().any().any():
        raise PipelineError("the simulation grid produced NaN metrics", hint="check the sim parameters")
    return GridResult(table, alone, shared)


# -- files -------------------------------------------------------------------------------------
#: Stems of the grid's figures under ``figures/simulation/`` (model output: labelled synthetic).
FIGURE_STEMS = {"scenarios": "simulation_scenarios_synthetic", "grid": "simulation_grid_synthetic"}


def run_simulation_grid(cfg: Config, out_dir: str | Path = "reports", figures: bool = True, *,
                        figures_cfg: Any = None, force: bool = False, progress: bool = True) -> pd.DataFrame:
    """Run the grid and write ``tables/simulation_conflicts.csv`` and its figures under ``out_dir``.

    The figures (:mod:`pipeline.sim.figures`: every scenario as small multiples, and the
    conflict heat maps) go to ``figures/simulation/`` in the formats of ``figures_cfg`` (the
    ``figures`` section; None = PNG at the default widths). A figure whose data, parameters and
    code are unchanged since it was written is kept (``force`` redraws it). Returns the table.
    """
    from pipeline.figures.render import FigureJob, render_figures
    from pipeline.figures.style import figure_stem
    from pipeline.io import write_csv
    from pipeline.sim import figures as sim_figures

    out_dir = Path(out_dir)
    result = simulation_grid(cfg, progress=progress)
    write_csv(result.table, out_dir / "tables" / "simulation_conflicts.csv", float_format="%.6g")
    if figures:
        jobs = [FigureJob(figure_stem(FIGURE_STEMS["scenarios"], True), sim_figures.scenarios_figure,
                          (result, cfg.weber_fraction, figures_cfg)),
                FigureJob(figure_stem(FIGURE_STEMS["grid"], True), sim_figures.grid_figure, (result.table, figures_cfg))]
        # the two figures in two processes: 2.39 s instead of 2.60 s for the whole command on
        # 2 cores (benchmarks/bench_sim.py), the fork costing less than the smaller figure
        render_figures(jobs, out_dir / "figures" / "simulation", "simulate", force=force, cfg=figures_cfg)
    return result.table


def describe_grid(table: pd.DataFrame) -> str:
    """The grid table as aligned text (for the CLI)."""
    return table.to_string(index=False, float_format=lambda v: f"{v:.3f}")


__all__ = ["GridResult", "simulation_grid", "run_simulation_grid", "describe_grid", "TABLE_COLUMNS", "FIGURE_STEMS"]
