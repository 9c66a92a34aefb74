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
