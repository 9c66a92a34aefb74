"""A lab's own experiment, end to end: `hsc init` + params + `hsc run`, on a design unlike the thesis's.

The lab: 3 groups (novice, expert, professional), three reference trajectories with their own
names (centre, wide, cut), another feedforward pair (0.3, 0.8, written "0.30"/"0.80" in the
manifest), its own column names and units (time in ms, steering in degrees), logs in CSV and
Parquet, and a training run that must be left out. The logs are made from a small synthetic
experiment (this test's input; labelled synthetic in their metadata), re-labelled as the lab's.
The condition table and the ANOVA are checked against independent computations.
"""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from scipy import stats

ROOT = Path(__file__).resolve().parents[2]
HCR_NAMES = {"R4L4": "centre", "R3L5": "wide", "R2L1": "cut"}  # Personalised runs are not part of the lab's design
FF_NAMES = {0.5: "0.30", 0.92: "0.80"}
GROUPS = ["novice", "expert", "professional"]
COLUMNS = {"t": ("Time_ms", "ms"), "steer": ("SteerAngle_deg", "deg"), "torque_driver": ("DriverTorque", "Nm")}
pytestmark = pytest.mark.slow


def hsc(args, cwd, check=True):
    env = {**os.environ, "HSC_PROGRESS": "0", "PYTHONUNBUFFERED": "1"}
    proc = subprocess.run([sys.executable, "-m", "pipeline.cli", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=900, env=env)
    if check:
        assert proc.returncode == 0, f"hsc {' '.join(args)}:\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    return proc


@pytest.fixture(scope="module")
def synthetic_source(tmp_path_factory):
    """A small synthetic experiment (4 curves), generated once: the raw material of the lab's logs."""
    from pipeline.config import parse_params
    from pipeline.synth.generate import generate_experiment

    raw = yaml.safe_load((ROOT / "params.yaml").read_text())
    raw["synth"]["scale"] = "small"
    raw["road"]["directions"] = raw["synth"]["scales"]["small"]["directions"]
    raw["synth"]["scales"]["small"]["n_day2_r3l5"] = 4
    raw["synth"]["scales"]["small"]["n_day2_cutters"] = 5
    out = tmp_path_factory.mktemp("synthetic_source")
    generate_experiment(parse_params(raw), out, workers=2)
    return out, raw["road"]["directions"]


def _lab_logs(source: Path, raw_dir: Path, with_manual: bool) -> pd.DataFrame:
    """The lab's runs.csv + participants.csv + logs; returns the lab manifest with the source run of each row."""
    from pipeline.schema import read_run

    runs = pd.read_csv(source / "runs.csv", dtype=str, keep_default_na=False)
    parts = pd.read_csv(source / "participants.csv", dtype=str, keep_default_na=False)
    day2 = sorted(set(runs.loc[runs["day"] == "2", "participant"]), key=int)
    group_of = {p: GROUPS[i % 3] for i, p in enumerate(day2)}
    rows = []
    for i, rec in enumerate(runs.to_dict("records")):
        if rec["day"] == "1" and not with_manual:
            continue
        if rec["day"] == "2" and rec["hcr"] not in HCR_NAMES:
            continue
        if rec["participant"] not in group_of:
            continue
        df, _ = read_run(source / rec["file"])
        lab = pd.DataFrame({(COLUMNS[c][0] if c in COLUMNS else c): df[c].to_numpy(np.float64) for c in df.columns})
        lab["Time_ms"] = df["t"].to_numpy(np.float64) * 1000.0
        lab["SteerAngle_deg"] = np.degrees(df["steer"].to_numpy(np.float64))
        name = f"logs/{'csv' if i % 2 else 'parquet'}/run_{i:03d}.{'csv' if i % 2 else 'parquet'}"
        (raw_dir / name).parent.mkdir(parents=True, exist_ok=True)
        lab.to_csv(raw_dir / name, index=False) if i % 2 else lab.to_parquet(raw_dir / name)
        day2_run = rec["day"] == "2"
        rows.append({"file": name, "participant": rec["participant"], "day": rec["day"],
                     "hcr": HCR_NAMES[rec["hcr"]] if day2_run else "",
                     "ff": FF_NAMES[float(rec["ff"])] if day2_run else "",
                     "trial": rec["trial"], "training": rec["training"], "source_file": rec["file"]})
    manifest = pd.DataFrame(rows)
    manifest.drop(columns="source_file").to_csv(raw_dir / "runs.csv", index=False)
    lab_parts = parts[parts["participant"].isin(group_of)].assign(group=lambda d: d["participant"].map(group_of))
    lab_parts.to_csv(raw_dir / "participants.csv", index=False)
    return manifest


def _questionnaires(raw_dir: Path, participants: pd.DataFrame) -> pd.DataFrame:
    rng = np.random.default_rng(7)
    rows = []
    for rec in participants.to_dict("records"):
        for hcr in HCR_NAMES.values():
            for ff in FF_NAMES.values():
                rows.append({"participant": rec["participant"], "group": rec["group"], "manual_class": "R3L5",
                             "hcr": hcr, "ff": ff, "cars": int(rng.integers(1, 11)), "confidence": "A",
                             **{f"q{k}": int(rng.integers(-2, 3)) for k in range(1, 10)}})
    table = pd.DataFrame(rows)
    table.to_csv(raw_dir / "questionnaires.csv", index=False)
    return table


def _make_project(tmp: Path, source: Path, directions: str, with_manual: bool):
    proj = tmp / "lab"
    hsc(["init", str(proj)], cwd=tmp)
    params = yaml.safe_load((proj / "params.yaml").read_text())
    assert params["experiment"]["source"] == "manifest"
    manifest = _lab_logs(source, proj / "data/raw", with_manual)
    participants = pd.read_csv(proj / "data/raw/participants.csv", dtype=str)
    questionnaires = _questionnaires(proj / "data/raw", participants)
    params["design"] = {"groups": GROUPS, "within": {"hcr": list(HCR_NAMES.values()), "ff": [0.3, 0.8]},
                        "sessions": {"manual": 1 if with_manual else None, "haptic": 2},
                        "training": [{"hcr": "centre", "ff": 0.8}]}
    params["ingest"]["columns"] = {c: {"column": col, "unit": unit} for c, (col, unit) in COLUMNS.items()}
    params["road"]["directions"] = directions
    params["sim"]["enabled"] = False
    (proj / "params.yaml").write_text(yaml.safe_dump(params, sort_keys=False))
    return proj, manifest, questionnaires


@pytest.fixture(scope="module")
def lab_project(synthetic_source, tmp_path_factory):
    source, directions = synthetic_source
    proj, manifest, questionnaires = _make_project(tmp_path_factory.mktemp("lab"), source, directions, with_manual=True)
    log = hsc(["run"], cwd=proj).stdout
    return proj, manifest, questionnaires, source, log


def test_graph_and_stages_of_the_lab(lab_project):
    proj, *_ , log = lab_project
    assert "synth" not in log.split("stage(s) ran:")[-1]
    assert not (proj / "data/raw/synthetic").exists()
    dvc = yaml.safe_load((proj / "dvc.yaml").read_text())
    assert "synth" not in dvc["stages"] and "simulate" not in dvc["stages"]
    assert "data/raw/runs.csv" in dvc["stages"]["ingest"]["cmd"]


def test_condition_table_equals_an_independent_aggregation(lab_project):
    """The lab's condition table = the medians, per cell, of the curve metrics of the same logs in canonical form."""
    proj, manifest, _, source, _ = lab_project
    cond = pd.read_csv(proj / "data/processed/condition_metrics.csv", dtype={"participant": str})
    assert sorted(cond["group"].unique()) == sorted(GROUPS)
    assert sorted(cond["hcr"].unique()) == sorted(HCR_NAMES.values())
    assert sorted(cond["ff"].unique()) == [0.3, 0.8]
    # the training run (centre, 0.8, training) is not in the table: every cell comes from measured runs only
    curves = pd.read_parquet(proj / "data/processed/curve_metrics.parquet")
    assert curves["training"].astype(bool).any()
    # independent: metrics of the canonical (unconverted) source logs, relabelled, aggregated by pandas
    from pipeline.config import parse_params
    from pipeline.metrics.tables import compute_metrics
    from pipeline.road.geometry import road_from_config

    params = parse_params(yaml.safe_load((proj / "params.yaml").read_text()))
    measured = manifest[(manifest["day"] == "2") & (manifest["training"].isin(["0", "false", "False"]))]
    files = [source / f for f in measured["source_file"]]
    table, _ = compute_metrics(files, params.metrics, params.segment, road_from_config(params.road), params.road.lane_width_m,
                               params.road.car_width_m, params.metrics.conflict_definition, 1)
    table = table[table["complete"].astype(bool)] if "complete" in table else table
    table = table.assign(hcr=table["hcr"].map(HCR_NAMES), ff=table["ff"].map({0.5: 0.3, 0.92: 0.8}))
    expected = table.groupby(["participant", "hcr", "ff", "direction", "phase"])["driver_torque_nm"].median()
    got = cond.set_index(["participant", "hcr", "ff", "direction", "phase"])["driver_torque_nm"]
    assert len(got) == len(expected)
    assert np.allclose(got.reindex(expected.index).to_numpy(), expected.to_numpy(), rtol=1e-4, atol=1e-6)


def test_anova_equals_independent_computations(lab_project):
    proj = lab_project[0]
    cond = pd.read_csv(proj / "data/processed/condition_metrics.csv", dtype={"participant": str})
    anova = pd.read_csv(proj / "reports/tables/objective_anova.csv")
    sub = cond[(cond["direction"] == "left") & (cond["phase"] == "curve")]
    rows = anova[(anova["measure"] == "driver_torque_nm") & (anova["direction"] == "left") & (anova["phase"] == "curve")]
    # between effect = one-way ANOVA of the participants' means over all within cells
    means = sub.groupby(["participant", "group"])["driver_torque_nm"].mean().reset_index()
    f, p = stats.f_oneway(*[g["driver_torque_nm"].to_numpy() for _, g in means.groupby("group")])
    group_row = rows[rows["effect"] == "group"].iloc[0]
    assert group_row["F"] == pytest.approx(f, rel=1e-6) and group_row["p"] == pytest.approx(p, rel=1e-6)
    assert (group_row["df1"], group_row["df2"]) == (2, means["participant"].nunique() - 3)
    # within effect of hcr (equal group sizes): pingouin's mixed ANOVA on the data averaged over ff
    pg = pytest.importorskip("pingouin")
    over_ff = sub.groupby(["participant", "group", "hcr"])["driver_torque_nm"].mean().reset_index()
    ref = pg.mixed_anova(over_ff, dv="driver_torque_nm", within="hcr", between="group", subject="participant")
    hcr_row = rows[rows["effect"] == "hcr"].iloc[0]
    assert hcr_row["F"] == pytest.approx(float(ref.loc[ref["Source"] == "hcr", "F"].iloc[0]), rel=1e-6)


def test_kruskal_wallis_over_three_groups_equals_scipy(lab_project):
    proj, _, questionnaires, *_ = lab_project
    kw = pd.read_csv(proj / "reports/tables/subjective_kruskal.csv")
    row = kw[(kw["measure"] == "cars") & (kw["hcr"] == "wide") & (kw["ff"] == 0.3)].iloc[0]
    cell = questionnaires[(questionnaires["hcr"] == "wide") & (questionnaires["ff"] == "0.30")]
    h, p = stats.kruskal(*[g["cars"].to_numpy() for _, g in cell.groupby("group")])
    assert row["H"] == pytest.approx(h, rel=1e-9) and row["p"] == pytest.approx(p, rel=1e-9)
    assert row["df"] == 2


def test_report_describes_the_lab_experiment(lab_project):
    proj = lab_project[0]
    html = (proj / "reports/index.html").read_text()
    for name in [*GROUPS, *HCR_NAMES.values()]:
        assert name in html, name
    body = html.split("id=\"parameters\"")[0] if "id=\"parameters\"" in html else html
    for thesis_only in ["curve_cutters", "13 of 16"]:
        assert thesis_only not in html, thesis_only
    for thesis_only in ["Personalised"]:  # may appear in the parameter listing (synth defaults), not in the text
        assert thesis_only not in body, thesis_only


def test_undeclared_group_is_an_error_naming_the_row(lab_project, tmp_path):
    import shutil

    proj = tmp_path / "typo"
    shutil.copytree(lab_project[0] / "data/raw", proj / "data/raw")
    shutil.copy(lab_project[0] / "params.yaml", proj / "params.yaml")
    parts = pd.read_csv(proj / "data/raw/participants.csv", dtype=str)
    parts.loc[0, "group"] = "Novice"
    parts.to_csv(proj / "data/raw/participants.csv", index=False)
    res = hsc(["ingest"], cwd=proj, check=False)
    assert res.returncode != 0
    assert "group 'Novice'" in res.stderr and "design.groups" in res.stderr and "row" in res.stderr


def test_project_without_a_manual_session(synthetic_source, tmp_path):
    source, directions = synthetic_source
    proj, manifest, _ = _make_project(tmp_path, source, directions, with_manual=False)
    params = yaml.safe_load((proj / "params.yaml").read_text())
    params["experiment"]["questionnaires"] = None
    (proj / "params.yaml").write_text(yaml.safe_dump(params, sort_keys=False))
    out = hsc(["run"], cwd=proj).stdout
    ran = out.split("stage(s) ran:")[-1]
    assert "classify" not in ran and "hcr" not in ran and "subjective" not in ran
    assert "objective" in ran and (proj / "reports/tables/objective_anova.csv").exists()
    assert (proj / "reports/index.html").exists()
