"""The report stage's entry: reports/index.html, reports/metrics.json and reports/plots/.

``hsc report`` (:mod:`pipeline.report.cli`), ``hsc run`` and the tests call :func:`run`; the page
is :func:`pipeline.report.build.build_report`'s, the verdicts
:func:`pipeline.report.hypotheses.evaluate_hypotheses`' and the DVC metrics and plots files
:func:`pipeline.report.metrics.write_metrics_and_plots`'.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from pipeline.workflow.paths import REPORTS


@dataclass(frozen=True)
class Paths:
    """Where the report stage reads and writes.

    Attributes
    ----------
    out : str
        The page, relative to ``root``.
    root : str
        The project folder the tables and figures are read from.
    """

    out: str = f"{REPORTS}/index.html"
    root: str = "."


def run(params, paths: Paths = Paths()) -> int:
    """Evaluate the hypotheses once, write the page and the DVC metrics and plots files.

    Parameters
    ----------
    params : pipeline.config.Params
        The validated parameters (every section: the report lists them).
    paths : Paths
        Output page and project folder.

    Returns
    -------
    int
        Exit status, 0.
    """
    from pipeline.io import write_text
    from pipeline.report.build import build_report
    from pipeline.report.hypotheses import evaluate_hypotheses
    from pipeline.report.metrics import write_metrics_and_plots

    root = Path(paths.root)
    out = root / paths.out
    verdicts = evaluate_hypotheses(params.report.hypotheses, root, params.design)  # once, for both outputs
    text = build_report(root, params, out, verdicts)
    write_text(text, out)
    write_metrics_and_plots(root, params, verdicts)  # reports/metrics.json and reports/plots/ (DVC metrics and plots)
    print(f"wrote {out} ({len(text) / 1e6:.1f} MB)")
    return 0
