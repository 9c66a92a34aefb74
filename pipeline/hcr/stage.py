"""The hcr stage's entry: reference trajectories (class averages, personalised, centreline) and their optimality.

``hsc hcr`` (:mod:`pipeline.hcr.cli`), ``hsc run`` and the tests call :func:`run`; the work is
:func:`pipeline.hcr.references.run_hcr`'s and :mod:`pipeline.hcr.figures`'.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass

from pipeline.classify.step import OUT as CURVES
from pipeline.hcr.step import OPTIMALITY, OUT_DIR
from pipeline.workflow.paths import FIGURES


@dataclass(frozen=True)
class Paths:
    """What the hcr stage reads and writes.

    Attributes
    ----------
    curves : str
        Per-curve classes from the classify stage; ``driver_classes.csv`` is read beside it.
    runs : str or None
        Folder of canonical runs; None: ``ingest.out_dir``.
    out_dir : str
        Folder of the reference files (the step's :data:`pipeline.hcr.step.OUT_DIR`).
    figures_dir : str
        Where the figure goes (``hsc hcr``'s documented default: the figures folder itself; the
        step passes :data:`pipeline.hcr.step.FIGURES_DIR`).
    profiles_cache : str or None
        Day-1 curve profiles per run, reused for unchanged runs; None: the default cache file.
    optimality : str
        Minimum TLC and maximum lateral acceleration of every reference (the step's
        :data:`pipeline.hcr.step.OPTIMALITY`).
    """

    curves: str = CURVES
    runs: str | None = None
    out_dir: str = OUT_DIR
    figures_dir: str = FIGURES
    profiles_cache: str | None = None
    optimality: str = OPTIMALITY


def run(params, paths: Paths = Paths(), *, figures: bool = True, recompute: bool = False) -> int:
    """Build the references, write them and their optimality table, then the figure.

    Parameters
    ----------
    params : pipeline.config.Params
        The validated parameters (``hcr``, ``segment``, ``road``, ``ingest``, ``sim``, ``classify``,
        ``metrics``, ``design``, ``figures``).
    paths : Paths
        Inputs and outputs.
    figures : bool
        Draw the figure (``--no-figures``: the references only).
    recompute : bool
        Recompute every day-1 profile (ignore the profiles cache's content).

    Returns
    -------
    int
        Exit status, 0 (a reference that could not be built is a warning; without a reference
        role the notes say why nothing was built).
    """
    from pipeline.hcr.references import run_hcr
    from pipeline.road.geometry import road_from_config

    runs_dir = paths.runs or params.ingest.out_dir
    result = run_hcr(paths.curves, runs_dir, paths.out_dir, params.hcr, params.segment,
                     road_from_config(params.road, params.ingest.frame), params.road, params.sim.vehicle,
                     profiles_cache=paths.profiles_cache, reuse=not recompute,
                     classify_cfg=params.classify, sim_cfg=params.sim,
                     optimality_out=paths.optimality, tlc_cap_s=params.metrics.tlc_cap_s,
                     design=params.design)
    for note in result["notes"]:
        print(f"hsc hcr: {note}", file=sys.stderr)
    if result["notes"]:
        return 0
    index = result["index"]
    reference = params.design.reference_factor
    ok = index[index["status"] == "ok"]
    print(f"hsc hcr: {len(ok)} reference trajectories -> {paths.out_dir}", file=sys.stderr)
    for level, participant, status in index.loc[index["status"] != "ok", [reference, "participant", "status"]].itertuples(index=False):
        print(f"hsc hcr: warning: {level} {participant}: not built: {status}", file=sys.stderr)
    if figures:
        from pipeline.hcr.figures import write_figures

        profiles = result["profiles"]
        write_figures(profiles, paths.figures_dir, params.classify.band_m, bool(profiles["synthetic"].any()),
                      force=recompute, cfg=params.figures, design=params.design)
    return 0
