"""The report describes what was analysed, and reads well in a real headless browser."""

import base64
import io
import json
import os
import re
import shutil
import subprocess
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest
from PIL import Image

from pipeline.config import parse_params
from pipeline.report.build import build_report, provenance

ROOT = Path(__file__).resolve().parents[2]
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync"]
PARAMS = {
    "design": {"groups": ["A", "B"], "within": {"hcr": ["X", "Y", "Z"], "ff": [0.3, 0.7]}},
    "segment": {"prepositioning_s": 4.0, "curve_s": 7.5},
    "classify": {"band_m": 0.15},
    "metrics": {"weber_fraction": 0.2, "aggregate": "mean"},
    "stats": {"correction": "gg", "alpha": 0.01},
}


def _figure(path: Path, width_in: float, color="red") -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(width_in, 3))
    ax.plot([0, 1], [0, 1], color=color, lw=8)
    fig.savefig(path, dpi=200)
    plt.close(fig)


def _make_project(root: Path, synthetic: bool) -> None:
    (root / "reports/tables").mkdir(parents=True)
    (root / "data/processed/runs").mkdir(parents=True)
    pd.DataFrame({"measure": ["cars"], "hcr": ["X"], "ff": [0.7], "H": [5.25], "df": [1], "p": [0.0236], "sig": ["*"]}).to_csv(
        root / "reports/tables/subjective_kruskal.csv", index=False)
    pd.DataFrame([dict(measure="conflict_time_pct", direction="left", phase="curve", effect="hcr", F=62.9412, df1=2, df2=8,
                       p=1e-6, pes=0.6789, eps_gg=0.8, df1_gg=1.6, df2_gg=6.4, p_gg=2e-5, eps_hf=1.0, p_hf=1e-6,
                       correction="gg")]).to_csv(root / "reports/tables/objective_anova.csv", index=False)
    ids = ["1", "2", "3", "4", "5", "6"]
    runs = pd.DataFrame({"run_id": [f"r{i}_{d}" for i in ids for d in (1, 2)], "participant": [i for i in ids for _ in (1, 2)],
                         "day": [1, 2] * 6, "synthetic": synthetic})
    runs = runs[~((runs["participant"] == "6") & (runs["day"] == 2))]  # participant 6: manual session only
    runs.to_csv(root / "data/processed/runs/index.csv", index=False)
    pd.DataFrame({"participant": ids, "group": ["A", "A", "A", "B", "B", "none"], "age": [20, 30, 40, 50, 60, 70],
                  "gender": ["f", "m", "f", "m", "m", "f"], "licence_years": [2, 4, 6, 8, 10, 12]}).to_csv(
        root / "data/raw/participants.csv", index=False) if (root / "data/raw").mkdir(parents=True) is None else None
    pd.DataFrame({"participant": ["1", "2", "4", "5"], "group": ["A", "A", "B", "B"], "hcr": "X", "ff": 0.3,
                  "cars": [5, None, 7, 8]}).to_csv(root / "data/raw/questionnaires.csv", index=False)
    _figure(root / "reports/figures/cars.png", 12)  # 2400 px wide: downscaled
    for i in range(7):  # a folder of many similar figures: a gallery of half-width thumbnails
        _figure(root / f"reports/figures/simulation/sim_a__hcr_b__k0p{i}.png", 6, color="blue")


def _build(root: Path, params: dict) -> tuple[Path, str]:
    out = root / "reports/index.html"
    text = build_report(root, parse_params(params), out)
    out.write_text(text)
    return out, text


def test_stale_table_is_flagged(tmp_path):
    _make_project(tmp_path, synthetic=False)
    table = tmp_path / "reports/tables/subjective_kruskal.csv"
    q = tmp_path / "data/raw/questionnaires.csv"
    old = time.time() - 100
    os.utime(table, (old, old))
    info = provenance(table, tmp_path)
    assert info["stage"] == "subjective"
    assert "data/raw/questionnaires.csv" in info["stale"]
    os.utime(q, (old - 100, old - 100))
    assert "data/raw/questionnaires.csv" not in provenance(table, tmp_path)["stale"]


def test_generic_report_describes_this_experiment(tmp_path):
    _make_project(tmp_path, synthetic=False)
    _, text = _build(tmp_path, PARAMS)
    # (other sections' package defaults still name the thesis's levels: leave the params dump out)
    described = text[:text.index('<h2 id="parameters">')]
    for thesis in ("Ghys", "13 of 16", "R3L5", "curve_cutters", "R4L4"):
        assert thesis not in described
    assert "<span class=\"real\">REAL</span> 11 runs of 6 participants" in text
    # respondents per group counted from the questionnaire file against participants.csv
    assert "A: 2 of 3 participants in participants.csv (<b>incomplete</b>); B: 2 of 2 participants in participants.csv." in text
    assert "1 answer cells are empty" in text
    # Methods from the parameter values used
    assert "a 4.0 s prepositioning phase and a 7.5 s curve phase" in text
    assert "centreline band ±0.15 m" in text and "w = 0.2" in text and "by their mean" in text
    assert "hcr (X, Y, Z) × ff (0.3, 0.7)" in text and "groups: A, B" in text
    # sample, group A of the haptic session: ages 20, 30, 40 -> median 30 [25, 35] (type 7), mean 30.0 (SD 10.0)
    assert "<td>haptic (day 2)</td><td>A</td><td>3</td><td>30 [25, 35]</td><td>30.0 (10.0)</td>" in text
    # manual session: all 6, incl. participant 6 (group none)
    assert "<td>manual (day 1)</td><td>none</td><td>1</td>" in text
    # the ANOVA in APA style, GG-corrected df, bold at p < alpha
    assert "<b>F(1.60, 6.40) = 62.94, p &lt; .001, ηp² = .68</b>" in text
    # numbered, captioned, CSV linked
    assert re.search(r"<b>Table \d+\.</b> Kruskal-Wallis tests between the driver groups", text)
    assert "href=\"tables/subjective_kruskal.csv\"" in text


def test_synthetic_logs_are_labelled_and_demo_template_adds_the_thesis_wording(tmp_path):
    _make_project(tmp_path, synthetic=True)
    shutil.copy(ROOT / "report_template.html.j2", tmp_path / "report_template.html.j2")
    _, text = _build(tmp_path, {**PARAMS, "report": {"template": "report_template.html.j2"}})
    assert "all 11 runs (6 participants) are marked synthetic" in text
    assert "Ghys" in text and "Appendix C" in text
    # figures from synthetic-log stages say so in their caption; the questionnaire figure does not
    assert re.search(r"<b>Figure \d+\.</b> SYNTHETIC DATA\. Offline simulation", text) is None  # simulation: model, not logs
    assert re.search(r"<b>Figure \d+\.</b> CARS rating", text)


def _embedded_widths(text: str) -> list[int]:
    widths = []
    for data in re.findall(r"src=\"data:image/(?:png|jpeg);base64,([^\"]+)\"", text):
        with Image.open(io.BytesIO(base64.b64decode(data))) as im:
            widths.append(im.size[0])
    return widths


def test_figures_are_downscaled_and_full_resolution_linked(tmp_path):
    _make_project(tmp_path, synthetic=False)
    _, text = _build(tmp_path, {**PARAMS, "report": {"figure_max_width_px": 800}})
    widths = _embedded_widths(text)
    assert len(widths) == 8
    assert max(widths) == 800  # the 2400 px figure
    assert sorted(widths)[:7] == [400] * 7  # gallery thumbnails (1200 px originals) at half width
    assert "href=\"figures/cars.png\"" in text and "href=\"figures/simulation/sim_a__hcr_b__k0p0.png\"" in text


PROBE = """<script>window.addEventListener('load', () => {
  const imgs = [...document.images];
  document.title = 'PROBE' + JSON.stringify({scroll: document.documentElement.scrollWidth,
    client: document.documentElement.clientWidth, images: imgs.length,
    broken: imgs.filter(i => !(i.complete && i.naturalWidth > 0)).map(i => i.alt)});
});</script></body>"""


@pytest.mark.skipif(CHROMIUM is None, reason="chromium not installed (make test installs it)")
def test_report_in_headless_chromium_at_1280px(tmp_path):
    _make_project(tmp_path, synthetic=True)
    out, text = _build(tmp_path, PARAMS)
    # every link resolves: files relative to the report, anchors to an id of the page
    ids = set(re.findall(r"id=\"([^\"]+)\"", text))
    for href in re.findall(r"href=\"([^\"]+)\"", text):
        if href.startswith("#"):
            assert href[1:] in ids, href
        else:
            assert (out.parent / href).is_file(), href
    probe = out.with_name("probe.html")
    probe.write_text(text.replace("</body>", PROBE))
    profile = tmp_path / "profile"
    dom = subprocess.run([CHROMIUM, *FLAGS, f"--user-data-dir={profile}", "--window-size=1280,900",
                          "--virtual-time-budget=5000", "--dump-dom", probe.as_uri()],
                         capture_output=True, text=True, timeout=120).stdout
    result = json.loads(re.search(r"<title>PROBE(.*?)</title>", dom).group(1).replace("&quot;", '"'))
    assert result["images"] == 8 and result["broken"] == []
    assert result["scroll"] <= result["client"], result  # no horizontal scrolling at 1280 px
    assert "5.25" in dom and "SYNTHETIC DATA" in dom
    shot = tmp_path / "shot.png"
    subprocess.run([CHROMIUM, *FLAGS, f"--user-data-dir={profile}", "--window-size=1280,6000",
                    f"--screenshot={shot}", out.as_uri()], capture_output=True, timeout=120)
    img = plt.imread(shot)
    red = (img[..., 0] > 0.8) & (img[..., 1] < 0.3) & (img[..., 2] < 0.3)
    assert red.sum() > 200  # the embedded figure's thick red line is on screen


# -- a lab's own design: its names, no thesis material ----------------------------------------------
#: What only the thesis's design or text would put in a report.
THESIS_TEXT = ("R4L4", "R3L5", "R2L1", "curve_cutters", "METHOD.md section", "Ghys", "the thesis")
LAB_DESIGN = {"groups": ["young", "old"], "within": {"reference": ["inner", "centre", "outer"], "gain": [0.2, 0.8]},
              "training": []}


def _lab_project(root: Path, roles: dict) -> dict:
    """A project made by ``hsc init`` whose params a lab edited to its design (``roles`` as given), with
    tables of its factors, and leftovers of an earlier design (a simulation figure, an hcr table, a
    gain-change table) that this design does not produce."""
    from pipeline.config import read_yaml
    from pipeline.workflow.init import init_project

    init_project(root)
    raw = read_yaml((root / "params.yaml").read_text(), "params.yaml")
    raw["design"].update({**LAB_DESIGN, "roles": roles, "sessions": {"manual": None, "haptic": 2}})
    tables = root / "reports/tables"
    tables.mkdir(parents=True)
    pd.DataFrame({"measure": ["cars", "cars"], "group": ["all", "all"], "gain": [0.2, 0.8], "chi2": [6.1, 2.0], "df": [2, 2],
                  "p": [0.047, 0.37], "kendall_w": [0.3, 0.1], "n": [10, 10], "n_excluded": [0, 0], "sig": ["*", "-"],
                  "note": ["", ""], "across": "reference", "across_reason": "first_factor"}).to_csv(tables / "subjective_friedman.csv", index=False)
    pd.DataFrame([dict(measure="conflict_time_pct", direction="left", phase="curve", effect=e, F=5.0, df1=1, df2=8, p=0.05,
                       pes=0.4, correction="none") for e in ("group", "reference", "gain", "reference:gain")]).to_csv(
        tables / "objective_anova.csv", index=False)
    if roles.get("gain") is None:  # a leftover of an earlier design with the gain role
        pd.DataFrame({"measure": ["m"], "change_pct": [1.0]}).to_csv(tables / "objective_gain_change.csv", index=False)
    pd.DataFrame({"reference_file": ["x"], "direction": ["left"], "min_tlc_s": [2.0]}).to_csv(tables / "hcr_optimality.csv", index=False)
    _figure(root / "reports/figures/simulation/simulation_grid.png", 4)
    (root / "data/processed/runs").mkdir(parents=True, exist_ok=True)
    pd.DataFrame({"run_id": ["a", "b"], "participant": ["1", "2"], "day": [2, 2], "synthetic": False}).to_csv(
        root / "data/processed/runs/index.csv", index=False)
    pd.DataFrame({"participant": ["1", "2"], "group": ["young", "old"], "age": [21, 64]}).to_csv(
        root / "data/raw/participants.csv", index=False)
    return raw


@pytest.mark.parametrize("roles", [{"reference": None, "gain": None}, {"reference": None, "gain": "gain"}],
                         ids=["no roles", "gain role only"])
def test_lab_report_names_its_design_and_no_thesis_material(tmp_path, roles):
    raw = _lab_project(tmp_path, roles)
    params = parse_params(raw)
    assert params.sim.enabled is False and params.report.template is None  # as hsc init wrote them
    text = build_report(tmp_path, params, tmp_path / "reports/index.html")
    for thesis in THESIS_TEXT:
        assert thesis not in text, thesis
    # the lab's factors, levels and groups
    assert "reference (inner, centre, outer) × gain (0.2, 0.8)" in text and "groups: young, old" in text
    # the Friedman factor actually used and why, in the methods paragraph
    assert "Friedman tests ran across reference at each level of gain: the first within factor of design.within" in text
    assert "Friedman tests across the levels of reference, per measure, group and " in text
    # no simulation section (sim.enabled: false), though a simulation figure is on disk
    assert 'id="simulation"' not in text and "Offline simulation" not in text
    # outputs of a role the design lacks: left out, and one line says why
    assert "No reference trajectories or reclassification by reference: design.roles.reference is null in params.yaml." not in text  # no manual session: no hcr stage
    assert "hcr_optimality" not in text
    if roles["gain"] is None:
        assert text.count("No gain-change table: design.roles.gain is null in params.yaml.") == 1
        assert "objective_gain_change" not in text
        assert "no factor is a feedforward gain" in text
    else:
        assert "No gain-change table" not in text and "gain is its feedforward gain" in text
        assert "Friedman tests across the levels of reference, per measure, group and feedforward gain" in text


def test_lab_report_without_reference_role_says_why_in_one_line(tmp_path):
    raw = _lab_project(tmp_path, {"reference": None, "gain": None})
    raw["design"]["sessions"] = {"manual": 1, "haptic": 2}  # a manual session: the hcr stage is in the graph
    text = build_report(tmp_path, parse_params(raw), tmp_path / "reports/index.html")
    assert text.count("No reference trajectories or reclassification by reference: design.roles.reference is null in params.yaml.") == 1
    assert "hcr_optimality" not in text and "Manual driving: classification and reference" not in text


def test_demo_report_keeps_its_thesis_sections(tmp_path):
    """The demo's params and template: the thesis's wording and sections (banner, hypotheses, simulation)."""
    from pipeline.config import load_params

    _make_project(tmp_path, synthetic=True)
    shutil.copy(ROOT / "report_template.html.j2", tmp_path / "report_template.html.j2")
    params = load_params(ROOT / "params.yaml")
    assert params.report.template == "report_template.html.j2" and params.sim.enabled
    pd.DataFrame({"conflict_definition": ["thesis"], "spearman_rho_vs_thesis": [1.0]}).to_csv(
        tmp_path / "reports/tables/conflict_definitions.csv", index=False)
    text = build_report(tmp_path, params, tmp_path / "reports/index.html")
    assert "Ghys" in text and "Appendix C" in text and "section III-I" in text
    assert "rank agreement with the thesis definition" in text  # the demo template's caption
    assert "Thesis (METHOD.md section 7)" in text  # the conflict definition as the thesis project words it
    assert 'id="simulation"' in text and "Offline simulation" in text
    assert "hcr is the reference trajectory the controller follows; ff is its feedforward gain." in text
    assert "Friedman tests ran across hcr at each level of ff: the reference factor (design.roles.reference)." in text
