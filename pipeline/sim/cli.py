"""``hsc simulate``: the thesis's 18-scenario offline simulation grid (METHOD.md section 10)."""

from __future__ import annotations

def register(subparsers) -> None:
    p = subparsers.add_parser(
        "simulate",
        help="offline simulation: driver model x HCR x feedforward gain, conflict per scenario",
        description="Simulate every driver tuning with the FDCA controller tracking every HCR (the driver-alone "
        "run of each tuning) at each K_LoHS of sim.grid_k_lohs on one curve; write "
        "tables/simulation_conflicts.csv and, in figures/simulation/, every scenario as small multiples and the "
        "conflict heat maps (figures.formats; kept while their data are unchanged).",
    )
    p.add_argument("--out-dir", default="reports", help="folder receiving tables/ and figures/ (default: reports)")
    p.add_argument("--no-figures", action="store_true", help="write only the table")
    p.add_argument("--recompute", action="store_true", help="redraw the figures even when their data are unchanged")
    p.set_defaults(handler=handle)


def handle(args, params) -> int:
    from pipeline.sim.stage import run

    return run(params, paths(args), figures=not args.no_figures, recompute=args.recompute)


def paths(args):
    """The stage's :class:`~pipeline.sim.stage.Paths` from the parsed options."""
    from pipeline.sim.stage import Paths

    return Paths(out_dir=args.out_dir)
