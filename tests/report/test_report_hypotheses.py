"""Hypotheses as declared tests: verdicts on small hand-made tables with known answers."""

import math

import pandas as pd
import pytest

from pipeline.config import parse_params
from pipeline.errors import PipelineError
from pipeline.report.hypotheses import (NOT_EVALUATED, NOT_SUPPORTED, SUPPORTED, apa_anova, combine,
                                        evaluate_hypotheses, tost)

#: the demo's roles on the default design (whose roles are null)
ROLES = {"reference": "hcr", "gain": "ff"}
DESIGN = parse_params({"design": {"roles": ROLES}}).design


def _params(hypotheses, design=None):
    return parse_params({"report": {"hypotheses": hypotheses}, "design": design or {"roles": ROLES}})


def _verdicts(root, hypotheses, design=None):
    params = _params(hypotheses, design)
    return [(h.verdict, [r.verdict for _, r in h.tests])
            for h in evaluate_hypotheses(params.report.hypotheses, root, params.design)]


def _evidence(root, hypotheses, design=None):
    params = _params(hypotheses, design)
    return [[r.evidence for _, r in h.tests] for h in evaluate_hypotheses(params.report.hypotheses, root, params.design)]


def _anova(root, p_left=0.001, p_gg_right=0.001):
    rows = []
    for direction, p, p_gg, corr in (("left", p_left, p_left, "none"), ("right", 0.001, p_gg_right, "gg")):
        rows.append(dict(measure="conflict_time_pct", direction=direction, phase="curve", effect="hcr", F=10.0,
                         df1=3, df2=90, p=p, pes=0.25, eps_gg=0.6, df1_gg=1.8, df2_gg=54.0, p_gg=p_gg,
                         eps_hf=0.7, p_hf=p_gg, correction=corr))
    (root / "reports/tables").mkdir(parents=True, exist_ok=True)
    pd.DataFrame(rows).to_csv(root / "reports/tables/objective_anova.csv", index=False)


ANOVA_H = [{"id": "H1", "text": "HCR matters", "tests": [
    {"kind": "anova_effect", "measure": "conflict_time_pct", "effect": "hcr", "subset": {"phase": "curve"}}]}]


def test_anova_effect_uses_the_applied_p(tmp_path):
    assert _verdicts(tmp_path, ANOVA_H) == [(NOT_EVALUATED, [NOT_EVALUATED])]  # no table yet
    _anova(tmp_path)
    assert _verdicts(tmp_path, ANOVA_H) == [(SUPPORTED, [SUPPORTED])]
    # right: uncorrected p = .001 but the GG-corrected p (the one that applies) is .2
    _anova(tmp_path, p_gg_right=0.2)
    assert _verdicts(tmp_path, ANOVA_H) == [(NOT_SUPPORTED, [NOT_SUPPORTED])]
    # restricting the subset to left drops the failing row
    left = [dict(ANOVA_H[0], tests=[dict(ANOVA_H[0]["tests"][0], subset={"phase": "curve", "direction": "left"})])]
    assert _verdicts(tmp_path, left) == [(SUPPORTED, [SUPPORTED])]


def _pairwise(root, rows):
    (root / "reports/tables").mkdir(parents=True, exist_ok=True)
    cols = ["measure", "direction", "phase", "spec", "by", "level_a", "level_b", "estimate", "se", "df", "t", "p", "p_adj"]
    pd.DataFrame(rows, columns=cols).to_csv(root / "reports/tables/objective_pairwise.csv", index=False)


def _row(a, b, est, p_adj, spec="hcr", by="", direction="left", se=1.0, df=30):
    return ["conflict_time_pct", direction, "curve", spec, by, a, b, est, se, df, est / se, p_adj / 2, p_adj]


def _contrast(a, b, predicted, **extra):
    return [{"id": "H", "text": "t", "tests": [{"kind": "contrast", "measure": "conflict_time_pct",
                                               "contrast": {"factor": extra.pop("factor", "hcr"), "a": a, "b": b},
                                               "predicted": predicted, **extra}]}]


def test_contrast_sign_reversal_and_adjusted_p(tmp_path):
    _pairwise(tmp_path, [_row("R4L4", "Personalised", 3.0, 0.01), _row("R4L4", "R2L1", 1.0, 0.04)])
    assert _verdicts(tmp_path, _contrast("Personalised", "R4L4", "less"))[0][0] == SUPPORTED  # reversed row negated
    assert _verdicts(tmp_path, _contrast("Personalised", "R4L4", "greater"))[0][0] == NOT_SUPPORTED
    assert _verdicts(tmp_path, _contrast("R4L4", "R2L1", "greater"))[0][0] == SUPPORTED
    assert _verdicts(tmp_path, _contrast("R4L4", "R2L1", "greater", alpha=0.03))[0][0] == NOT_SUPPORTED  # p_adj .04
    assert _verdicts(tmp_path, _contrast("R4L4", "R3L5", "greater"))[0][0] == NOT_EVALUATED  # no such row
    # @others = every other design level: R3L5 is missing -> not evaluated, unless one present row fails
    assert _verdicts(tmp_path, _contrast("R4L4", "@others", "greater"))[0][0] == NOT_EVALUATED
    assert _verdicts(tmp_path, _contrast("R4L4", "@others", "less"))[0][0] == NOT_SUPPORTED


def test_contrast_at_a_level_of_another_factor_matches_numerically(tmp_path):
    _pairwise(tmp_path, [_row("R4L4", "R2L1", 2.0, 0.01, spec="hcr|ff", by="ff=0.92"),
                         _row("R4L4", "R2L1", -2.0, 0.01, spec="hcr|ff", by="ff=0.5"),
                         _row("0.92", "0.5", -4.0, 0.001, spec="ff")])
    assert _verdicts(tmp_path, _contrast("R4L4", "R2L1", "greater", subset={"at": {"ff": 0.92}}))[0][0] == SUPPORTED
    assert _verdicts(tmp_path, _contrast("R4L4", "R2L1", "greater", subset={"at": {"ff": "0.50"}}))[0][0] == NOT_SUPPORTED
    assert _verdicts(tmp_path, _contrast(0.92, 0.5, "less", factor="ff"))[0][0] == SUPPORTED


def _t_cdf_by_quadrature(x, df, n=200_000):
    """P(T_df < x) for x < 0 by the midpoint rule on the Student density (not scipy)."""
    c = math.gamma((df + 1) / 2) / (math.sqrt(df * math.pi) * math.gamma(df / 2))
    lo = -200.0
    h = (x - lo) / n
    return sum(c * (1 + ((lo + (i + 0.5) * h) ** 2) / df) ** (-(df + 1) / 2) for i in range(n)) * h


def test_tost_against_a_hand_computation():
    t_lo, t_hi, p = tost(0.2, 0.1, 30, -0.5, 0.5)
    assert t_lo == pytest.approx(7.0) and t_hi == pytest.approx(-3.0)
    # p = max(P(T > 7), P(T < -3)) = P(T_30 < -3)
    assert p == pytest.approx(_t_cdf_by_quadrature(-3.0, 30), rel=1e-5)
    assert 0.0026 < p < 0.0028
    # asymmetric: the lower bound is the binding one
    _, _, p2 = tost(-0.1, 0.2, 12, -0.4, 1.0)  # t_lo = 1.5, t_hi = -5.5
    assert p2 == pytest.approx(_t_cdf_by_quadrature(-1.5, 12), rel=1e-5)


def test_equivalence_verdicts(tmp_path):
    _pairwise(tmp_path, [_row("R3L5", "Personalised", 0.2, 0.5, se=0.1, df=30),
                         _row("R3L5", "Personalised", 0.2, 0.5, se=0.1, df=30, direction="right")])
    eq = lambda lo, hi: [{"id": "H", "text": "t", "tests": [{"kind": "equivalence", "measure": "conflict_time_pct",
                                                             "contrast": {"factor": "hcr", "a": "R3L5", "b": "Personalised"},
                                                             "bounds": [lo, hi]}]}]
    assert _verdicts(tmp_path, eq(-0.5, 0.5))[0][0] == SUPPORTED  # p = .0027
    assert _verdicts(tmp_path, eq(-0.3, 0.3))[0][0] == NOT_SUPPORTED  # t_hi = -1, p = .16


def test_optimal_level_comes_from_hcr_optimality(tmp_path):
    _pairwise(tmp_path, [_row("R2L1", o, -2.0, 0.01) for o in ("R4L4", "R3L5", "Personalised")])
    h = _contrast("@optimal", "@others", "less", subset={"direction": "left"})
    assert _verdicts(tmp_path, h)[0][0] == NOT_EVALUATED  # no optimality table
    opt = pd.DataFrame({"hcr": ["R4L4", "R3L5", "R2L1", "Personalised"], "direction": "left",
                        "min_tlc_s": [1.0, 1.5, 2.5, 2.0], "max_lat_acc_mps2": [3.0, 2.8, 2.1, 2.4]})
    opt.to_csv(tmp_path / "reports/tables/hcr_optimality.csv", index=False)
    assert _verdicts(tmp_path, h)[0][0] == SUPPORTED
    # no HCR best on both criteria -> not evaluated
    opt.assign(max_lat_acc_mps2=[3.0, 2.0, 2.1, 2.4]).to_csv(tmp_path / "reports/tables/hcr_optimality.csv", index=False)
    assert _verdicts(tmp_path, h)[0][0] == NOT_EVALUATED


def test_share_of_labels(tmp_path):
    (tmp_path / "data/processed").mkdir(parents=True)
    labels = ["R3L5"] * 4 + ["R2L1"] * 3 + ["R2L2"] * 3
    pd.DataFrame({"participant": [str(i) for i in range(10)], "label": labels,
                  "group": ["A"] * 5 + ["B"] * 5}).to_csv(tmp_path / "data/processed/driver_labels.csv", index=False)
    share = lambda **t: [{"id": "H", "text": "t", "tests": [{"kind": "share", "measure": "label", **t}]}]
    assert _verdicts(tmp_path, share(value="R3L5", predicted="most_frequent", threshold=0.3))[0][0] == SUPPORTED  # 4/10
    assert _verdicts(tmp_path, share(value="R3L5", predicted="most_frequent", threshold=0.4))[0][0] == NOT_SUPPORTED  # strict
    assert _verdicts(tmp_path, share(value="R2L1", predicted="most_frequent", threshold=0.1))[0][0] == NOT_SUPPORTED
    assert _verdicts(tmp_path, share(value="R4L4", statistic="count", predicted="less", threshold=1))[0][0] == SUPPORTED
    # group B = drivers 5-9: R2L1, R2L1, R2L2, R2L2, R2L2 -> R2L2 share 0.6
    assert _verdicts(tmp_path, share(value="R2L2", predicted="greater", threshold=0.5, subset={"group": "B"}))[0][0] == SUPPORTED


def test_dominant_class_share_per_direction(tmp_path):
    (tmp_path / "data/processed").mkdir(parents=True)
    pd.DataFrame({"participant": ["1", "1", "2", "2"], "direction": ["left", "right"] * 2,
                  "dominant_class": [4, 2, 5, 2]}).to_csv(tmp_path / "data/processed/driver_classes.csv", index=False)
    t = lambda **s: [{"id": "H", "text": "t", "tests": [{"kind": "share", "measure": "dominant_class", "value": 4,
                                                         "statistic": "count", "predicted": "less", "threshold": 1, **s}]}]
    assert _verdicts(tmp_path, t())[0][0] == NOT_SUPPORTED  # one class-4 driver on the left
    assert _verdicts(tmp_path, t(subset={"direction": "right"}))[0][0] == SUPPORTED


def test_combine():
    assert combine([SUPPORTED, SUPPORTED], "all") == SUPPORTED
    assert combine([SUPPORTED, NOT_EVALUATED], "all") == NOT_EVALUATED
    assert combine([NOT_EVALUATED, NOT_SUPPORTED], "all") == NOT_SUPPORTED
    assert combine([NOT_SUPPORTED, SUPPORTED], "any") == SUPPORTED
    assert combine([NOT_SUPPORTED, NOT_EVALUATED], "any") == NOT_EVALUATED
    assert combine([NOT_SUPPORTED, NOT_SUPPORTED], "any") == NOT_SUPPORTED


def test_apa_text_exact():
    gg = dict(F=62.9412, df1=3, df2=90, p=1e-20, df1_gg=1.7523, df2_gg=52.514, p_gg=1e-10, pes=0.6789, correction="gg")
    assert apa_anova(gg) == "F(1.75, 52.51) = 62.94, p < .001, ηp² = .68"
    plain = dict(F=4.5, df1=1, df2=30, p=0.04231, pes=0.1304, correction="none")
    assert apa_anova(plain) == "F(1, 30) = 4.50, p = .042, ηp² = .13"
    assert apa_anova(dict(plain, apa="given text")) == "given text"


@pytest.mark.parametrize("test, message", [
    ({"kind": "equivalence", "measure": "m", "contrast": {"factor": "hcr", "a": "A", "b": "B"}}, "bounds"),
    ({"kind": "anova_effect", "measure": "m"}, "effect"),
    ({"kind": "share", "measure": "label", "value": "R3L5", "predicted": "significant", "threshold": 0.3}, "greater"),
    ({"kind": "contrast", "measure": "m"}, "contrast"),
])
def test_incomplete_declarations_are_errors(test, message):
    with pytest.raises(PipelineError, match=message):
        _params([{"id": "H", "text": "t", "tests": [test]}])


def test_optimal_level_ignores_other_references_and_takes_the_personalised_median(tmp_path):
    _pairwise(tmp_path, [_row("R2L1", o, -2.0, 0.01) for o in ("R4L4", "R3L5", "Personalised")])
    h = _contrast("@optimal", "@others", "less", subset={"direction": "left"})
    # the centreline reference (no design level) is best on TLC but does not count; one personalised
    # driver's HCR is better than R2L1 on both, but the personalised median (TLC 2.0, acc 2.4) is not
    opt = pd.DataFrame({"hcr": ["centreline", "R4L4", "R3L5", "R2L1", "Personalised", "Personalised", "Personalised"],
                        "direction": "left", "min_tlc_s": [20.0, 1.0, 1.5, 2.5, 3.0, 2.0, 1.0],
                        "max_lat_acc_mps2": [1.0, 3.0, 2.8, 2.1, 2.0, 2.4, 2.6]})
    opt.to_csv(tmp_path / "reports/tables/hcr_optimality.csv", index=False)
    assert _verdicts(tmp_path, h)[0][0] == SUPPORTED


def _subjective(root, rows):
    (root / "reports/tables").mkdir(parents=True, exist_ok=True)
    pd.DataFrame(rows).to_csv(root / "reports/tables/subjective_wilcoxon.csv", index=False)


def _wil(factor, a, b, estimate, p_adj, group="all", hcr="", ff=""):
    return dict(measure="cars", factor=factor, group=group, hcr=hcr, ff=ff, level_a=a, level_b=b, n=10, V=5.0, z=-2.0,
                estimate=estimate, p=p_adj, p_adj=p_adj)


def test_subjective_contrasts_read_the_factor_and_the_pooled_group(tmp_path):
    rows = [_wil("ff", "0.5", "0.92", 1.0, 0.01, hcr=h) for h in ("R4L4", "R3L5")]
    rows += [_wil("ff", "0.5", "0.92", -1.0, 0.01, hcr="R4L4", group="R3L5")]  # a group's row: not the pooled sample
    rows += [_wil("hcr", "0.5", "0.92", -5.0, 0.01, ff="0.5")]  # a row of another factor with look-alike levels
    _subjective(tmp_path, rows)
    h = [{"id": "H", "text": "t", "tests": [{"kind": "contrast", "measure": "cars", "table": "subjective_wilcoxon",
                                            "contrast": {"factor": "ff", "a": 0.92, "b": 0.5}, "predicted": "less"}]}]
    assert _verdicts(tmp_path, h)[0][0] == SUPPORTED  # 0.92 - 0.5 = -1 in both pooled rows
    h[0]["tests"][0]["subset"] = {"group": "R3L5"}
    assert _verdicts(tmp_path, h)[0][0] == NOT_SUPPORTED  # the group's row: 0.92 - 0.5 = +1


def test_optimal_in_a_table_without_directions_needs_one_hcr_in_every_direction(tmp_path):
    _subjective(tmp_path, [_wil("hcr", "R2L1", o, 2.0, 0.01, ff="0.5") for o in ("R4L4", "R3L5", "Personalised")])
    h = [{"id": "H", "text": "t", "tests": [{"kind": "contrast", "measure": "cars", "table": "subjective_wilcoxon",
                                            "contrast": {"factor": "hcr", "a": "@optimal", "b": "@others"},
                                            "predicted": "greater"}]}]
    opt = pd.DataFrame({"hcr": ["R4L4", "R2L1"] * 2, "direction": ["left", "left", "right", "right"],
                        "min_tlc_s": [1.0, 2.0, 1.0, 2.0], "max_lat_acc_mps2": [3.0, 2.0, 3.0, 2.0]})
    opt.to_csv(tmp_path / "reports/tables/hcr_optimality.csv", index=False)
    assert _verdicts(tmp_path, h)[0][0] == SUPPORTED
    opt.assign(min_tlc_s=[1.0, 2.0, 3.0, 2.0]).to_csv(tmp_path / "reports/tables/hcr_optimality.csv", index=False)
    assert _verdicts(tmp_path, h)[0][0] == NOT_EVALUATED  # right: no HCR best on both


# -- a lab's own factors and roles --------------------------------------------------------------------
LAB = {"groups": ["drivers"], "within": {"reference": ["inner", "centre", "outer"], "gain": [0.2, 0.5, 0.8]},
       "training": [], "roles": {"reference": "reference", "gain": "gain"}}
NO_ROLES = dict(LAB, roles={"reference": None, "gain": None})


def _lab_pairwise(root):
    # inner has less conflict than the other references; the gain 0.8 less than 0.2
    _pairwise(root, [_row("inner", o, -2.0, 0.01, spec="reference") for o in ("centre", "outer")]
              + [_row("0.8", "0.2", -3.0, 0.01, spec="gain")])
    opt = pd.DataFrame({"reference": ["inner", "centre", "outer"], "reference_file": ["a.csv", "b.csv", "c.csv"],
                        "direction": "left", "min_tlc_s": [2.5, 1.0, 1.5], "max_lat_acc_mps2": [2.0, 3.0, 2.8]})
    opt.to_csv(root / "reports/tables/hcr_optimality.csv", index=False)


def test_optimal_is_a_level_of_the_reference_role(tmp_path):
    """@optimal reads the optimality table's column of the reference factor (here named reference)."""
    _lab_pairwise(tmp_path)
    h = _contrast("@optimal", "@others", "less", factor="reference", subset={"direction": "left"})
    assert _verdicts(tmp_path, h, LAB)[0][0] == SUPPORTED
    # a worse optimal level (outer) makes the prediction fail: the verdict does depend on the table
    pd.read_csv(tmp_path / "reports/tables/hcr_optimality.csv").assign(min_tlc_s=[1.0, 1.2, 2.5], max_lat_acc_mps2=[3.0, 2.9, 2.0]) \
        .to_csv(tmp_path / "reports/tables/hcr_optimality.csv", index=False)
    # outer - inner = +2 (the inner - outer row negated): not less; outer - centre has no row
    assert _verdicts(tmp_path, h, LAB)[0][0] == NOT_SUPPORTED
    # @optimal of a factor that is not the reference one
    g = _contrast("@optimal", "@others", "less", factor="gain")
    assert "not of gain" in _evidence(tmp_path, g, LAB)[0][0]


def test_without_the_role_a_shortcut_is_not_tested(tmp_path):
    _lab_pairwise(tmp_path)
    h = _contrast("@optimal", "@others", "less", factor="reference", subset={"direction": "left"})
    assert _verdicts(tmp_path, h, NO_ROLES) == [(NOT_EVALUATED, [NOT_EVALUATED])]
    assert _evidence(tmp_path, h, NO_ROLES) == [["not tested: design.roles.reference is null"]]
    gain = _contrast(0.8, 0.2, "less", factor="@gain")
    assert _evidence(tmp_path, gain, NO_ROLES) == [["not tested: design.roles.gain is null"]]
    effect = [{"id": "H", "text": "t", "tests": [{"kind": "anova_effect", "measure": "conflict_time_pct", "effect": "group:@gain"}]}]
    assert _evidence(tmp_path, effect, NO_ROLES) == [["not tested: design.roles.gain is null"]]


def test_role_shortcuts_name_the_lab_factors(tmp_path):
    _lab_pairwise(tmp_path)
    gain = _contrast(0.8, 0.2, "less", factor="@gain")
    assert _verdicts(tmp_path, gain, LAB)[0][0] == SUPPORTED  # the row gain 0.8 - 0.2 = -3
    assert _verdicts(tmp_path, _contrast(0.8, 0.2, "greater", factor="@gain"), LAB)[0][0] == NOT_SUPPORTED
    ref = _contrast("inner", "@others", "less", factor="@reference")
    assert _verdicts(tmp_path, ref, LAB)[0][0] == SUPPORTED
    anova = pd.DataFrame([dict(measure="conflict_time_pct", direction="left", phase="curve", effect="gain", F=9.0, df1=2,
                               df2=40, p=0.001, correction="none")])
    anova.to_csv(tmp_path / "reports/tables/objective_anova.csv", index=False)
    effect = [{"id": "H", "text": "t", "tests": [{"kind": "anova_effect", "measure": "conflict_time_pct", "effect": "@gain"}]}]
    assert _verdicts(tmp_path, effect, LAB)[0][0] == SUPPORTED
