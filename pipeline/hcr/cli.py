"""``hsc hcr``: reference trajectories (class averages, personalised, centreline)."""

from __future__ import annotations

from pipeline.cli import add_runs_option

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
    from pipeline.hcr.stage import run

    return run(params, paths(args), figures=not args.no_figures, recompute=args.recompute)


def paths(args):
    """The stage's :class:`~pipeline.hcr.stage.Paths` from the parsed options."""
    from pipeline.hcr.stage import Paths

    return Paths(curves=args.curves, runs=args.runs, out_dir=args.out_dir, figures_dir=args.figures_dir,
                 profiles_cache=args.profiles_cache, optimality=args.optimality)
