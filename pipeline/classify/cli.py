"""``hsc classify``: the 7-class classification of every curve, driver classes and labels."""

from __future__ import annotations

import sys

from pipeline.cli import add_runs_option, runs_folder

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
    from pipeline.classify.tables import run_classify
    from pipeline.road.geometry import road_from_config

    runs_dir = runs_folder(args, params)
    tables = run_classify(runs_dir, args.out, params.classify, params.segment, road_from_config(params.road, params.ingest.frame), params.road,
                          reuse=not args.recompute, day2_runs=params.metrics.day2_runs, design=params.design)
    curves = tables["curves"]
    reasons = curves.loc[curves["class"] == 0, "reason"].value_counts()
    print(f"hsc classify: {len(curves)} curves of {curves['run_id'].nunique()} runs -> {args.out}; "
          f"{len(tables['driver_labels'])} drivers labelled"
          + (f"; unclassified: {', '.join(f'{n} {r}' for r, n in reasons.items())}" if len(reasons) else ""),
          file=sys.stderr)
    for note in tables["notes"]:
        print(f"hsc classify: {note}", file=sys.stderr)
    if not args.no_figures:
        from pipeline.classify.figures import write_figures

        synthetic = bool(curves["synthetic"].astype(bool).any()) if len(curves) else False
        files = write_figures(tables, args.figures_dir, synthetic, force=args.recompute, cfg=params.figures,
                              design=params.design)
        print(f"hsc classify: {len(files)} figure files -> {args.figures_dir}", file=sys.stderr)
    return 0
