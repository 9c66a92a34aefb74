"""``hsc hcr``: reference trajectories (class averages, personalised, centreline)."""

from __future__ import annotations

import sys

from pipeline.cli import add_runs_option, runs_folder

DEFAULT_CURVES = "data/processed/curves.csv"
DEFAULT_OUT_DIR = "data/processed/hcr"
DEFAULT_FIGURES = "reports/figures"
DEFAULT_PROFILES_CACHE = "data/cache/hcr/day1_profiles.pkl"
DEFAULT_OPTIMALITY = "reports/tables/hcr_optimality.csv"


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "hcr",
        help="build the reference trajectories (HCR) from the day-1 curves",
        description="Build the centreline, the class-average HCR of every hcr.class_pairs entry (default: the "
        "levels of the reference factor, design.roles.reference, that are class pairs R<right>L<left>) and a "
        "personalised HCR for every participant with day-1 runs; write one reference file per HCR "
        "(station, lateral, x, y, psi, steer, path_curvature), profiles.csv and index.csv. Without "
        "design.roles.reference nothing is built and notes.txt in the output folder says why.",
    )
    p.add_argument("--curves", default=DEFAULT_CURVES, help=f"per-curve classes from `hsc classify` (default: {DEFAULT_CURVES}); "
                   "driver_classes.csv is read from the same folder")
    add_runs_option(p)
    p.add_argument("--out-dir", default=DEFAULT_OUT_DIR, help=f"output folder (default: {DEFAULT_OUT_DIR})")
    p.add_argument("--figures-dir", default=DEFAULT_FIGURES, help=f"where the figure goes (default: {DEFAULT_FIGURES})")
    p.add_argument("--no-figures", action="store_true", help="write the references only")
    p.add_argument("--profiles-cache", default=None,
                   help="day-1 curve profiles per run with their content key (pickled rows, default: "
                   f"{DEFAULT_PROFILES_CACHE}, or under $HSC_CACHE_DIR); the profiles of unchanged runs are taken from it")
    p.add_argument("--optimality", default=DEFAULT_OPTIMALITY,
                   help=f"minimum TLC and maximum lateral acceleration of every reference (CSV, default: {DEFAULT_OPTIMALITY})")
    p.add_argument("--recompute", action="store_true", help="recompute every day-1 profile (ignore --profiles-cache's content)")
    p.set_defaults(handler=handle)


def handle(args, params) -> int:
    from pipeline.hcr.references import run_hcr
    from pipeline.road.geometry import road_from_config

    runs_dir = runs_folder(args, params)
    result = run_hcr(args.curves, runs_dir, args.out_dir, params.hcr, params.segment, road_from_config(params.road, params.ingest.frame),
                     params.road, params.sim.vehicle, profiles_cache=args.profiles_cache, reuse=not args.recompute,
                     classify_cfg=params.classify, sim_cfg=params.sim,
                     optimality_out=args.optimality, tlc_cap_s=params.metrics.tlc_cap_s,
                     design=params.design)
    for note in result["notes"]:
        print(f"hsc hcr: {note}", file=sys.stderr)
    if result["notes"]:
        return 0
    index = result["index"]
    reference = params.design.reference_factor
    ok = index[index["status"] == "ok"]
    print(f"hsc hcr: {len(ok)} reference trajectories -> {args.out_dir}", file=sys.stderr)
    for level, participant, status in index.loc[index["status"] != "ok", [reference, "participant", "status"]].itertuples(index=False):
        print(f"hsc hcr: warning: {level} {participant}: not built: {status}", file=sys.stderr)
    if not args.no_figures:
        from pipeline.hcr.figures import write_figures

        profiles = result["profiles"]
        write_figures(profiles, args.figures_dir, params.classify.band_m, bool(profiles["synthetic"].any()), force=args.recompute,
                      cfg=params.figures, design=params.design)
    return 0
