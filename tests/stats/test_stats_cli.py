"""``hsc anova`` through pipeline.cli.main."""

import numpy as np
import pandas as pd
import pytest

from pipeline.cli import main
from tests.stats._fixtures import FIXTURES, afex_table, design_data


def test_anova_command_writes_the_afex_table_and_normality(tmp_path):
    out, normality_out = tmp_path / "anova.csv", tmp_path / "normality.csv"
    status = main(["anova", str(FIXTURES / "mixed_4x2_data.csv"), "--dv", "y", "--subject", "subject",
                   "--within", "hcr,ff", "--between", "group", "--out", str(out),
                   "--normality-out", str(normality_out)])
    assert status == 0
    written, ref = pd.read_csv(out), afex_table("mixed_4x2")
    assert list(written["effect"]) == list(ref["effect"])
    np.testing.assert_allclose(written["F"], ref["F"], rtol=1e-6)
    has_gg = ref["p_gg"].notna()
    np.testing.assert_allclose(written.loc[has_gg, "p_gg"], ref.loc[has_gg, "p_gg"], rtol=1e-6)
    assert list(written["correction"]) == np.where(ref["mauchly_p"] < 0.05, "gg", "none").tolist()
    normality = pd.read_csv(normality_out)
    assert len(normality) == 16
    # the per-cell table matches R (shapiro.test, ks.test D; tests/fixtures/anova/make_fixtures.R)
    keys = ["group", "hcr", "ff"]
    merged = normality.merge(pd.read_csv(FIXTURES / "mixed_4x2_normality.csv"), on=keys, suffixes=("", "_r"),
                             validate="one_to_one")
    assert len(merged) == 16
    for column in ["n", "mean", "sd", "ks_d", "sw_w", "sw_p"]:
        np.testing.assert_allclose(merged[column], merged[f"{column}_r"], rtol=1e-6, err_msg=column)


def test_correction_option_overrides_params(tmp_path):
    out = tmp_path / "anova.csv"
    assert main(["anova", str(FIXTURES / "within_4x2_data.csv"), "--dv", "y", "--subject", "subject",
                 "--within", "hcr,ff", "--correction", "hf", "--out", str(out)]) == 0
    assert pd.read_csv(out)["correction"].tolist() == ["hf", "none", "hf"]


def test_bad_input_exits_2_names_file_subject_cell_and_writes_nothing(tmp_path, capsys):
    data = design_data("mixed_4x2")
    data = data.drop(index=data.index[(data.subject == "S07") & (data.hcr == "HCR3") & (data.ff == "high")])
    source = tmp_path / "incomplete.csv"
    data.to_csv(source, index=False)
    out, normality_out = tmp_path / "anova.csv", tmp_path / "normality.csv"
    status = main(["anova", str(source), "--dv", "y", "--subject", "subject", "--within", "hcr,ff",
                   "--between", "group", "--out", str(out), "--normality-out", str(normality_out)])
    assert status == 2
    message = capsys.readouterr().err
    assert str(source) in message and "'S07'" in message and "hcr=HCR3, ff=high" in message
    assert list(tmp_path.iterdir()) == [source]  # no output, no temporary file


@pytest.mark.parametrize("argv_tail, expected", [
    (["--dv", "torque"], "column 'torque'"),
    (["--dv", "y", "--between", "cohort"], "column 'cohort'"),
])
def test_missing_column_names_file_and_column(tmp_path, capsys, argv_tail, expected):
    out = tmp_path / "anova.csv"
    source = FIXTURES / "mixed_4x2_data.csv"
    status = main(["anova", str(source), "--subject", "subject", "--within", "hcr,ff", "--out", str(out),
                   *argv_tail])
    assert status == 2
    message = capsys.readouterr().err
    assert str(source) in message and expected in message
    assert not out.exists()


def test_unreadable_or_absent_file(tmp_path, capsys):
    empty = tmp_path / "empty.csv"
    empty.write_text("")
    for path, expected in [(empty, "not a readable CSV"), (tmp_path / "absent.csv", "file not found")]:
        status = main(["anova", str(path), "--dv", "y", "--subject", "s", "--within", "a",
                       "--out", str(tmp_path / "o.csv")])
        assert status == 2
        assert expected in capsys.readouterr().err
    assert not (tmp_path / "o.csv").exists()


# ---- --pairwise, --where, --by ------------------------------------------------------------------
def test_pairwise_writes_emmeans_tables_beside_out(tmp_path):
    from tests.stats._fixtures import emmeans_means, emmeans_pairs

    out = tmp_path / "anova.csv"
    assert main(["anova", str(FIXTURES / "thesis_4x2_data.csv"), "--dv", "y", "--subject", "subject",
                 "--within", "hcr,ff", "--between", "group", "--out", str(out),
                 "--pairwise", "hcr|ff", "--pairwise", "ff", "--padjust", "bonferroni"]) == 0
    pairs = pd.read_csv(tmp_path / "anova_pairwise.csv", dtype=str, keep_default_na=False)
    assert list(pairs.columns) == ["spec", "by", "level_a", "level_b", "estimate", "se", "df", "t", "p", "p_adj"]
    ref = emmeans_pairs("thesis_4x2").query("adjust == 'bonferroni' and spec in ['hcr|ff', 'ff']")
    ref = pd.concat([ref[ref.spec == "hcr|ff"], ref[ref.spec == "ff"]], ignore_index=True)
    assert pairs[["spec", "by", "level_a", "level_b"]].values.tolist() == ref[["spec", "by", "level_a", "level_b"]].values.tolist()
    assert pairs["by"].iloc[0] == "ff=0.5" and pairs["by"].iloc[-1] == ""  # levels as in DATA
    np.testing.assert_allclose(pairs["p_adj"].astype(float), ref["p_adj"], rtol=1e-6)
    means = pd.read_csv(tmp_path / "anova_emmeans.csv", dtype={"by": str, "level": str}, keep_default_na=False)
    ref_means = emmeans_means("thesis_4x2").query("spec in ['hcr|ff', 'ff']")
    ref_means = pd.concat([ref_means[ref_means.spec == "hcr|ff"], ref_means[ref_means.spec == "ff"]], ignore_index=True)
    np.testing.assert_allclose(means[["emmean", "se", "ci_low", "ci_high"]], ref_means[["emmean", "se", "ci_low", "ci_high"]],
                               rtol=1e-6)
    assert pd.read_csv(out)["apa"].notna().all()


def test_levels_keep_the_spelling_of_the_file_and_design_order(tmp_path):
    data = design_data("thesis_4x2")
    data["ff"] = data["ff"].map({0.5: "0.50", 0.92: "0.92"})
    data = data.iloc[::-1]  # appearance order Personalised first; params design order is R4L4 first
    source = tmp_path / "d.csv"
    data.to_csv(source, index=False)
    out = tmp_path / "a.csv"
    assert main(["anova", str(source), "--dv", "y", "--subject", "subject", "--within", "hcr,ff",
                 "--between", "group", "--out", str(out), "--pairwise", "ff|hcr", "--pairwise", "hcr"]) == 0
    pairs = pd.read_csv(tmp_path / "a_pairwise.csv", dtype=str, keep_default_na=False)
    assert set(pairs.loc[pairs.spec == "ff|hcr", "level_a"]) == {"0.50"}  # numeric order, spelling kept
    main_pairs = pairs[pairs.spec == "hcr"]
    assert main_pairs[["level_a", "level_b"]].values.tolist()[:3] == [
        ["R4L4", "R3L5"], ["R4L4", "R2L1"], ["R4L4", "Personalised"]]


def _long_table_with_direction(tmp_path):
    """Two copies of mixed_4x2 as direction left/right (right: y + 1 at HCR2) and a constant measure."""
    left = design_data("mixed_4x2").assign(direction="left", conflict_time_pct=0.0)
    right = left.assign(direction="right", y=left.y + (left.hcr == "HCR2"))
    source = tmp_path / "conditions.csv"
    pd.concat([left, right]).to_csv(source, index=False)
    return source, left, right


def test_by_runs_one_analysis_per_combination_with_leading_columns(tmp_path):
    from pipeline.stats.anova import mixed_anova
    from pipeline.stats.posthoc import pairwise_contrasts

    source, left, right = _long_table_with_direction(tmp_path)
    out = tmp_path / "anova.csv"
    assert main(["anova", str(source), "--dv", "y", "--subject", "subject", "--within", "hcr,ff",
                 "--between", "group", "--by", "direction", "--pairwise", "hcr", "--out", str(out)]) == 0
    written = pd.read_csv(out)
    assert list(written.columns[:2]) == ["direction", "effect"]
    for direction, subset in [("left", left), ("right", right)]:
        expected = mixed_anova(subset, "y", "subject", ["hcr", "ff"], "group")
        got = written[written.direction == direction].reset_index(drop=True)
        np.testing.assert_allclose(got["F"], expected["F"], rtol=1e-12)
        pairs = pd.read_csv(tmp_path / "anova_pairwise.csv")
        np.testing.assert_allclose(pairs.loc[pairs.direction == direction, "estimate"],
                                   pairwise_contrasts(subset, "y", "subject", ["hcr", "ff"], "group", "hcr")["estimate"],
                                   rtol=1e-12)
    assert list(pd.read_csv(tmp_path / "anova_emmeans.csv").columns[:2]) == ["direction", "spec"]


def test_where_filters_rows_numerically(tmp_path):
    from pipeline.stats.anova import mixed_anova

    source, _, right = _long_table_with_direction(tmp_path)
    out = tmp_path / "anova.csv"
    assert main(["anova", str(source), "--dv", "y", "--subject", "subject", "--within", "hcr",
                 "--between", "group", "--where", "direction=right", "--where", "ff=low", "--out", str(out)]) == 0
    expected = mixed_anova(right[right.ff == "low"], "y", "subject", ["hcr"], "group")
    np.testing.assert_allclose(pd.read_csv(out)["F"], expected["F"], rtol=1e-12)
    # numeric comparison: 0.50 in the file matches --where ff=0.5
    data = design_data("thesis_4x2")
    data["ff"] = data["ff"].map({0.5: "0.50", 0.92: "0.920"})
    numeric = tmp_path / "numeric.csv"
    data.to_csv(numeric, index=False)
    assert main(["anova", str(numeric), "--dv", "y", "--subject", "subject", "--within", "hcr",
                 "--between", "group", "--where", "ff=0.5", "--out", str(out)]) == 0
    expected = mixed_anova(data[data.ff == "0.50"], "y", "subject", ["hcr"], "group")
    np.testing.assert_allclose(pd.read_csv(out)["F"], expected["F"], rtol=1e-12)


def test_where_without_match_and_constant_measure(tmp_path, capsys):
    source, _, _ = _long_table_with_direction(tmp_path)
    out = tmp_path / "anova.csv"
    assert main(["anova", str(source), "--dv", "y", "--subject", "subject", "--within", "hcr,ff",
                 "--where", "direction=up", "--out", str(out)]) == 2
    assert "matches no row" in capsys.readouterr().err and not out.exists()
    # a measure that is 0 everywhere: every row NaN with a note, exit 0 (the other analyses can run)
    assert main(["anova", str(source), "--dv", "conflict_time_pct", "--subject", "subject", "--within", "hcr,ff",
                 "--between", "group", "--by", "direction", "--out", str(out)]) == 0
    written = pd.read_csv(out, keep_default_na=False)
    assert (written["note"] == "not testable: conflict_time_pct is 0 in every cell").all()
    assert len(written) == 14


def test_by_error_names_the_combination(tmp_path, capsys):
    source, left, right = _long_table_with_direction(tmp_path)
    table = pd.read_csv(source)
    table = table.drop(index=table.index[(table.direction == "right") & (table.subject == "S03")][:1])
    table.to_csv(source, index=False)
    assert main(["anova", str(source), "--dv", "y", "--subject", "subject", "--within", "hcr,ff",
                 "--between", "group", "--by", "direction", "--out", str(tmp_path / "a.csv")]) == 2
    message = capsys.readouterr().err
    assert "direction=right" in message and "'S03'" in message and str(source) in message
    assert not (tmp_path / "a.csv").exists()


def test_bad_pairwise_spec_is_an_error_before_reading(tmp_path, capsys):
    assert main(["anova", str(FIXTURES / "within_4x2_data.csv"), "--dv", "y", "--subject", "subject",
                 "--within", "hcr,ff", "--pairwise", "group", "--out", str(tmp_path / "a.csv")]) == 2
    assert "'group' is not a factor" in capsys.readouterr().err


def test_docs_example_runs_on_a_condition_table(tmp_path, monkeypatch):
    """The example command of docs/statistics.md, on a table with condition_metrics.csv's columns."""
    import re
    import shlex
    from pathlib import Path

    from pipeline.metrics.aggregate import condition_keys

    docs = (Path(__file__).resolve().parents[2] / "docs" / "statistics.md").read_text()
    command = re.search(r"^hsc anova data/processed/condition_metrics\.csv.*?(?=\n```)", docs, re.S | re.M).group(0)
    argv = shlex.split(command.replace("\\\n", " "))[1:]
    base = design_data("thesis_4x2").rename(columns={"subject": "participant", "y": "driver_torque_nm"})
    base["group"] = base["group"].map({"G1": "R3L5", "G2": "curve_cutters"})
    table = pd.concat([base.assign(direction=d, phase=p, driver_torque_nm=base.driver_torque_nm + i)
                       for i, (d, p) in enumerate([("left", "curve"), ("left", "prepositioning"),
                                                   ("right", "curve"), ("right", "prepositioning")])])
    # the demo's factors (the docs' example names them: --within hcr,ff)
    assert set(condition_keys(["hcr", "ff"])) <= set(table.columns)
    (tmp_path / "data" / "processed").mkdir(parents=True)
    table.to_csv(tmp_path / "data" / "processed" / "condition_metrics.csv", index=False)
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 0  # no params.yaml here: the defaults
    anova = pd.read_csv(tmp_path / "reports" / "tables" / "anova_driver_torque.csv")
    assert len(anova) == 4 * 7 and list(anova.columns[:3]) == ["direction", "phase", "effect"]
    pairs = pd.read_csv(tmp_path / "reports" / "tables" / "anova_driver_torque_pairwise.csv")
    assert len(pairs) == 4 * (6 + 2 * 6)  # per direction x phase: 6 hcr pairs, 6 at each ff level
