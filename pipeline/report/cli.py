"""``hsc report``."""

from __future__ import annotations

def register(sub) -> None:
    p = sub.add_parser("report", help="assemble reports/index.html from the tables and figures")
    p.add_argument("--out", default="reports/index.html")
    p.add_argument("--root", default=".", help="project folder (default: current)")
    p.set_defaults(handler=_report)


def _report(args, params) -> int:
    from pipeline.report.stage import run

    return run(params, paths(args))


def paths(args):
    """The stage's :class:`~pipeline.report.stage.Paths` from the parsed options."""
    from pipeline.report.stage import Paths

    return Paths(out=args.out, root=args.root)
