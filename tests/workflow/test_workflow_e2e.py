"""End to end with DVC on a reduced synthetic dataset, in a fresh directory.

1. `dvc repro` builds every table, figure and the report; their values agree with what the
   stage functions compute directly from the intermediate files;
2. a second `dvc repro` runs nothing;
3. adding one participant re-runs that participant's per-run work (the other runs are found
   up to date by content) and the group-level stages, and not the synthesis.
"""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from scipy import stats

ROOT = Path(__file__).resolve().parents[2]
DVC = shutil.which("dvc")
pytestmark = [pytest.mark.slow, pytest.mark.skipif(DVC is None, reason="dvc not installed")]


def _run(cmd, cwd, timeout=900, env=None):
    env = {**os.environ, "PYTHONUNBUFFERED": "1", "HSC_PROGRESS": "0", **(env or {})}
    env.pop("HSC_CACHE_DIR", None)  # the project's own data/cache, shared by the module's tests as by a user's runs
    bindir = str(Path(sys.executable).parent)
    env["PATH"] = bindir + os.pathsep + env.get("PATH", "")
    proc = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=timeout, env=env)
    assert proc.returncode == 0, f"{' '.join(cmd)} failed:\n{proc.stdout[-4000:]}\n{proc.stderr[-4000:]}"
    return proc.stdout + proc.stderr


@pytest.fixture(scope="module")
def project(tmp_path_factory):
    proj = tmp_path_factory.mktemp("hsc_e2e")
    shutil.copytree(ROOT / "pipeline", proj / "pipeline", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(ROOT / "dvc.yaml", proj / "dvc.yaml")
    (proj / "data/raw/added").mkdir(parents=True)
    (proj / "data/raw/added/.gitkeep").touch()
    shutil.copy(ROOT / "data/raw/questionnaires.csv", proj / "data/raw/questionnaires.csv")
    shutil.copy(ROOT / "report_template.html.j2", proj / "report_template.html.j2")  # the demo's report.template
    params = yaml.safe_load((ROOT / "params.yaml").read_text())
    params["synth"]["scale"] = "small"
    params["road"]["directions"] = params["synth"]["scales"]["small"]["directions"]  # the small road
    (proj / "params.yaml").write_text(yaml.safe_dump(params, sort_keys=False))
    _run(["git", "init", "-q"], proj)
    _run(["dvc", "init", "-q"], proj)
    _run(["dvc", "config", "core.analytics", "false"], proj)
    first = _run(["dvc", "repro"], proj)
    return proj, first


def test_first_repro_builds_everything(project):
    proj, log = project
    for name in ["subjective_kruskal", "subjective_friedman", "objective_anova", "simulation_conflicts", "conflict_definitions"]:
        assert (proj / f"reports/tables/{name}.csv").exists(), name
    for fig in ["cars", "satisfaction_usefulness"]:
        # PNG only: the figures section's default format
        assert (proj / f"reports/figures/{fig}.png").exists() and not (proj / f"reports/figures/{fig}.pdf").exists()
    for fig in ["simulation_grid_synthetic", "simulation_scenarios_synthetic"]:  # PNG only (figures.formats)
        assert (proj / f"reports/figures/simulation/{fig}.png").exists()
    html = (proj / "reports/index.html").read_text()
    assert "SYNTHETIC DATA" in html and "objective_anova" in html


def test_tables_hold_the_values_of_their_inputs(project):
    proj, _ = project
    # subjective: Kruskal-Wallis recomputed with scipy from the raw questionnaire file
    q = pd.read_csv(proj / "data/raw/questionnaires.csv")
    kw = pd.read_csv(proj / "reports/tables/subjective_kruskal.csv")
    row = kw[(kw.measure == "cars") & (kw.hcr == "R4L4") & (kw.ff == 0.92)].iloc[0]
    cell = q[(q.hcr == "R4L4") & (q.ff == 0.92)].dropna(subset=["cars"])
    h, p = stats.kruskal(*[g["cars"].to_numpy() for _, g in cell.groupby("group")])
    assert row["H"] == pytest.approx(h, rel=1e-9) and row["p"] == pytest.approx(p, rel=1e-9)
    # objective: one ANOVA row recomputed from condition_metrics.csv
    from pipeline.stats.anova import mixed_anova

    cond = pd.read_csv(proj / "data/processed/condition_metrics.csv", dtype={"participant": str})
    sub = cond[(cond.direction == "left") & (cond.phase == "curve")]
    direct = mixed_anova(sub, dv="conflict_time_pct", subject="participant", within=["hcr", "ff"], between="group")
    table = pd.read_csv(proj / "reports/tables/objective_anova.csv")
    tab = table[(table.measure == "conflict_time_pct") & (table.direction == "left") & (table.phase == "curve")]
    merged = tab.merge(direct, on="effect", suffixes=("", "_direct"))
    assert len(merged) == 7
    np.testing.assert_allclose(merged["F"], merged["F_direct"], rtol=1e-9)
    # synthetic groups have the intended size
    labels = pd.read_csv(proj / "data/processed/driver_labels.csv", dtype={"participant": str})
    assert len(labels) == 12


def test_dvc_metrics_show_the_tables_headline_numbers(project):
    """`dvc metrics show` reads reports/metrics.json: main effects' F and p of objective_anova.csv (the applied,
    corrected p), the FF change of conflict time recomputed here from condition_metrics.csv, the verdicts;
    `dvc plots show` finds both plots."""
    import json

    from pipeline.config import load_params
    from pipeline.report.hypotheses import evaluate_hypotheses

    proj, _ = project
    shown = json.loads(subprocess.run(["dvc", "metrics", "show", "--json"], cwd=proj, capture_output=True, text=True,
                                      check=True).stdout)
    metrics = shown[""]["data"]["reports/metrics.json"]["data"]
    table = pd.read_csv(proj / "reports/tables/objective_anova.csv")
    main = table[~table.effect.str.contains(":")]
    assert len(main) > 0
    for row in main.itertuples():
        got = metrics["anova"][row.measure][row.direction][row.phase][row.effect]
        p = {"gg": row.p_gg, "hf": row.p_hf}.get(row.correction, row.p)
        assert (got["F"] is None and np.isnan(row.F)) or got["F"] == pytest.approx(row.F, rel=1e-12)
        assert (got["p"] is None and np.isnan(p)) or got["p"] == pytest.approx(p, rel=1e-12)
    # the FF change is the report's (marginal means: per group the mean over the HCRs of the cell
    # means, "all" the mean of the group means), recomputed here from condition_metrics.csv
    cond = pd.read_csv(proj / "data/processed/condition_metrics.csv", dtype={"participant": str})
    lo, hi = sorted(cond.ff.unique())[0], sorted(cond.ff.unique())[-1]  # the demo's ff levels are ascending
    for (direction, phase), rows in cond.groupby(["direction", "phase"]):
        cells = rows.groupby(["group", "ff", "hcr"]).conflict_time_pct.mean().groupby(["group", "ff"]).mean()
        group_means = {g: (cells[(g, lo)], cells[(g, hi)]) for g in rows.group.unique()}
        everyone = tuple(np.mean([m[i] for m in group_means.values()]) for i in (0, 1))
        for name, (low, high) in [*group_means.items(), ("all", everyone)]:
            got = metrics["ff_change_pct"]["conflict_time_pct"][direction][phase][name]
            assert got == pytest.approx(100 * (high - low) / low, rel=1e-9), (direction, phase, name)
    params = load_params(proj / "params.yaml")
    verdicts = {h.id: h.verdict for h in evaluate_hypotheses(params.report.hypotheses, proj, params.design)}
    assert {k: v["verdict"] for k, v in metrics["hypotheses"].items()} == verdicts
    plots = json.loads(subprocess.run(["dvc", "plots", "show", "--json"], cwd=proj, capture_output=True, text=True,
                                      check=True).stdout)
    assert {"reports/plots/conflict_time_by_condition.csv", "reports/plots/simulation_grid.csv"} <= set(plots["data"])
    curve = pd.read_csv(proj / "reports/plots/conflict_time_by_condition.csv")
    cell = curve[(curve.group == "all") & (curve.hcr == "R3L5") & (curve.ff == hi)].conflict_time_pct.item()
    assert cell == pytest.approx(cond[(cond.hcr == "R3L5") & (cond.ff == hi)].conflict_time_pct.mean(), rel=1e-12)


def test_second_repro_does_nothing(project):
    """Only the always-run `code` stage runs (it re-records unchanged code stamps); nothing depends on it anew."""
    import re

    proj, _ = project
    log = _run(["dvc", "repro"], proj)
    assert "didn't change, skipping" in log
    assert re.findall(r"Running stage '([^']+)'", log) == ["code"]


def test_a_code_change_reruns_the_stage_that_runs_it(project, tmp_path):
    """The stage depends on its code stamp: a changed module re-runs that stage (and what reads its outputs) only."""
    import re

    proj, _ = project
    overlay = tmp_path / "overlay"
    shutil.copytree(ROOT / "pipeline", overlay / "pipeline", ignore=shutil.ignore_patterns("__pycache__"))
    with open(overlay / "pipeline/report/build.py", "a") as f:
        f.write("\n# a code change\n")
    env_path = {"PYTHONPATH": str(overlay)}
    log = _run(["dvc", "repro"], proj, env=env_path)
    assert re.findall(r"Running stage '([^']+)'", log) == ["code", "report"]
    log = _run(["dvc", "repro"], proj)  # back to the installed code: the report stage again,
    # run, or (its outputs DVC-cached) restored from DVC's run-cache: that code has made them before
    assert re.findall(r"Running stage '([^']+)'", log) == ["code", "report"] or (
        re.findall(r"Running stage '([^']+)'", log) == ["code"] and "Stage 'report' is cached" in log), log


def test_adding_a_participant_reruns_only_its_runs_and_the_aggregates(project):
    proj, _ = project
    # the new participant's logs: a copy of synthetic participant 1's day-1 runs, as a lab would bring them
    runs = pd.read_csv(proj / "data/raw/synthetic/runs.csv", dtype=str, keep_default_na=False)
    mine = runs[(runs.participant == runs.participant.iloc[0]) & (runs.day == "1")]
    logs = proj / "incoming"
    logs.mkdir()
    for f in mine["file"]:
        shutil.copy(proj / "data/raw/synthetic" / f, logs / Path(f).name)
    mine.assign(file=[Path(f).name for f in mine["file"]]).drop(columns=["participant"]).to_csv(logs / "runs.csv", index=False)
    _run(["hsc", "add-participant", "--id", "900", "--group", "R3L5", "--logs", str(logs), "--no-run"], proj)
    log = _run(["dvc", "repro"], proj)
    assert "Running stage 'synth'" not in log
    assert "Running stage 'ingest'" in log
    assert f"{len(mine)} ingested, {len(runs)} up to date" in log
    assert "Running stage 'report'" in log
    index = pd.read_csv(proj / "data/processed/runs/index.csv", dtype={"participant": str})
    assert (index.participant == "900").sum() == len(mine)
