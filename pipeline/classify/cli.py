"""``hsc classify``: the 7-class classification of every curve, driver classes and labels."""

from __future__ import annotations

from pipeline.cli import add_runs_option

DEFAULT_OUT = "data/processed/curves.csv"
DEFAULT_FIGURES = "reports/figures"


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "classify",
        help="classify every curve (Barendswaard 7 classes); driver classes, labels, day-2 reclassification",
        description="Classify every curve of every canonical run and write curves.csv, and beside it "
        "driver_classes.csv, driver_labels.csv, reclassification.csv, reclassification_drivers.csv and "
        "consistency_by_group.csv; then the figures.",
    )
    add_runs_option(p)
    p.add_argument("--out", default=DEFAULT_OUT, help=f"per-curve table (CSV, default: {DEFAULT_OUT})")
    p.add_argument("--figures-dir", default=DEFAULT_FIGURES, help=f"where the figures go (default: {DEFAULT_FIGURES})")
    p.add_argument("--no-figures", action="store_true", help="write the tables only")
    p.add_argument("--recompute", action="store_true",
                   help="classify every run and redraw every figure (default: keep the rows of runs whose content "
                   "and parameters are unchanged, and figures whose data are unchanged)")
    p.set_defaults(handler=handle)


def handle(args, params) -> int:
    from pipeline.classify.stage import run

    return run(params, paths(args), figures=not args.no_figures, recompute=args.recompute)


def paths(args):
    """The stage's :class:`~pipeline.classify.stage.Paths` from the parsed options."""
    from pipeline.classify.stage import Paths

    return Paths(runs=args.runs, out=args.out, figures_dir=args.figures_dir)
