"""``hsc report``."""

from __future__ import annotations


def register(sub) -> None:
    p = sub.add_parser("report", help="assemble reports/index.html from the tables and figures")
    p.add_argument("--out", default="reports/index.html")
    p.add_argument("--root", default=".", help="project folder (default: current)")
    p.set_defaults(handler=_report)


def _report(args, params) -> int:
    from pathlib import Path

    from pipeline.io import write_text
    from pipeline.report.build import build_report
    from pipeline.report.hypotheses import evaluate_hypotheses
    from pipeline.report.metrics import write_metrics_and_plots

    root = Path(args.root)
    out = root / args.out
    verdicts = evaluate_hypotheses(params.report.hypotheses, root, params.design)  # once, for both outputs
    text = build_report(root, params, out, verdicts)
    write_text(text, out)
    write_metrics_and_plots(root, params, verdicts)  # reports/metrics.json and reports/plots/ (DVC metrics and plots)
    print(f"wrote {out} ({len(text) / 1e6:.1f} MB)")
    return 0
