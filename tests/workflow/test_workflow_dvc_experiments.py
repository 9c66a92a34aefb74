"""DVC as its users use it (issue 25, items 1 and 3), in a project made by ``hsc init``.

A tiny generated experiment (tests/installed/tiny_experiment.py: 6 SYNTHETIC drivers, a
2-curve road) in a fresh ``hsc init`` project; then, as a DVC user does:
``git init && dvc init && dvc add data/raw && dvc repro && git add -A && git commit``, ``hsc
run`` (nothing to do: one record, dvc.lock), ``dvc exp run -S metrics.weber_fraction=0.3``,
``dvc metrics diff`` (the baseline's and the experiment's F and p values), ``dvc exp show``,
``dvc plots diff`` (both revisions), the baseline back (``git reset --hard && dvc checkout``),
``dvc exp apply`` (the experiment's tables and report back from DVC's cache); and ``hsc run``
then ``dvc status``: no data stage listed.
"""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DVC = shutil.which("dvc")
pytestmark = [pytest.mark.slow, pytest.mark.skipif(DVC is None, reason="dvc not installed"),
              pytest.mark.xdist_group("dvc_experiments")]


def _env() -> dict:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "HSC_PROGRESS": "0", "DVC_NO_ANALYTICS": "1",
           "GIT_AUTHOR_NAME": "t", "GIT_AUTHOR_EMAIL": "t@example.org",
           "GIT_COMMITTER_NAME": "t", "GIT_COMMITTER_EMAIL": "t@example.org"}
    env.pop("HSC_CACHE_DIR", None)
    env.pop("HSC_RECORD", None)
    return env


def _sh(proj: Path, *cmd: str, timeout: float = 600) -> str:
    proc = subprocess.run(list(cmd), cwd=proj, env=_env(), capture_output=True, text=True, timeout=timeout)
    assert proc.returncode == 0, f"{' '.join(cmd)}:\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    return proc.stdout + proc.stderr


def _hsc(proj: Path, *args: str) -> str:
    return _sh(proj, sys.executable, "-m", "pipeline.cli", *args)


@pytest.fixture(scope="module")
def project(tmp_path_factory):
    proj = tmp_path_factory.mktemp("hsc_dvc_exp") / "lab"
    _hsc(proj.parent, "init", str(proj))
    _sh(proj, sys.executable, str(ROOT / "tests/installed/tiny_experiment.py"), ".")
    _hsc(proj, "dvc-yaml")  # the graph of the edited params (no questionnaires)
    _sh(proj, "git", "init", "-q")
    _sh(proj, DVC, "init", "-q")
    _sh(proj, DVC, "add", "-q", "data/raw")
    _sh(proj, DVC, "repro")
    _sh(proj, "git", "add", "-A")
    _sh(proj, "git", "commit", "-qm", "baseline")
    return proj


def test_after_dvc_repro_hsc_run_has_nothing_to_do_and_git_keeps_the_metrics(project):
    out = _hsc(project, "run")
    assert "nothing to do" in out, out
    tracked = _sh(project, "git", "ls-files").split()
    assert "reports/metrics.json" in tracked and "dvc.lock" in tracked
    assert any(p.startswith("reports/plots/") for p in tracked)
    assert not any(p.startswith("reports/tables/") or p == "reports/index.html" for p in tracked)  # DVC's cache
    assert (project / ".dvc/cache").is_dir()


def test_dvc_experiment_is_compared_drawn_and_applied(project):
    import pandas as pd

    base_table = pd.read_csv(project / "reports/tables/objective_anova.csv")
    _sh(project, DVC, "exp", "run", "-n", "weber03", "-S", "metrics.weber_fraction=0.3")
    exp_table = pd.read_csv(project / "reports/tables/objective_anova.csv")
    exp_report = (project / "reports/index.html").read_bytes()
    assert not base_table.equals(exp_table)

    diff = _sh(project, DVC, "metrics", "diff")
    print(diff)
    assert "failed to load" not in diff
    rows = [line.split() for line in diff.splitlines() if line.startswith("reports/metrics.json")]
    changed = [r for r in rows if len(r) >= 5 and r[2] != "-" and r[3] != "-" and r[2] != r[3]]
    assert any(r[1].endswith(".F") for r in changed) and any(r[1].endswith(".p") for r in changed), diff

    show = _sh(project, DVC, "exp", "show", "--no-pager", "--csv")
    lines = show.splitlines()
    header = lines[0].split(",")
    f_col = next(i for i, name in enumerate(header) if name.endswith(".F"))
    rows = [line.split(",") for line in lines[1:]]
    values = {cols[0] or cols[1]: cols[f_col] for cols in rows}  # the baseline: no name, its branch as rev
    baseline = next(cols[1] for cols in rows if not cols[0] and cols[1] != "workspace")
    assert values[baseline] not in ("", "!") and values["weber03"] not in ("", "!"), show
    assert values[baseline] != values["weber03"]

    plots = project.parent / "plots"
    _sh(project, DVC, "plots", "diff", "HEAD", "weber03", "-o", str(plots))
    html = (plots / "index.html").read_text()
    assert "weber03" in html and "HEAD" in html

    # back to the baseline, then the experiment's tables and report come back from DVC's cache
    _sh(project, "git", "reset", "-q", "--hard")
    _sh(project, DVC, "checkout", "-q", "--force")
    assert pd.read_csv(project / "reports/tables/objective_anova.csv").equals(base_table)
    _sh(project, DVC, "exp", "apply", "weber03")
    assert pd.read_csv(project / "reports/tables/objective_anova.csv").equals(exp_table)
    assert (project / "reports/index.html").read_bytes() == exp_report
    assert "weber_fraction: 0.3" in (project / "params.yaml").read_text()


def test_hsc_run_then_dvc_status_lists_no_data_stage(project):
    _sh(project, "git", "reset", "-q", "--hard")
    _sh(project, DVC, "checkout", "-q", "--force")
    params = project / "params.yaml"
    params.write_text(params.read_text().replace("weber_fraction: 0.1", "weber_fraction: 0.2"))
    out = _hsc(project, "run")
    assert "[metrics] params 'metrics' changed: re-running" in out, out
    status = _sh(project, DVC, "status")
    listed = [line.strip().rstrip(":") for line in status.splitlines() if line and not line.startswith(("\t", " "))]
    assert listed in ([], ["code"]), status  # the code-stamp stage is always changed (docs/DEVELOPING.md)
    # and the failed-stage marker: dvc repro stops at a failing stage, the next report shows the banner
