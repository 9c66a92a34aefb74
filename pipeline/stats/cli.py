"""``hsc anova``: mixed ANOVA (afex Type III) of any long-format CSV, plus per-cell normality."""

from __future__ import annotations

import sys
from pathlib import Path


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "anova",
        help="mixed ANOVA (Type III, as R afex::aov_ez) with sphericity corrections",
        description="Mixed ANOVA of a long-format CSV (one row per subject and within cell): "
        "any number of within factors, at most one between factor. Writes one row per effect "
        "with F, p, effect sizes, Mauchly's test and Greenhouse-Geisser / Huynh-Feldt corrections "
        "(docs/statistics.md).",
    )
    p.add_argument("data", help="long-format CSV")
    p.add_argument("--dv", required=True, help="column of the dependent variable")
    p.add_argument("--subject", required=True, help="column identifying subjects")
    p.add_argument("--within", required=True,
                   help="within-subject factor column(s), comma-separated (e.g. hcr,ff)")
    p.add_argument("--between", default=None, help="between-subject factor column (optional)")
    p.add_argument("--correction", choices=["auto", "none", "gg", "hf"], default=None,
                   help="sphericity correction reported as applied (default: stats.correction)")
    p.add_argument("--alpha", type=float, default=None,
                   help="Mauchly level for --correction auto (default: stats.alpha)")
    p.add_argument("--out", required=True, help="ANOVA table (CSV)")
    p.add_argument("--normality-out", default=None, help="per-cell normality table (CSV, optional)")
    p.set_defaults(handler=handle)


def read_long_table(path: str | Path, columns: list[str]):
    """Read a CSV and check that it has ``columns``; errors name the file and the column."""
    import pandas as pd

    from pipeline.errors import PipelineError

    path = Path(path)
    if not path.is_file():
        raise PipelineError("file not found", file=path)
    try:
        table = pd.read_csv(path)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as err:
        raise PipelineError(f"not a readable CSV table ({err})", file=path) from None
    for column in columns:
        if column not in table.columns:
            raise PipelineError(f"column not found; the file has: {', '.join(map(str, table.columns))}",
                                file=path, column=column)
    return table


def run_anova(data_path, out_path, cfg, *, dv: str, subject: str, within: list[str], between: str | None = None,
              correction: str | None = None, alpha: float | None = None, normality_out=None):
    """Read ``data_path``, compute the ANOVA (and normality table), then write the outputs.

    Both tables are computed before anything is written, so a bad input leaves no output file.
    ``cfg`` is the ``stats`` section of params.yaml (default correction and alpha).
    """
    from pipeline.errors import PipelineError
    from pipeline.io import write_csv
    from pipeline.stats.anova import mixed_anova
    from pipeline.stats.normality import cell_normality

    table = read_long_table(data_path, [dv, subject, *within, *([between] if between else [])])
    correction = correction or cfg.correction
    alpha = cfg.alpha if alpha is None else alpha
    if not 0 < alpha < 1:
        raise PipelineError(f"--alpha must be between 0 and 1 (got {alpha})")
    try:
        result = mixed_anova(table, dv, subject, within, between, correction=correction, alpha=alpha)
        normality = cell_normality(table, dv, subject, within, between) if normality_out else None
    except PipelineError as err:
        if err.file is not None:
            raise
        raise PipelineError(err.message, file=data_path, row=err.row, column=err.column, hint=err.hint) from None
    write_csv(result, out_path)
    if normality is not None:
        write_csv(normality, normality_out)
    return result


def handle(args, params) -> int:
    within = [name.strip() for name in args.within.split(",") if name.strip()]
    result = run_anova(args.data, args.out, params.stats, dv=args.dv, subject=args.subject, within=within,
                       between=args.between, correction=args.correction, alpha=args.alpha,
                       normality_out=args.normality_out)
    corrected = int((result["correction"] != "none").sum())
    print(f"hsc anova: {len(result)} effects of {args.dv} -> {args.out}"
          + (f" ({corrected} sphericity-corrected)" if corrected else "")
          + (f"; normality -> {args.normality_out}" if args.normality_out else ""), file=sys.stderr)
    return 0
