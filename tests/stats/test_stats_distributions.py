"""p-values from scipy.special against scipy.stats; hsc anova does not import scipy.stats or statsmodels."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
from scipy import stats

from pipeline.stats.distributions import chi2_sf, f_sf, normal_two_sided_p, t_quantile, t_two_sided_p
from tests.stats._fixtures import FIXTURES

ROOT = Path(__file__).resolve().parents[2]


def test_tails_equal_scipy_stats_including_non_integer_df():
    x = np.array([0.0, 0.3, 1.7, 5.2, 62.9, 400.0])
    for df1, df2 in [(1, 14), (1.2999, 18.198), (3, 90), (1.7504, 52.5113)]:
        np.testing.assert_allclose(f_sf(x, df1, df2), stats.f.sf(x, df1, df2), rtol=1e-12, atol=1e-300)
    for df in (1, 2.5, 9, 30):
        np.testing.assert_allclose(chi2_sf(x, df), stats.chi2.sf(x, df), rtol=1e-12, atol=1e-300)
        t = np.array([-4.2, -0.3, 0.0, 2.1])
        np.testing.assert_allclose(t_two_sided_p(t, df), 2 * stats.t.sf(np.abs(t), df), rtol=1e-12)
        np.testing.assert_allclose(t_quantile(np.array([0.025, 0.5, 0.975]), df), stats.t.ppf([0.025, 0.5, 0.975], df),
                                   rtol=1e-12, atol=1e-14)
    z = np.array([-3.1, 0.0, 1.96])
    np.testing.assert_allclose(normal_two_sided_p(z), 2 * stats.norm.sf(np.abs(z)), rtol=1e-12)
    assert np.isnan(f_sf(np.nan, 1, 2)) and np.isnan(t_two_sided_p(np.nan, 3))


def test_anova_command_does_not_import_scipy_stats_or_statsmodels(tmp_path):
    code = ("import sys; from pipeline.cli import main; "
            f"status = main(['anova', {str(FIXTURES / 'mixed_4x2_data.csv')!r}, '--dv', 'y', '--subject', 'subject', "
            "'--within', 'hcr,ff', '--between', 'group', '--pairwise', 'hcr|group', "
            f"'--out', {str(tmp_path / 'a.csv')!r}]); "
            "print(status, 'scipy.stats' in sys.modules, any(m.startswith('statsmodels') for m in sys.modules))")
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    result = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True, text=True, check=True)
    assert result.stdout.split() == ["0", "False", "False"]
