"""The objective ANOVA stage on small synthetic condition tables."""

import numpy as np
import pandas as pd
import pytest

from pipeline.errors import PipelineError
from pipeline.objective.anova import check_balanced, objective_anovas, thesis_markdown, thesis_table
from pipeline.stats.anova import mixed_anova
from pipeline.stats.normality import cell_normality

MEASURES = ["driver_torque_nm", "conflict_time_pct"]
HCRS = ["R4L4", "R3L5", "R2L1", "Personalised"]


def condition_table(seed=0, n_per_group=(4, 3)):
    rng = np.random.default_rng(seed)
    rows = []
    pid = 0
    for group, n in zip(["R3L5", "curve_cutters"], n_per_group):
        for _ in range(n):
            pid += 1
            for h, hcr in enumerate(HCRS):
                for ff in (0.5, 0.92):
                    for direction in ("left", "right"):
                        for phase in ("prepositioning", "curve"):
                            rows.append(dict(participant=str(pid), group=group, hcr=hcr, ff=ff, direction=direction, phase=phase,
                                             driver_torque_nm=1 + 0.2 * h + (ff == 0.5) * 0.3 + rng.normal(0, 0.3),
                                             conflict_time_pct=10 + 3 * h * (group == "curve_cutters") + rng.normal(0, 2)))
    return pd.DataFrame(rows)


def test_values_equal_mixed_anova_on_the_subset():
    data = condition_table()
    anova, normality = objective_anovas(data, MEASURES)
    assert len(anova.groupby(["measure", "direction", "phase"])) == len(MEASURES) * 4
    for (measure, direction, phase), got in anova.groupby(["measure", "direction", "phase"]):
        subset = data[(data["direction"] == direction) & (data["phase"] == phase)]
        want = mixed_anova(subset, dv=measure, subject="participant", within=["hcr", "ff"], between="group")
        got = got.set_index("effect")
        want = want.set_index("effect")
        assert set(got.index) == {"group", "hcr", "group:hcr", "ff", "group:ff", "hcr:ff", "group:hcr:ff"}
        for col in ["ss", "df1", "df2", "F", "p", "pes", "ges", "eps_gg", "p_gg", "eps_hf", "p_hf"]:
            np.testing.assert_allclose(got.loc[want.index, col], want[col], rtol=1e-10, err_msg=col)
        assert (got.loc[want.index, "correction"] == want["correction"]).all()


def test_normality_rows_present_and_equal_to_cell_normality():
    data = condition_table()
    _, normality = objective_anovas(data, MEASURES)
    # 2 groups x 4 HCR x 2 FF cells per analysis
    assert len(normality) == len(MEASURES) * 4 * 2 * 8
    sub = normality[(normality["measure"] == "conflict_time_pct") & (normality["direction"] == "right") & (normality["phase"] == "curve")]
    subset = data[(data["direction"] == "right") & (data["phase"] == "curve")]
    want = cell_normality(subset, dv="conflict_time_pct", subject="participant", within=["hcr", "ff"], between="group")
    merged = sub.merge(want, on=["group", "hcr", "ff"], suffixes=("", "_want"))
    assert len(merged) == 16
    np.testing.assert_allclose(merged["sw_p"], merged["sw_p_want"])
    np.testing.assert_allclose(merged["mean"], merged["mean_want"])
    assert set(merged["n"]) == {3, 4}


def test_missing_condition_names_participant_and_condition():
    data = condition_table()
    drop = (data["participant"] == "5") & (data["hcr"] == "R2L1") & (data["ff"] == 0.92) & (data["direction"] == "left")
    with pytest.raises(PipelineError, match=r"participant 5 has no value for condition HCR R2L1, FF 0.92"):
        objective_anovas(data[~drop], MEASURES)


def test_nan_measure_is_named():
    data = condition_table()
    data.loc[0, "driver_torque_nm"] = np.nan
    with pytest.raises(PipelineError, match=r"participant 1, condition HCR R4L4"):
        check_balanced(data[(data["direction"] == "left") & (data["phase"] == "prepositioning")], "driver_torque_nm")


def test_unknown_measure_is_an_error():
    with pytest.raises(PipelineError, match="objective.measures"):
        objective_anovas(condition_table(), ["no_such_measure"])


def test_thesis_table_format_by_hand():
    anova = pd.DataFrame([
        dict(measure="m", direction="left", phase="curve", effect="group:hcr", df1=3, df2=15, F=4.567, p=0.02,
             df1_gg=1.8349, df2_gg=9.1745, p_gg=0.004, eps_hf=1.0, p_hf=0.02, correction="gg"),
        dict(measure="m", direction="left", phase="curve", effect="ff", df1=1, df2=5, F=12.0, p=0.0179,
             df1_gg=1.0, df2_gg=5.0, p_gg=0.0179, eps_hf=1.0, p_hf=0.0179, correction="none"),
        dict(measure="m", direction="left", phase="curve", effect="group", df1=1, df2=5, F=0.5, p=0.51,
             df1_gg=np.nan, df2_gg=np.nan, p_gg=np.nan, eps_hf=np.nan, p_hf=np.nan, correction="none"),
    ])
    t = thesis_table(anova)
    assert t["effect"].tolist() == ["Group x HCR", "FF", "Group"]
    assert t["df"].tolist() == ["1.83, 9.17 {gg}", "1, 5", "1, 5"]
    assert t["F"].tolist() == [4.57, 12.0, 0.5]
    assert t["sig"].tolist() == ["**", "*", "-"]  # the GG p (.004) decides the first row
    md = thesis_markdown(t, synthetic=True)
    # blocks: left prepositioning (empty here), left curve, right prepositioning, right curve
    assert "SYNTHETIC" in md and "| Group x HCR |  |  |  | 1.83, 9.17 {gg} | 4.57 | ** |" in md
