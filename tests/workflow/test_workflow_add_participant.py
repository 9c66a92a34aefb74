"""`hsc add-participant` is all or nothing: relative paths kept, design checked first, staging no reader sees, retry after a kill."""

import importlib.util
import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import scipy.stats

from pipeline.errors import PipelineError
from pipeline.experiment import DesignConfig
from pipeline.ingest.config import Config as IngestConfig
from pipeline.ingest.canonical import find_manifests, ingest_manifest
from pipeline.ingest.manifest import read_manifest
from pipeline.road.config import Config as RoadConfig
from pipeline.workflow.add_participant import add_participant, existing_participants, staging_folder

ROOT = Path(__file__).resolve().parents[2]
HEADER = "file,day,hcr,ff,trial,training\n"


def _helper():
    spec = importlib.util.spec_from_file_location("hsc_test_drive_add", ROOT / "tests" / "ingest" / "drive_helper.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def logs_bytes(tmp_path_factory):
    """A manual (day-1) and a haptic (day-2) log, different content, both to be named run1.parquet."""
    helper = _helper()
    folder = tmp_path_factory.mktemp("logs_src")
    helper.drive_log(duration_s=27.0, haptic=False, seed=1).to_parquet(folder / "manual.parquet", index=False)
    helper.drive_log(duration_s=27.0, haptic=True, seed=2).to_parquet(folder / "haptic.parquet", index=False)
    return {"manual": (folder / "manual.parquet").read_bytes(), "haptic": (folder / "haptic.parquet").read_bytes()}


@pytest.fixture
def project(tmp_path, logs_bytes):
    """An experiment with participant 1 in the main manifest, and participant 900's incoming logs."""
    raw = tmp_path / "data/raw"
    raw.mkdir(parents=True)
    (raw / "existing.parquet").write_bytes(logs_bytes["manual"])
    (raw / "runs.csv").write_text("file,participant,day,hcr,ff,trial,training\nexisting.parquet,1,1,,,1,0\n")
    (raw / "participants.csv").write_text("participant,group\n1,R3L5\n")
    (raw / "added").mkdir()
    incoming = tmp_path / "incoming"
    for day, kind in (("day-1", "manual"), ("day-2", "haptic")):
        (incoming / day).mkdir(parents=True)
        (incoming / day / "run1.parquet").write_bytes(logs_bytes[kind])
    (incoming / "runs.csv").write_text(HEADER + "day-1/run1.parquet,1,,,1,0\nday-2/run1.parquet,2,R3L5,0.92,1,0\n")
    return tmp_path


def _add(proj, group="R3L5", design=None, logs=None, pid="900"):
    return add_participant(pid, group, logs or proj / "incoming", main_manifest=proj / "data/raw/runs.csv",
                           added_dir=proj / "data/raw/added", ingest_cfg=IngestConfig(workers=1), road_cfg=RoadConfig(directions="L"),
                           design=design)


def _nothing_added(proj, pid="900"):
    added = proj / "data/raw/added"
    assert sorted(p.name for p in added.iterdir()) == []
    assert find_manifests(added) == []  # the ingest sees nothing
    assert pid not in existing_participants(proj / "data/raw/runs.csv", added)
    assert not staging_folder(added, pid).exists()


def test_sub_folders_are_kept_and_same_names_do_not_clash(project, logs_bytes):
    folder = _add(project)
    assert folder == project / "data/raw/added/900"
    assert (folder / "logs/day-1/run1.parquet").read_bytes() == logs_bytes["manual"]
    assert (folder / "logs/day-2/run1.parquet").read_bytes() == logs_bytes["haptic"]
    runs = read_manifest(folder / "runs.csv", design=DesignConfig())
    assert [r.error for r in runs] == [None, None]
    assert [r.path for r in runs] == [folder / "logs/day-1/run1.parquet", folder / "logs/day-2/run1.parquet"]
    assert [(r.meta.day, r.meta.condition, r.meta.group) for r in runs] == [
        (1, {"hcr": None, "ff": None}, "R3L5"), (2, {"hcr": "R3L5", "ff": 0.92}, "R3L5")]
    assert not staging_folder(project / "data/raw/added", "900").exists()
    assert not (project / "data/raw/.staging").exists()
    # the ingest of main + added manifests gets both runs, each from its own log
    out = project / "out"
    summary = ingest_manifest([project / "data/raw/runs.csv", *find_manifests(project / "data/raw/added")], None, out,
                              IngestConfig(workers=1), RoadConfig(directions="L"), progress=False)
    assert summary.ok, summary.text()
    index = pd.read_csv(out / "index.csv", dtype={"participant": str})
    mine = index[index.participant == "900"].sort_values("day")
    assert mine["source_file"].tolist() == ["logs/day-1/run1.parquet", "logs/day-2/run1.parquet"]


def test_group_typo_is_an_error_before_copying(project):
    with pytest.raises(PipelineError, match=r"group 'R3l5' is not one of the design's groups \(R3L5, curve_cutters\)"):
        _add(project, group="R3l5")
    _nothing_added(project)


def test_group_checked_against_the_declared_design(project):
    design = DesignConfig(groups=["young", "old"], within={"hcr": ["R4L4", "R3L5", "R2L1", "Personalised"], "ff": [0.5, 0.92]},
                          training=[])
    with pytest.raises(PipelineError, match=r"group 'R3L5' is not one of the design's groups \(young, old\)"):
        _add(project, design=design)
    folder = _add(project, group="old", design=design)
    assert pd.read_csv(folder / "participants.csv")["group"].tolist() == ["old"]


@pytest.mark.parametrize("row, message", [
    ("day-2/run1.parquet,2,R3l5,0.92,1,0", r"incoming/runs.csv, row 2, column 'hcr': hcr 'R3l5' is not a level of hcr \(declared: R4L4, R3L5, R2L1, Personalised\)"),
    ("day-2/run1.parquet,2,R3L5,0.9,1,0", r"row 2, column 'ff': ff '0.9' is not a level of ff \(declared: 0.5, 0.92\)"),
    ("day-2/run1.parquet,3,R3L5,0.92,1,0", r"row 2, column 'day': day '3' is not a session of the design \(declared: manual = day 1, haptic = day 2\)"),
    ("day-2/run1.parquet,1,R3L5,0.92,1,0", r"row 2, column 'hcr': hcr 'R3L5' on the manual session"),
    ("../outside.parquet,2,R3L5,0.92,1,0", r"row 2, column 'file': log '../outside.parquet' is not inside the logs folder"),
    ("day-1/run1.parquet,2,R3L5,0.92,1,0", r"rows \[1, 2\] name the same log 'day-1/run1.parquet'"),
])
def test_manifest_rows_checked_before_copying(project, row, message):
    (project / "outside.parquet").write_bytes(b"x")
    (project / "incoming/runs.csv").write_text(HEADER + "day-1/run1.parquet,1,,,1,0\n" + row + "\n")
    with pytest.raises(PipelineError, match=message):
        _add(project)
    _nothing_added(project)


def test_levels_written_as_declared(project):
    (project / "incoming/runs.csv").write_text(HEADER + "./day-1/run1.parquet,1.0,,,1,0\nday-2/run1.parquet,2,R3L5,0.920,1,0\n")
    folder = _add(project)
    written = pd.read_csv(folder / "runs.csv", dtype=str, keep_default_na=False)
    assert written[["file", "day", "ff"]].values.tolist() == [["logs/day-1/run1.parquet", "1", ""], ["logs/day-2/run1.parquet", "2", "0.92"]]


def test_a_run_failing_validation_adds_nothing(project):
    bad = pd.read_parquet(project / "incoming/day-2/run1.parquet").drop(columns=["steer"])
    bad.to_parquet(project / "incoming/day-2/run1.parquet", index=False)
    with pytest.raises(PipelineError, match=r"1 run\(s\) failed validation:\n  .*incoming/day-2/run1.parquet.*'steer'"):
        _add(project)
    _nothing_added(project)


# A process that adds participant 900 through `hsc add-participant` and is stopped (by the
# signal given) right after the first log was copied.
STOPPED_ADD = textwrap.dedent("""
    import os, shutil, signal, sys
    from pipeline.cli import main

    copy2, copies = shutil.copy2, []

    def copy_then_stop(src, dst, **kw):
        copies.append(copy2(src, dst, **kw))
        if len(copies) == 1:
            os.kill(os.getpid(), getattr(signal, sys.argv[1]))
        return copies[-1]

    shutil.copy2 = copy_then_stop
    sys.exit(main(["add-participant", "--id", "900", "--group", "R3L5", "--logs", "incoming", "--no-run"]))
""")


def _stopped_add(project, signame):
    script = project / "stopped_add.py"
    script.write_text(STOPPED_ADD)
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, str(script), signame], cwd=project, env=env, capture_output=True, text=True, timeout=120)


def test_killed_add_leaves_nothing_visible_and_a_retry_works(project, logs_bytes):
    proc = _stopped_add(project, "SIGKILL")
    assert proc.returncode == -signal.SIGKILL
    staging = staging_folder(project / "data/raw/added", "900")
    assert (staging / "logs/day-1/run1.parquet").exists()  # the killed add's leftover ...
    assert sorted(p.name for p in (project / "data/raw/added").iterdir()) == []  # ... is not where readers look
    assert find_manifests(project / "data/raw/added") == []
    assert "900" not in existing_participants(project / "data/raw/runs.csv", project / "data/raw/added")
    folder = _add(project)  # the retry
    assert (folder / "logs/day-2/run1.parquet").read_bytes() == logs_bytes["haptic"]
    assert not staging.exists()


@pytest.mark.parametrize("signame, status", [("SIGTERM", 143), ("SIGINT", 130)])
def test_stopped_add_cleans_up(project, signame, status):
    proc = _stopped_add(project, signame)
    assert proc.returncode == status, proc.stderr
    assert proc.stderr.strip().splitlines() == [
        f"hsc add-participant: stopped by {signame}: worker processes stopped, unfinished files removed; run it again to finish"]
    _nothing_added(project)
    assert not (project / "data/raw/.staging").exists()


# -- answers (questionnaires) added with the logs -------------------------------------------------
# A lab design unlike the thesis's: its own factor and group names, roles declared.
LAB_PARAMS = textwrap.dedent("""
    experiment: {source: manifest, manifest: data/raw/runs.csv, questionnaires: data/raw/questionnaires.csv}
    design:
      groups: [early, late]
      within: {path: [inner, centre, outer], gain: [0.5, 0.92]}
      roles: {reference: path, gain: gain}
      sessions: {manual: 1, haptic: 2}
      training: []
    ingest: {workers: 1}
    road: {directions: L}
""")
LAB = DesignConfig(groups=["early", "late"], within={"path": ["inner", "centre", "outer"], "gain": [0.5, 0.92]},
                   roles={"reference": "path", "gain": "gain"}, training=[])
LAB_HEADER = "file,day,path,gain,trial,training\n"
ITEMS = [f"q{i}" for i in range(1, 10)]


def _answers(participants: dict, seed: int) -> pd.DataFrame:
    """Complete random answers of each participant (id -> group) at the 6 conditions of LAB."""
    rng = np.random.default_rng(seed)
    rows = [{"participant": pid, "group": group, "path": path, "gain": gain,
             "cars": int(rng.integers(1, 11)), "confidence": "ABC"[int(rng.integers(0, 3))],
             **{q: int(rng.integers(-2, 3)) for q in ITEMS}}
            for pid, group in participants.items() for path in LAB.within["path"] for gain in ("0.5", "0.92")]
    return pd.DataFrame(rows)


@pytest.fixture
def lab(tmp_path, logs_bytes):
    """A lab project (params.yaml, 6 participants with answers, one manual run) and participant 900's logs and answers."""
    raw = tmp_path / "data/raw"
    raw.mkdir(parents=True)
    (tmp_path / "params.yaml").write_text(LAB_PARAMS)
    (raw / "existing.parquet").write_bytes(logs_bytes["manual"])
    (raw / "runs.csv").write_text("file,participant,day,path,gain,trial,training\nexisting.parquet,1,1,,,1,0\n")
    main = {i: ("early" if i <= 3 else "late") for i in range(1, 7)}
    pd.DataFrame({"participant": list(main), "group": list(main.values())}).to_csv(raw / "participants.csv", index=False)
    _answers(main, seed=5).to_csv(raw / "questionnaires.csv", index=False)
    (raw / "added").mkdir()
    incoming = tmp_path / "incoming"
    for day, kind in (("day-1", "manual"), ("day-2", "haptic")):
        (incoming / day).mkdir(parents=True)
        (incoming / day / "run1.parquet").write_bytes(logs_bytes[kind])
    (incoming / "runs.csv").write_text(LAB_HEADER + "day-1/run1.parquet,1,,,1,0\nday-2/run1.parquet,2,centre,0.92,1,0\n")
    _answers({900: "late"}, seed=9).to_csv(tmp_path / "answers.csv", index=False)
    return tmp_path


def _lab_add(proj, answers="answers.csv", pid="900", group="late"):
    return add_participant(pid, group, proj / "incoming", main_manifest=proj / "data/raw/runs.csv", added_dir=proj / "data/raw/added",
                           ingest_cfg=IngestConfig(workers=1), road_cfg=RoadConfig(directions="L"), design=LAB,
                           questionnaires=proj / answers if isinstance(answers, str) else answers,
                           main_questionnaires=proj / "data/raw/questionnaires.csv")


def test_added_answers_are_in_the_kruskal_and_friedman_tables(lab, monkeypatch, capsys):
    from pipeline.cli import main

    monkeypatch.chdir(lab)
    assert main(["add-participant", "--id", "900", "--group", "late", "--logs", "incoming", "--questionnaires", "answers.csv",
                 "--no-run"]) == 0
    assert "added participant 900 (late) with answers" in capsys.readouterr().out
    assert (lab / "data/raw/added/900/questionnaires.csv").read_bytes() == (lab / "answers.csv").read_bytes()
    # participant 901 comes without answers: in the groups' counts, a non-respondent
    (lab / "incoming/questionnaires.csv").unlink(missing_ok=True)
    assert main(["add-participant", "--id", "901", "--group", "late", "--logs", "incoming", "--no-run"]) == 0
    assert "901 (late) without answers (a non-respondent)" in capsys.readouterr().out
    assert main(["subjective", "--out-dir", "reports"]) == 0
    assert "group late: 1 of 5 participant(s) without answers (non-respondents): 901" in capsys.readouterr().out

    # the reference: every answer, the main file's and the added one's, with plain pandas and scipy
    everyone = pd.concat([pd.read_csv(lab / "data/raw/questionnaires.csv"), pd.read_csv(lab / "answers.csv")], ignore_index=True)
    everyone["usefulness"] = everyone[["q1", "q3", "q5", "q7", "q9"]].mean(axis=1)
    kruskal = pd.read_csv(lab / "reports/tables/subjective_kruskal.csv")
    friedman = pd.read_csv(lab / "reports/tables/subjective_friedman.csv")
    for measure in ("cars", "usefulness"):
        for gain in (0.5, 0.92):
            cell = everyone[(everyone["path"] == "outer") & (everyone["gain"] == gain)]
            h, p = scipy.stats.kruskal(*(cell.loc[cell["group"] == g, measure] for g in ("early", "late")))
            row = kruskal[(kruskal["measure"] == measure) & (kruskal["path"] == "outer") & (kruskal["gain"] == gain)].iloc[0]
            assert (row["H"], row["p"], row["n_early"], row["n_late"]) == (pytest.approx(h, rel=1e-12), pytest.approx(p, rel=1e-12), 3, 4)
            wide = everyone[everyone["gain"] == gain].pivot(index="participant", columns="path", values=measure)
            chi2, p = scipy.stats.friedmanchisquare(wide["inner"], wide["centre"], wide["outer"])
            row = friedman[(friedman["measure"] == measure) & (friedman["group"] == "all") & (friedman["gain"] == gain)].iloc[0]
            assert (row["chi2"], row["p"], row["n"]) == (pytest.approx(chi2, rel=1e-12), pytest.approx(p, rel=1e-12), 7)
            assert (row["across"], row["across_reason"]) == ("path", "role")
    scores = pd.read_csv(lab / "reports/tables/subjective_scores.csv")
    assert sorted(scores["participant"].unique()) == [1, 2, 3, 4, 5, 6, 900]


def _bad_item(df):
    df.loc[4, "q3"] = "5"
    return r"answers.csv, row 5, column 'q3': q3 = '5' is out of range: must be an integer from -2 to 2"


def _bad_level(df):
    df.loc[2, "path"] = "middle"
    return r"row 3, column 'path': unknown path 'middle': the design declares inner, centre, outer"


def _other_participant(df):
    df.loc[1, "participant"] = "17"
    return r"row 2, column 'participant': participant '17' differs from --id 900"


def _other_group(df):
    df["group"] = "early"
    return r"participant 900 is in group 'early' here but 'late' in participants.csv"


def _missing_condition(df):
    return df.drop(index=3), r"participant 900 has no row for condition\(s\) centre-0.92"


def _no_factor_column(df):
    return df.drop(columns="gain"), r"missing column\(s\) gain"


@pytest.mark.parametrize("corrupt", [_bad_item, _bad_level, _other_participant, _other_group, _missing_condition, _no_factor_column])
def test_a_bad_answer_file_adds_nothing_and_a_retry_works(lab, logs_bytes, corrupt):
    good = pd.read_csv(lab / "answers.csv", dtype=str, keep_default_na=False)
    bad = good.copy()
    result = corrupt(bad)
    bad, message = result if isinstance(result, tuple) else (bad, result)
    bad.to_csv(lab / "answers.csv", index=False)
    with pytest.raises(PipelineError, match=message):
        _lab_add(lab)
    _nothing_added(lab)  # the logs neither
    good.to_csv(lab / "answers.csv", index=False)
    folder = _lab_add(lab)  # the retry
    assert (folder / "logs/day-2/run1.parquet").read_bytes() == logs_bytes["haptic"]
    assert pd.read_csv(folder / "questionnaires.csv", dtype=str, keep_default_na=False).equals(good)


def test_a_failing_run_adds_no_answers_either(lab):
    bad = pd.read_parquet(lab / "incoming/day-2/run1.parquet").drop(columns=["steer"])
    bad.to_parquet(lab / "incoming/day-2/run1.parquet", index=False)
    with pytest.raises(PipelineError, match=r"1 run\(s\) failed validation"):
        _lab_add(lab)
    _nothing_added(lab)


def test_answers_in_the_logs_folder_are_taken(lab):
    (lab / "answers.csv").rename(lab / "incoming/questionnaires.csv")
    folder = _lab_add(lab, answers=None)
    assert (folder / "questionnaires.csv").read_bytes() == (lab / "incoming/questionnaires.csv").read_bytes()
    assert not (folder / "logs/questionnaires.csv").exists()  # not a log: only runs.csv's files are copied


def test_answers_of_an_id_already_answered_are_refused(lab):
    _answers({900: "late"}, seed=1).to_csv(lab / "data/raw/questionnaires.csv", mode="a", header=False, index=False)
    with pytest.raises(PipelineError, match=r"participant 900 already has answers in .*questionnaires.csv"):
        _lab_add(lab)
    _nothing_added(lab)
    assert _lab_add(lab, answers=False) == lab / "data/raw/added/900"  # without answers it can be added


def test_questionnaires_refused_when_the_experiment_has_none(lab, monkeypatch):
    from pipeline.cli import main

    (lab / "params.yaml").write_text(LAB_PARAMS.replace("questionnaires: data/raw/questionnaires.csv", "questionnaires: null"))
    monkeypatch.chdir(lab)
    assert main(["add-participant", "--id", "900", "--group", "late", "--logs", "incoming", "--questionnaires", "answers.csv",
                 "--no-run"]) == 2
    _nothing_added(lab)


def test_n12_an_id_longer_than_64_characters_is_refused_before_anything_is_written(project):
    """Issue 26, N12: a 230-character id used to be added, then every run failed (ENAMETOOLONG)."""
    with pytest.raises(PipelineError, match="230 characters: at most 64"):
        _add(project, pid="9" * 230)
    _nothing_added(project, pid="9" * 230)
    assert _add(project, pid="9" * 64).name == "9" * 64  # the limit itself is fine


def test_n13_info_group_contradicting_group_is_an_error(project):
    """Issue 26, N13: `--group R3L5 --info group=R3l5` printed "added (R3L5)" but wrote R3l5."""
    def add(info):
        return add_participant("900", "R3L5", project / "incoming", main_manifest=project / "data/raw/runs.csv",
                               added_dir=project / "data/raw/added", ingest_cfg=IngestConfig(workers=1),
                               road_cfg=RoadConfig(directions="L"), info=info)

    with pytest.raises(PipelineError, match="--info group=R3l5 contradicts --group R3L5"):
        add({"group": "R3l5", "age": "31"})
    _nothing_added(project)
    with pytest.raises(PipelineError, match="--info participant=901 contradicts --id 900"):
        add({"participant": "901"})
    folder = add({"group": "R3L5", "age": "31"})  # the same group said twice: one group column
    written = pd.read_csv(folder / "participants.csv", dtype=str)
    assert list(written.columns) == ["participant", "group", "age"] and written["group"].tolist() == ["R3L5"]
