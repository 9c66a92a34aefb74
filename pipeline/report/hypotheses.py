"""Hypotheses as declared tests (``report.hypotheses``), decided from the tables on disk.

Each test of a hypothesis reads one table the pipeline wrote and comes out ``supported``,
``not supported`` or ``not evaluated`` (its table, or the rows it names, are not there), with
the evidence in APA style. A test's ``subset`` selects rows; where it leaves a key open (e.g. no
``direction``) every selected row must pass. A hypothesis combines its tests with ``all`` (every
test supported; any test not supported makes it not supported, else a test not evaluated makes
it not evaluated) or ``any`` (one supported test suffices; else not evaluated if one is, else
not supported). The kinds (docs/report.md):

* ``anova_effect``: the effect's applied p (GG/HF-corrected where ``correction`` says so) in
  ``reports/tables/objective_anova.csv`` is < alpha.
* ``contrast``: the row of ``level_a - level_b`` in the pairwise table (levels matched
  numerically where both parse as numbers; a reversed row is negated); ``greater``/``less``
  needs that sign and p_adj < alpha, ``significant`` only p_adj < alpha. A table without
  ``spec`` (subjective_wilcoxon.csv) is filtered on its ``factor`` column (the compared factor)
  and on the columns of the conditioning factors; without a ``group`` in the subset its rows
  of the pooled group ``all`` are read.
* ``equivalence``: two one-sided t-tests (TOST, Schuirmann 1987) on that row's estimate and SE
  with the row's df: t_lo = (d - lo) / SE, t_hi = (d - hi) / SE, p = max(P(T > t_lo),
  P(T < t_hi)); equivalent when p < alpha (the 1 - 2 alpha CI lies inside [lo, hi]).
* ``share``: the share (or count) of manual-session drivers whose ``label``
  (data/processed/driver_labels.csv) or per-direction ``dominant_class``
  (data/processed/driver_classes.csv) equals ``value``, compared strictly with ``threshold``.

Shortcuts (resolved from ``params.design`` before a test reads its table):

* levels: ``@optimal`` is the most optimal level of the reference factor
  (``design.roles.reference``) in a direction (:func:`optimal_levels`, from
  ``hcr_optimality.csv``); ``@others`` is every other level of the contrast's factor.
* factors: ``@reference`` and ``@gain`` stand for the factor of that role wherever a test names
  a factor (``contrast.factor``, a part of ``effect`` such as ``group:@gain``, a key of
  ``subset.at``), so that one declaration fits every lab's factor names.

A test that needs a role the design leaves null (``@optimal``, ``@reference`` or ``@gain``
without it) is not evaluated, with the evidence ``not tested: design.roles.<role> is null``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from pipeline.experiment import same_level
from pipeline.report.config import HypothesisConfig, HypothesisTestConfig

SUPPORTED, NOT_SUPPORTED, NOT_EVALUATED = "supported", "not supported", "not evaluated"


@dataclass
class TestResult:
    verdict: str
    evidence: str
    rows: list[str] = field(default_factory=list)  # one APA line per table row read


@dataclass
class HypothesisResult:
    id: str
    text: str
    verdict: str
    combine: str
    tests: list[tuple[HypothesisTestConfig, TestResult]]


# -- APA text ------------------------------------------------------------------------------------
def fmt_p(p: float) -> str:
    """p in APA style: 3 decimals without the leading zero, ``< .001`` below (``p = .028``)."""
    if p is None or not math.isfinite(p):
        return "p = n/a"
    if p < 0.001:
        return "p < .001"
    return "p = " + f"{p:.3f}".lstrip("0")


def fmt_df(df: float) -> str:
    """Integer df as integers, others to 2 decimals."""
    return f"{df:.0f}" if float(df).is_integer() else f"{df:.2f}"


def _unit(v: float) -> str:
    """A value bounded by 1 (eta squared) to 2 decimals without the leading zero."""
    return f"{v:.2f}".replace("0.", ".", 1) if abs(v) < 1 else f"{v:.2f}"


def applied_anova(row: dict) -> tuple[float, float, float]:
    """(df1, df2, p) as quoted for an ANOVA row: corrected where ``correction`` is gg or hf."""
    corr = str(row.get("correction", "none"))
    if corr == "gg":
        return row["df1_gg"] if "df1_gg" in row else row["eps_gg"] * row["df1"], \
            row["df2_gg"] if "df2_gg" in row else row["eps_gg"] * row["df2"], row["p_gg"]
    if corr == "hf":
        return row["eps_hf"] * row["df1"], row["eps_hf"] * row["df2"], row["p_hf"]
    return row["df1"], row["df2"], row["p"]


def apa_anova(row: dict) -> str:
    """APA text of an ANOVA row: its ``apa`` column when present, else from F, df, p, pes.

    Example: ``F(1.75, 52.51) = 62.94, p < .001, ηp² = .68`` (GG-corrected df where applied).
    """
    apa = row.get("apa")
    if isinstance(apa, str) and apa.strip():
        return apa
    if not math.isfinite(float(row.get("F", float("nan")))):
        return "not testable" + (f" ({row['note']})" if isinstance(row.get("note"), str) else "")
    df1, df2, p = applied_anova(row)
    text = f"F({fmt_df(df1)}, {fmt_df(df2)}) = {row['F']:.2f}, {fmt_p(p)}"
    if "pes" in row and math.isfinite(float(row["pes"])):
        text += f", ηp² = {_unit(row['pes'])}"
    return text


def tost(estimate: float, se: float, df: float, lo: float, hi: float) -> tuple[float, float, float]:
    """Two one-sided t-tests of equivalence of a contrast d with bounds [lo, hi]: (t_lo, t_hi, p).

    H0: d <= lo or d >= hi. t_lo = (d - lo) / se, p_lo = P(T_df > t_lo); t_hi = (d - hi) / se,
    p_hi = P(T_df < t_hi); p = max(p_lo, p_hi) (Schuirmann 1987; Lakens 2017). Example:
    ``tost(0.2, 0.1, 30, -0.5, 0.5)`` gives t_lo = 7, t_hi = -3, p = P(T_30 < -3) = 0.00268.
    """
    # the t distribution from scipy.special (stdtr: CDF of Student's t): scipy.stats costs
    # ~0.6 s to import, the report's whole start-up
    from scipy.special import stdtr

    t_lo = (estimate - lo) / se
    t_hi = (estimate - hi) / se
    p = max(float(stdtr(df, -t_lo)), float(stdtr(df, t_hi)))
    return t_lo, t_hi, p


# -- row selection -------------------------------------------------------------------------------
def _select(table: pd.DataFrame, test: HypothesisTestConfig) -> pd.DataFrame:
    rows = table[table["measure"].astype(str) == test.measure] if "measure" in table else table
    for key in ("direction", "phase"):
        value = getattr(test.subset, key)
        if value is not None and key in rows:
            rows = rows[rows[key].astype(str) == value]
    return rows


def _where(test: HypothesisTestConfig) -> dict[str, str]:
    return {k: v for k, v in (("direction", test.subset.direction), ("phase", test.subset.phase)) if v}


def _label(row: dict) -> str:
    """``left/curve: `` for a row of that direction and phase (empty for a table without them)."""
    label = "/".join(str(row[k]) for k in ("direction", "phase") if k in row and isinstance(row[k], str))
    return f"{label}: " if label else ""


def _by_wanted(test: HypothesisTestConfig) -> tuple[str, set[str]]:
    """Pairwise spec and `by` conditions (``factor|a,b`` and ``a=...``) a contrast test reads."""
    conditioning = dict(test.subset.at)
    if test.subset.group is not None and test.contrast.factor != "group":
        conditioning = {"group": test.subset.group, **conditioning}
    if not conditioning:
        return test.contrast.factor, set()
    return test.contrast.factor + "|" + ",".join(conditioning), {f"{k}={v}" for k, v in conditioning.items()}


def _by_matches(by: str, wanted: set[str]) -> bool:
    got = {part.strip() for part in str(by).split(",") if part.strip()} if isinstance(by, str) else set()
    if len(got) != len(wanted):
        return False
    pairs = [p.split("=", 1) for p in got]
    return all(any(k == wk and same_level(v, wv) for k, v in pairs)
               for wk, wv in (w.split("=", 1) for w in wanted))


OPTIMAL, OTHERS = "@optimal", "@others"
#: Factor shortcuts -> the role they stand for (``design.roles``).
ROLE_SHORTCUTS = {"@reference": "reference", "@gain": "gain"}
#: The group of a table's rows that pool every participant (subjective tables).
ALL_GROUPS = "all"


@dataclass
class Context:
    """What tests read besides their own table: the project folder and the design's levels."""

    root: Path
    levels: dict[str, list] = field(default_factory=dict)  # design.within (+ group: design.groups)
    roles: dict[str, str | None] = field(default_factory=dict)  # design.roles: reference, gain -> factor or None

    @property
    def tables(self) -> Path:
        return self.root / "reports/tables"


def not_tested(role: str) -> str:
    """The evidence of a test that needs ``role`` when the design leaves it null."""
    return f"not tested: design.roles.{role} is null"


def optimal_levels(ctx: Context) -> dict[str, str | None] | None:
    """Per direction, the reference-factor level that is most optimal on both criteria of hcr_optimality.csv.

    The reference factor is ``design.roles.reference`` (``ctx.roles``), whose levels are the
    table's column of that name (``hcr`` in the demo). Most optimal = the highest
    ``min_tlc_s`` and at the same time the lowest ``max_lat_acc_mps2`` among the levels of that
    direction (None when no level is best on both). Only the levels of the design count (when
    it is known), and a level with several references (Personalised: one per driver) counts
    with the median of each criterion. None when the table has not been computed, when there is
    no reference role, or when the table has no column of the reference factor.
    """
    factor = ctx.roles.get("reference")
    table = _read(ctx.tables / "hcr_optimality.csv")
    if table is None or factor is None or factor not in table:
        return None
    levels = ctx.levels.get(factor)
    if levels:
        table = table[[any(same_level(h, lv) for lv in levels) for h in table[factor]]]
    table = table.groupby(["direction", factor], as_index=False)[["min_tlc_s", "max_lat_acc_mps2"]].median()
    out = {}
    for direction, rows in table.groupby("direction"):
        best_tlc = rows.loc[rows["min_tlc_s"] == rows["min_tlc_s"].max(), factor].astype(str)
        best_acc = rows.loc[rows["max_lat_acc_mps2"] == rows["max_lat_acc_mps2"].min(), factor].astype(str)
        both = sorted(set(best_tlc) & set(best_acc))
        out[str(direction)] = both[0] if len(both) == 1 else None
    return out


def _optimal_unavailable(test: HypothesisTestConfig, ctx: Context) -> str | None:
    """Why ``@optimal`` cannot be read for ``test`` (no reference role, another factor, no table column), or None."""
    factor = ctx.roles.get("reference")
    if factor is None:
        return not_tested("reference")
    if test.contrast.factor != factor:
        return (f"@optimal stands for a level of the reference factor {factor} (design.roles.reference), "
                f"not of {test.contrast.factor}")
    table = _read(ctx.tables / "hcr_optimality.csv")
    if table is None:
        return f"hcr_optimality.csv (minimum TLC and maximum lateral acceleration per {factor} level) not computed"
    if factor not in table:
        return f"hcr_optimality.csv has no column {factor} (the reference factor)"
    return None


def resolve_shortcuts(test: HypothesisTestConfig, ctx: Context) -> HypothesisTestConfig | str:
    """``test`` with ``@reference`` / ``@gain`` replaced by the factors of those roles, or the
    :func:`not_tested` reason when a role it names (or ``@optimal``'s reference role) is null."""
    def factor(name: str) -> str | None:
        role = ROLE_SHORTCUTS.get(name)
        return name if role is None else ctx.roles.get(role)

    def missing(name: str) -> str | None:
        role = ROLE_SHORTCUTS.get(name)
        return role if role is not None and ctx.roles.get(role) is None else None

    names = list(test.subset.at)
    if test.effect:
        names += test.effect.split(":")
    if test.contrast is not None:
        names.append(test.contrast.factor)
    for name in names:
        role = missing(name)
        if role is not None:
            return not_tested(role)
    update = {}
    if test.effect and any(part in ROLE_SHORTCUTS for part in test.effect.split(":")):
        update["effect"] = ":".join(factor(part) for part in test.effect.split(":"))
    if test.contrast is not None and test.contrast.factor in ROLE_SHORTCUTS:
        update["contrast"] = test.contrast.model_copy(update={"factor": factor(test.contrast.factor)})
    if any(k in ROLE_SHORTCUTS for k in test.subset.at):
        update["subset"] = test.subset.model_copy(update={"at": {factor(k): v for k, v in test.subset.at.items()}})
    test = test.model_copy(update=update) if update else test
    if test.contrast is not None and OPTIMAL in (test.contrast.a, test.contrast.b) and ctx.roles.get("reference") is None:
        return not_tested("reference")
    return test


def _pairs(test: HypothesisTestConfig, ctx: Context, direction: str | None) -> list[tuple] | str:
    """The (a, b) level pairs a contrast test reads in ``direction``, or why there are none.

    ``@optimal`` is the most optimal level of the reference factor in that direction
    (:func:`optimal_levels`); ``@others`` is every other level of the factor in design order
    (each contrast must pass).
    """
    a, b = test.contrast.a, test.contrast.b
    if OPTIMAL in (a, b):
        why = _optimal_unavailable(test, ctx)
        if why is not None:
            return why
        optimal = optimal_levels(ctx) or {}
        if direction is None:  # a table without directions (questionnaires): the same level in every direction
            found = set(optimal.values())
            level = found.pop() if len(found) == 1 else None
            direction = "every direction"
        else:
            level = optimal.get(str(direction))
        if level is None:
            return (f"no {test.contrast.factor} level has both the highest minimum TLC and the lowest maximum lateral "
                    f"acceleration ({direction})")
        a, b = (level if a == OPTIMAL else a), (level if b == OPTIMAL else b)
    if OTHERS in (a, b):
        fixed = b if a == OTHERS else a
        others = [v for v in ctx.levels.get(test.contrast.factor, []) if not same_level(v, fixed)]
        if not others:
            return f"no levels of {test.contrast.factor} in design to compare {fixed} with"
        return [(o, b) if a == OTHERS else (a, o) for o in others]
    return [(a, b)]


def _pairwise_rows(table: pd.DataFrame, test: HypothesisTestConfig, ctx: Context) -> tuple[list[dict], list[str]]:
    """Rows of level a - level b (a reversed row negated) that the test reads, and why some are missing."""
    rows = _select(table, test)
    spec, wanted = _by_wanted(test)
    if "spec" in rows:
        spec_ok = rows["spec"].astype(str).str.replace(" ", "") == spec
        if not spec_ok.any() and "|" in spec:  # the same conditioning factors in another order
            head, rest = spec.split("|")
            spec_ok = rows["spec"].astype(str).map(lambda s: "|" in s and s.split("|")[0] == head
                                                      and set(s.split("|")[1].split(",")) == set(rest.split(",")))
        rows = rows[spec_ok]
    else:  # a table with one column per conditioning factor (e.g. group, ff) instead of spec/by
        if "factor" in rows:  # a table of several compared factors (subjective_wilcoxon.csv)
            rows = rows[rows["factor"].astype(str) == test.contrast.factor]
        conditioning = dict(test.subset.at)
        if test.subset.group is not None and test.contrast.factor != "group":
            conditioning["group"] = test.subset.group
        elif test.contrast.factor != "group" and "group" in rows and (rows["group"].astype(str) == ALL_GROUPS).any():
            conditioning["group"] = ALL_GROUPS  # no group named: the pooled sample, as a main comparison
        for key, value in conditioning.items():
            if key in rows:
                rows = rows[[same_level(v, value) for v in rows[key]]]
    if "by" in rows:
        rows = rows[[_by_matches(v, wanted) for v in rows["by"]]]
    directions = [test.subset.direction] if test.subset.direction else (
        sorted(rows["direction"].astype(str).unique()) if "direction" in rows else [None])
    out, missing = [], []
    for direction in directions:
        in_direction = rows if direction is None else rows[rows["direction"].astype(str) == direction]
        pairs = _pairs(test, ctx, direction)
        if isinstance(pairs, str):
            missing.append(pairs)
            continue
        for a, b in pairs:
            found = False
            for r in in_direction.to_dict("records"):
                if same_level(r["level_a"], a) and same_level(r["level_b"], b):
                    out.append(r)
                    found = True
                elif same_level(r["level_a"], b) and same_level(r["level_b"], a):
                    flipped = dict(r, level_a=r["level_b"], level_b=r["level_a"], estimate=0.0 - r["estimate"])  # 0 - 0 is 0, not -0
                    if "t" in r:
                        flipped["t"] = -r["t"]
                    out.append(flipped)
                    found = True
            if not found:
                missing.append(f"no row {a} - {b}" + (f" ({direction})" if direction else ""))
    return out, missing


def _read(path: Path, **kwargs) -> pd.DataFrame | None:
    return pd.read_csv(path, **kwargs) if path.exists() else None


# -- the four kinds -----------------------------------------------------------------------------
def _anova_effect(test: HypothesisTestConfig, ctx: Context) -> TestResult:
    path = ctx.tables / "objective_anova.csv"
    anova = _read(path)
    if anova is None:
        return TestResult(NOT_EVALUATED, f"{path.name} not computed")
    rows = _select(anova, test)
    rows = rows[rows["effect"].astype(str) == test.effect].to_dict("records")
    if not rows:
        return TestResult(NOT_EVALUATED, f"no {test.effect} effect of {test.measure} {_where(test) or ''} in {path.name}")
    lines, ok, testable = [], [], []
    for r in rows:
        _, _, p = applied_anova(r)
        testable.append(p is not None and math.isfinite(p))
        ok.append(bool(testable[-1] and p < test.alpha))
        lines.append(f"{_label(r)}{apa_anova(r)}")
    if any(t and not o for t, o in zip(testable, ok)):
        verdict = NOT_SUPPORTED
    else:
        verdict = SUPPORTED if all(testable) else NOT_EVALUATED
    return TestResult(verdict, f"{test.effect} on {test.measure}: " + "; ".join(lines), lines)


def _contrast_line(r: dict) -> str:
    p = r.get("p_adj", r["p"])
    text = f"{_label(r)}{r['level_a']} - {r['level_b']} = {r['estimate']:.3g}"
    if "se" in r:
        text += f" (SE {r['se']:.3g})"
    if "t" in r and "df" in r:
        text += f", t({fmt_df(r['df'])}) = {r['t']:.2f}"
    return f"{text}, {fmt_p(p)}" + (" (adjusted)" if "p_adj" in r else "")


def _decide(ok: list[bool], missing: list[str]) -> str:
    if not all(ok):
        return NOT_SUPPORTED
    return NOT_EVALUATED if missing or not ok else SUPPORTED


REQUIRED = {"contrast": ["level_a", "level_b", "estimate", "p"],
            "equivalence": ["level_a", "level_b", "estimate", "se", "df"]}


def _pairwise_table(test: HypothesisTestConfig, ctx: Context) -> tuple[pd.DataFrame | None, str]:
    path = ctx.tables / f"{test.table}.csv"
    table = _read(path)
    if table is None:
        return None, f"{path.name} not computed"
    missing = [c for c in REQUIRED[test.kind] if c not in table]
    if missing:
        return None, f"{path.name} has no column(s) {', '.join(missing)} (a {test.kind} test needs them)"
    return table, ""


def _contrast(test: HypothesisTestConfig, ctx: Context) -> TestResult:
    table, why = _pairwise_table(test, ctx)
    if table is None:
        return TestResult(NOT_EVALUATED, why)
    rows, missing = _pairwise_rows(table, test, ctx)
    c = test.contrast
    lines, ok = [], []
    for r in rows:
        p = r.get("p_adj", r["p"])
        significant = math.isfinite(p) and p < test.alpha
        sign_ok = {"greater": r["estimate"] > 0, "less": r["estimate"] < 0}.get(test.predicted, True)
        ok.append(bool(significant and sign_ok))
        lines.append(_contrast_line(r))
    what = {"greater": f"{c.a} > {c.b}", "less": f"{c.a} < {c.b}"}.get(test.predicted, f"{c.a} ≠ {c.b}")
    evidence = f"{test.measure}, {c.factor} {what}" + _scope(test) + ": " + "; ".join(lines + missing)
    return TestResult(_decide(ok, missing), evidence, lines)


def _scope(test: HypothesisTestConfig) -> str:
    parts = [f"{k} {v}" for k, v in (("group", test.subset.group), ("direction", test.subset.direction),
                                     ("phase", test.subset.phase)) if v]
    parts += [f"{k} = {v}" for k, v in test.subset.at.items()]
    return f" ({', '.join(parts)})" if parts else ""


def _equivalence(test: HypothesisTestConfig, ctx: Context) -> TestResult:
    from scipy.special import stdtrit  # inverse CDF of Student's t (see tost)

    table, why = _pairwise_table(test, ctx)
    if table is None:
        return TestResult(NOT_EVALUATED, why)
    rows, missing = _pairwise_rows(table, test, ctx)
    c = test.contrast
    lo, hi = test.bounds
    lines, ok = [], []
    level = round(100 * (1 - 2 * test.alpha))
    for r in rows:
        t_lo, t_hi, p = tost(r["estimate"], r["se"], r["df"], lo, hi)
        t_crit = float(stdtrit(r["df"], 1 - test.alpha))
        ci = (r["estimate"] - t_crit * r["se"], r["estimate"] + t_crit * r["se"])
        ok.append(bool(p < test.alpha))
        lines.append(f"{_label(r)}{r['level_a']} - {r['level_b']} = {r['estimate']:.3g}, {level} % CI "
                     f"[{ci[0]:.3g}, {ci[1]:.3g}]; TOST t({fmt_df(r['df'])}) = {t_lo:.2f}, {t_hi:.2f}, {fmt_p(p)}")
    evidence = (f"{test.measure}, {c.factor} {c.a} equivalent to {c.b} within [{lo:g}, {hi:g}]" + _scope(test)
                + ": " + "; ".join(lines + missing))
    return TestResult(_decide(ok, missing), evidence, lines)


def _share(test: HypothesisTestConfig, processed: Path) -> TestResult:
    name = "driver_labels.csv" if test.measure == "label" else "driver_classes.csv"
    table = _read(processed / name, dtype={"participant": str})
    if table is None:
        return TestResult(NOT_EVALUATED, f"{name} not computed")
    if test.subset.group is not None:
        if "group" not in table:
            labels = _read(processed / "driver_labels.csv", dtype={"participant": str})
            if labels is None or "group" not in labels:
                return TestResult(NOT_EVALUATED, f"no group column to select group {test.subset.group}")
            table = table.merge(labels[["participant", "group"]], on="participant", how="left")
        table = table[table["group"].astype(str) == test.subset.group]
    column = test.measure
    blocks = [("", table)]
    if column == "dominant_class":
        dirs = [test.subset.direction] if test.subset.direction else sorted(table["direction"].unique())
        blocks = [(d, table[table["direction"] == d]) for d in dirs]
    lines, ok = [], []
    for where, rows in blocks:
        values = rows[column].dropna()
        n = len(values)
        if n == 0:
            return TestResult(NOT_EVALUATED, f"no drivers in {name}" + (f" ({test.subset.group})" if test.subset.group else ""))
        hits = int(sum(same_level(v, test.value) for v in values))
        share = hits / n
        stat = share if test.statistic == "share" else hits
        if test.predicted == "most_frequent":
            counts = values.astype(str).value_counts()
            top = counts[counts == counts.max()].index
            is_top = any(same_level(v, test.value) for v in top)
            ok.append(bool(is_top and len(top) == 1 and share > test.threshold))
            others = ", ".join(f"{k} {v}" for k, v in counts.head(3).items())
            extra = f"; most frequent: {others}"
        else:
            ok.append(bool(stat > test.threshold if test.predicted == "greater" else stat < test.threshold))
            extra = ""
        prefix = f"{where}: " if where else ""
        lines.append(f"{prefix}{hits} of {n} drivers ({100 * share:.1f} %) {column} {test.value}{extra}")
    verdict = SUPPORTED if all(ok) else NOT_SUPPORTED
    comparator = {"greater": ">", "less": "<", "most_frequent": "most frequent and >"}[test.predicted]
    what = f"{test.statistic} {comparator} {test.threshold:g}"
    return TestResult(verdict, f"{what}: " + "; ".join(lines), lines)


def evaluate_test(test: HypothesisTestConfig, ctx: Context) -> TestResult:
    """Decide one test from the tables under ``ctx.root`` (reports/tables, data/processed), its
    shortcuts resolved first (:func:`resolve_shortcuts`; a null role: not evaluated, "not tested")."""
    resolved = resolve_shortcuts(test, ctx)
    if isinstance(resolved, str):
        return TestResult(NOT_EVALUATED, resolved)
    test = resolved
    if test.kind == "anova_effect":
        return _anova_effect(test, ctx)
    if test.kind == "contrast":
        return _contrast(test, ctx)
    if test.kind == "equivalence":
        return _equivalence(test, ctx)
    return _share(test, ctx.root / "data/processed")


def combine(verdicts: list[str], how: str) -> str:
    """The hypothesis's verdict from its tests' (see the module docstring)."""
    if how == "all":
        if NOT_SUPPORTED in verdicts:
            return NOT_SUPPORTED
        return NOT_EVALUATED if NOT_EVALUATED in verdicts else SUPPORTED
    if SUPPORTED in verdicts:
        return SUPPORTED
    return NOT_EVALUATED if NOT_EVALUATED in verdicts else NOT_SUPPORTED


def evaluate_hypotheses(hypotheses: list[HypothesisConfig], root: Path, design=None) -> list[HypothesisResult]:
    """Each declared hypothesis with its tests' results and its combined verdict.

    ``design`` (params.design) gives the levels that ``@others`` stands for and the roles that
    ``@optimal``, ``@reference`` and ``@gain`` need (None: no levels, no roles).
    """
    levels, roles = {}, {}
    if design is not None:
        levels = {k: list(v) for k, v in design.within.items()} | {"group": list(design.groups)}
        roles = {"reference": design.roles.reference, "gain": design.roles.gain}
    ctx = Context(Path(root), levels, roles)
    out = []
    for h in hypotheses:
        results = [(t, evaluate_test(t, ctx)) for t in h.tests]
        out.append(HypothesisResult(h.id, h.text, combine([r.verdict for _, r in results], h.combine), h.combine, results))
    return out
