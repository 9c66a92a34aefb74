"""The simulate stage's entry: the thesis's 18-scenario offline simulation grid (METHOD.md section 10).

``hsc simulate`` (:mod:`pipeline.sim.cli`), ``hsc run`` and the tests call :func:`run`; the work
is :func:`pipeline.sim.grid.run_simulation_grid`'s.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass

from pipeline.workflow.paths import REPORTS


@dataclass(frozen=True)
class Paths:
    """Where the simulate stage writes.

    Attributes
    ----------
    out_dir : str
        Folder receiving ``tables/simulation_conflicts.csv`` and ``figures/simulation/``.
    """

    out_dir: str = REPORTS


def run(params, paths: Paths = Paths(), *, figures: bool = True, recompute: bool = False) -> int:
    """Simulate the grid, write its table and (unless ``figures`` is False) its figures.

    Parameters
    ----------
    params : pipeline.config.Params
        The validated parameters (``sim``, ``figures``).
    paths : Paths
        Output folder.
    figures : bool
        Draw the figures (``--no-figures``: the table only).
    recompute : bool
        Redraw the figures even when their data are unchanged.

    Returns
    -------
    int
        Exit status, 0.
    """
    from pipeline.sim.grid import describe_grid, run_simulation_grid

    table = run_simulation_grid(params.sim, paths.out_dir, figures=figures,
                                figures_cfg=getattr(params, "figures", None), force=recompute)
    print(describe_grid(table))
    print(f"hsc simulate: {len(table)} scenarios -> {paths.out_dir}/tables/simulation_conflicts.csv", file=sys.stderr)
    return 0
