"""Hypothesis verdicts follow the tables they are computed from."""

import pandas as pd

from pipeline.report.build import evaluate_hypotheses


def _write(root, p_hcr, personalised_conflict):
    (root / "reports/tables").mkdir(parents=True, exist_ok=True)
    (root / "data/processed").mkdir(parents=True, exist_ok=True)
    rows = []
    for direction in ("left", "right"):
        for phase in ("prepositioning", "curve"):
            for effect, p in (("hcr", p_hcr), ("ff", 0.001)):
                rows.append(dict(measure="conflict_time_pct", direction=direction, phase=phase, effect=effect, df1=3, df2=90,
                                 F=10.0, p=p, p_gg=p, p_hf=p, correction="none"))
    pd.DataFrame(rows).to_csv(root / "reports/tables/objective_anova.csv", index=False)
    cond = pd.DataFrame([dict(hcr=h, ff=f, conflict_time_pct=(personalised_conflict if h == "Personalised" else 20.0) + (5 if f == 0.5 else 0))
                         for h in ("R4L4", "R3L5", "R2L1", "Personalised") for f in (0.5, 0.92)])
    cond.to_csv(root / "data/processed/condition_metrics.csv", index=False)


def _verdicts(root):
    return {h["id"]: h["verdict"] for h in evaluate_hypotheses(root)}


def test_h1_h2_verdicts(tmp_path):
    _write(tmp_path, p_hcr=0.001, personalised_conflict=5.0)
    v = _verdicts(tmp_path)
    assert v["H1"] == "supported" and v["H2"] == "supported"
    _write(tmp_path, p_hcr=0.2, personalised_conflict=5.0)
    assert _verdicts(tmp_path)["H1"] == "in the predicted direction, not significant"
    _write(tmp_path, p_hcr=0.001, personalised_conflict=50.0)
    assert _verdicts(tmp_path)["H1"] == "not supported"


def test_missing_tables_are_not_evaluated(tmp_path):
    v = _verdicts(tmp_path)
    assert set(v.values()) == {"not evaluated"}
