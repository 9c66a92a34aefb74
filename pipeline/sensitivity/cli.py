"""``hsc sensitivity``: the headline quantities under each alternative analysis reading."""

from __future__ import annotations

from pipeline.cli import add_runs_option

DEFAULT_OUT = "reports/tables/sensitivity.csv"
DEFAULT_FIGURES = "reports/figures/sensitivity"


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "sensitivity",
        help="headline quantities recomputed under each alternative analysis reading (sensitivity.readings)",
        description="Recompute the headline quantities (class shares, consistency, conflict per condition, the gain "
        "change (design.roles.gain), the ANOVA main effects) under the defaults and under each reading of sensitivity.readings, one "
        "option changed at a time, and write the table (--out) and its figure (--figures-dir).",
    )
    add_runs_option(p)
    p.add_argument("--out", default=DEFAULT_OUT, help=f"the table (CSV, default: {DEFAULT_OUT})")
    p.add_argument("--figures-dir", default=DEFAULT_FIGURES, help=f"where the figure goes (default: {DEFAULT_FIGURES})")
    p.add_argument("--processed", default="data/processed",
                   help="folder of the classify and metrics stages' tables, reused as caches (default: data/processed)")
    p.add_argument("--workers", type=int, default=None, help="parallel processes (default: sensitivity.workers)")
    p.add_argument("--recompute", action="store_true", help="recompute every run of every reading and redraw the figure")
    p.set_defaults(handler=handle)


def handle(args, params) -> int:
    from pipeline.sensitivity.stage import run

    return run(params, paths(args), workers=args.workers, recompute=args.recompute)


def paths(args):
    """The stage's :class:`~pipeline.sensitivity.stage.Paths` from the parsed options."""
    from pipeline.sensitivity.stage import Paths

    return Paths(runs=args.runs, out=args.out, figures_dir=args.figures_dir, processed=args.processed)
