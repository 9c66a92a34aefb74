"""``hsc anova``: mixed ANOVA (afex Type III) of any long-format CSV, with post-hoc tables.

Only argparse is imported at start-up; pandas and the statistics are imported by the handler, and
the statistics use ``scipy.special`` rather than ``scipy.stats`` (see docs/statistics.md, speed).
"""

from __future__ import annotations

import sys
from pathlib import Path


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "anova",
        help="mixed ANOVA (Type III, as R afex::aov_ez) with sphericity corrections and pairwise comparisons",
        description="Mixed ANOVA of a long-format CSV (one row per subject and within cell): "
        "any number of within factors, at most one between factor. Writes one row per effect "
        "with F, p, effect sizes, Mauchly's test, Greenhouse-Geisser / Huynh-Feldt corrections and "
        "the APA text; optionally pairwise comparisons and marginal means as R emmeans "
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
    p.add_argument("--pairwise", action="append", default=[], metavar="SPEC",
                   help="pairwise comparisons of A's levels (SPEC 'A') or at each level of B ('A|B'); "
                   "repeatable; writes OUT_pairwise.csv and OUT_emmeans.csv beside --out")
    p.add_argument("--padjust", choices=["holm", "bonferroni", "none"], default="holm",
                   help="p-value adjustment of the pairwise comparisons, per SPEC and by level (default holm)")
    p.add_argument("--where", action="append", default=[], metavar="COL=VALUE",
                   help="keep only rows where COL equals VALUE (numerically where both are numbers); "
                   "repeatable: several values of one column are alternatives, several columns all apply")
    p.add_argument("--by", default=None, metavar="A,B",
                   help="one analysis per combination of these columns, into the same files, whose first "
                   "columns they become")
    p.set_defaults(handler=handle)


def _split_names(text: str | None) -> list[str]:
    return [name.strip() for name in (text or "").split(",") if name.strip()]


def read_long_table(path: str | Path, columns: list[str], text_columns: list[str] = ()):
    """Read a CSV and check that it has ``columns``; errors name the file and the column.

    ``text_columns`` are read as text, so that levels keep the spelling of the file (``0.50``).
    """
    import pandas as pd

    from pipeline.errors import PipelineError

    path = Path(path)
    if not path.is_file():
        raise PipelineError("file not found", file=path)
    try:
        table = pd.read_csv(path, dtype={c: str for c in text_columns}, keep_default_na=True)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as err:
        raise PipelineError(f"not a readable CSV table ({err})", file=path) from None
    for column in columns:
        if column not in table.columns:
            raise PipelineError(f"column not found; the file has: {', '.join(map(str, table.columns))}",
                                file=path, column=column)
    return table


def parse_where(conditions: list[str]) -> dict[str, list[str]]:
    """``["phase=curve", "ff=0.5", "ff=0.92"]`` -> ``{"phase": ["curve"], "ff": ["0.5", "0.92"]}``."""
    from pipeline.errors import PipelineError

    parsed: dict[str, list[str]] = {}
    for condition in conditions:
        column, sep, value = condition.partition("=")
        if not sep or not column.strip():
            raise PipelineError(f"--where {condition!r} is not COL=VALUE", hint="e.g. --where phase=curve")
        parsed.setdefault(column.strip(), []).append(value.strip())
    return parsed


def filter_rows(table, where: dict[str, list[str]], path=None):
    """Rows of ``table`` matching every column of ``where`` (any of its values); numeric where both parse."""
    import numpy as np
    import pandas as pd

    from pipeline.errors import PipelineError

    keep = np.ones(len(table), dtype=bool)
    for column, values in where.items():
        text = table[column].astype(str).str.strip()
        numbers = pd.to_numeric(table[column], errors="coerce").to_numpy(float)
        match = np.zeros(len(table), dtype=bool)
        for value in values:
            number = pd.to_numeric(pd.Series([value]), errors="coerce").iloc[0]
            if np.isfinite(number):
                match |= np.isclose(numbers, number, rtol=1e-9, atol=1e-12) | (text == value).to_numpy()
            else:
                match |= (text == value).to_numpy()
        if not match.any():
            seen = ", ".join(map(str, pd.unique(table[column])[:10]))
            raise PipelineError(f"--where {column}={'|'.join(values)} matches no row (values: {seen})",
                                file=path, column=column)
        keep &= match
    if not keep.any():
        raise PipelineError("the --where conditions together match no row", file=path)
    return table.loc[keep].reset_index(drop=True)


def order_levels(column, declared=None):
    """Level order of a factor column: ``declared`` first (params ``design``, compared with
    :func:`pipeline.experiment.same_level`), then numeric order if every level is a number, else
    order of first appearance. Returns a categorical column with the file's spelling of the levels."""
    import pandas as pd

    from pipeline.experiment import _as_number, same_level

    present = list(pd.unique(column.dropna()))
    ordered = []
    for level in declared or []:
        ordered += [v for v in present if v not in ordered and same_level(level, v)]
    rest = [v for v in present if v not in ordered]
    numbers = [_as_number(v) for v in rest]
    if rest and all(n is not None for n in numbers):
        rest = [v for _, v in sorted(zip(numbers, rest), key=lambda pair: pair[0])]
    return pd.Categorical(column, categories=ordered + rest)


def run_anova(data_path, out_path, cfg, *, dv: str, subject: str, within: list[str], between: str | None = None,
              correction: str | None = None, alpha: float | None = None, normality_out=None,
              pairwise: list[str] = (), padjust: str = "holm", where: list[str] = (), by: list[str] = (),
              design=None):
    """Read ``data_path``, filter (``where``), analyse each ``by`` combination, then write the outputs.

    Every table is computed before anything is written, so a bad input leaves no output file.
    ``cfg`` is the ``stats`` section of params.yaml (default correction and alpha), ``design``
    its ``design`` section (level order of the declared factors). With ``pairwise`` specs, also
    writes ``<out>_pairwise.csv`` and ``<out>_emmeans.csv``. Returns the ANOVA table.
    """
    import pandas as pd

    from pipeline.errors import PipelineError
    from pipeline.io import write_csv
    from pipeline.stats.anova import mixed_anova
    from pipeline.stats.posthoc import parse_spec, posthoc

    by = list(by)
    factors = [*within, *([between] if between else [])]
    conditions = parse_where(list(where))
    overlap = sorted(set(by) & set(factors + [dv, subject]))
    if overlap:
        raise PipelineError(f"--by column(s) {overlap} are also dv, subject or factors of the ANOVA",
                            hint="analyse per level of a column that is not in the model")
    for spec in pairwise:
        parse_spec(spec, within, between)  # a bad spec fails before any computation
    table = read_long_table(data_path, [dv, subject, *factors, *by, *conditions],
                            text_columns=[subject, *factors, *by, *conditions])
    if conditions:
        table = filter_rows(table, conditions, data_path)
    correction = correction or cfg.correction
    alpha = cfg.alpha if alpha is None else alpha
    if not 0 < alpha < 1:
        raise PipelineError(f"--alpha must be between 0 and 1 (got {alpha})")
    declared = {}
    if design is not None:
        declared = {f: levels for f, levels in design.within.items()}
        declared["group"] = design.groups
    for column in [*factors, *by]:
        table[column] = order_levels(table[column], declared.get(column))

    anovas, normalities, pairs, means = [], [], [], []
    groups = table.groupby(by, sort=True, observed=True) if by else [((), table)]
    for key, subset in groups:
        key = key if isinstance(key, tuple) else (key,)
        label = dict(zip(by, key))
        where_text = ", ".join(f"{k}={v}" for k, v in label.items())
        try:
            anovas.append(_front(mixed_anova(subset, dv, subject, within, between, correction=correction,
                                             alpha=alpha), label))
            if normality_out:
                from pipeline.stats.normality import cell_normality  # statsmodels: only when asked

                normalities.append(_front(cell_normality(subset, dv, subject, within, between), label))
            if pairwise:
                pair_table, mean_table = posthoc(subset, dv, subject, within, between, pairwise, padjust)
                pairs.append(_front(pair_table, label))
                means.append(_front(mean_table, label))
        except PipelineError as err:
            if err.file is not None:
                raise
            message = f"{where_text}: {err.message}" if where_text else err.message
            row = err.row if not (by or conditions) else None  # row numbers refer to the filtered subset
            raise PipelineError(message, file=data_path, row=row, column=err.column, hint=err.hint) from None
    result = pd.concat(anovas, ignore_index=True)
    out_path = Path(out_path)
    write_csv(result, out_path)
    if normality_out:
        write_csv(pd.concat(normalities, ignore_index=True), normality_out)
    if pairwise:
        write_csv(pd.concat(pairs, ignore_index=True), posthoc_paths(out_path)[0])
        write_csv(pd.concat(means, ignore_index=True), posthoc_paths(out_path)[1])
    return result


def posthoc_paths(out_path: str | Path) -> tuple[Path, Path]:
    """``OUT.csv`` -> ``(OUT_pairwise.csv, OUT_emmeans.csv)`` beside it."""
    out_path = Path(out_path)
    return (out_path.with_name(f"{out_path.stem}_pairwise.csv"), out_path.with_name(f"{out_path.stem}_emmeans.csv"))


def _front(frame, label: dict):
    """``frame`` with the ``--by`` columns first."""
    for position, (column, value) in enumerate(label.items()):
        frame.insert(position, column, value)
    return frame


def handle(args, params) -> int:
    pairwise = [spec for spec in args.pairwise if spec.strip()]
    result = run_anova(args.data, args.out, params.stats, dv=args.dv, subject=args.subject,
                       within=_split_names(args.within), between=args.between, correction=args.correction,
                       alpha=args.alpha, normality_out=args.normality_out, pairwise=pairwise,
                       padjust=args.padjust, where=args.where, by=_split_names(args.by),
                       design=getattr(params, "design", None))
    corrected = int((result["correction"] != "none").sum())
    untestable = int((result["note"] != "").sum())
    print(f"hsc anova: {len(result)} effects of {args.dv} -> {args.out}"
          + (f" ({corrected} sphericity-corrected)" if corrected else "")
          + (f" ({untestable} not testable, see note)" if untestable else "")
          + (f"; pairwise -> {posthoc_paths(args.out)[0]}" if pairwise else "")
          + (f"; normality -> {args.normality_out}" if args.normality_out else ""), file=sys.stderr)
    return 0
