"""reports/index.html: one self-contained page with every table and figure of the pipeline.

The report never presents stale numbers as current: every table and figure carries the time
it was computed and the inputs of the stage that made it (from the stage graph), and is
flagged STALE when any of those inputs is newer than it. Data provenance (real vs synthetic)
is stated at the top and on every figure and table that comes from synthetic logs.
"""

from __future__ import annotations

import base64
import html
import math
from datetime import datetime, timezone
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from pipeline.workflow.stages import Stage, stages_for

SYNTHETIC_STAGES = {"synth", "ingest", "segment", "classify", "hcr", "metrics", "objective"}

CAPTIONS = {
    "cars": "CARS rating per condition (points: participants; bars: group medians). REAL questionnaire data; the R3L5 group is incomplete (13 of 16 participants, some cells missing).",
    "satisfaction_usefulness": "Van der Laan usefulness vs satisfaction: median and IQR per condition, one panel per group. REAL questionnaire data; R3L5 group incomplete.",
    "simulation_grid": "Offline simulation (model, not participants): conflict time and torque for every driver tuning x HCR tuning, per feedforward gain.",
    "classification_heatmap": "Dominant day-1 class, right x left curves, with counts.",
    "consistency": "Consistency (share of a driver's curves in their dominant class) per curve direction.",
    "hcr_traces": "Personalised vs class-average reference trajectories (lateral offset vs station from curve start).",
}

HYPOTHESES = [
    ("H1", "A personalised reference trajectory gives less conflict than the other references."),
    ("H2", "The higher feedforward gain (K_LoHS = 0.92) gives less conflict than 0.5."),
    ("H3", "Drivers accept the personalised reference trajectory most (CARS)."),
    ("H4", "Drivers' acceptance differs between reference trajectories within a group (Friedman), i.e. trajectory type matters."),
    ("H5", "The two driver groups rate the controller differently (Kruskal-Wallis between groups)."),
]


def _stage_of(path: Path, root: Path) -> Stage | None:
    rel = path.relative_to(root).as_posix() if path.is_absolute() else path.as_posix()
    from pipeline.config import load_params

    params_file = root / "params.yaml"
    best = None
    for s in stages_for(load_params(params_file if params_file.exists() else None)):
        for o in s.outs:
            if rel == o or rel.startswith(o.rstrip("/") + "/"):
                if best is None or len(o) > len(best[1]):
                    best = (s, o)
    return best[0] if best else None


def _newest_mtime(path: Path) -> float:
    if path.is_file():
        return path.stat().st_mtime
    if path.is_dir():
        times = [p.stat().st_mtime for p in path.rglob("*") if p.is_file()]
        return max(times) if times else 0.0
    return 0.0


def provenance(path: Path, root: Path) -> dict:
    """When a file was computed, by which stage, from which inputs, and whether it is stale."""
    stage = _stage_of(path, root)
    computed = path.stat().st_mtime
    info = {
        "computed_at": datetime.fromtimestamp(computed, timezone.utc).isoformat(timespec="seconds"),
        "stage": stage.name if stage else "?",
        "inputs": list(stage.deps) if stage else [],
        "stale": [],
    }
    if stage:
        for dep in stage.deps:
            dep_path = root / dep
            if dep_path.exists() and _newest_mtime(dep_path) > computed + 1.0:
                info["stale"].append(dep)
    return info


def _fmt(v) -> str:
    if isinstance(v, float):
        if math.isnan(v):
            return ""
        if v != 0 and (abs(v) < 1e-3 or abs(v) >= 1e5):
            return f"{v:.3g}"
        return f"{v:.3f}".rstrip("0").rstrip(".") if abs(v) < 1000 else f"{v:.1f}"
    return html.escape(str(v))


def table_html(df: pd.DataFrame, max_rows: int) -> str:
    head = "".join(f"<th>{html.escape(str(c))}</th>" for c in df.columns)
    rows = []
    for rec in df.head(max_rows).itertuples(index=False):
        rows.append("<tr>" + "".join(f"<td>{_fmt(v)}</td>" for v in rec) + "</tr>")
    more = f"<p class='note'>{len(df) - max_rows} more rows in the CSV.</p>" if len(df) > max_rows else ""
    return f"<div class='scroll'><table><thead><tr>{head}</tr></thead><tbody>{''.join(rows)}</tbody></table></div>{more}"


def _prov_html(info: dict, synthetic: bool) -> str:
    tag = " <span class='synthetic'>SYNTHETIC DATA</span>" if synthetic else ""
    stale = (f" <span class='stale'>STALE: {', '.join(info['stale'])} changed after this was computed; re-run `hsc run`</span>"
             if info["stale"] else "")
    inputs = ", ".join(f"<code>{html.escape(i)}</code>" for i in info["inputs"]) or "none"
    return (f"<p class='prov'>stage <code>{info['stage']}</code>, computed {info['computed_at']} from {inputs}{tag}{stale}</p>")


def _read_optional(path: Path, **kwargs) -> pd.DataFrame | None:
    """The table at ``path``, or None when that stage has not run."""
    return pd.read_csv(path, **kwargs) if path.exists() else None


def data_provenance(run_index: pd.DataFrame | None) -> dict:
    """Whether the ingested simulator logs are synthetic (None: no logs ingested yet)."""
    if run_index is None:
        return {"synthetic_logs": None, "n_runs": 0}
    synthetic = None
    if "synthetic" in run_index:
        synthetic = bool(run_index["synthetic"].astype(str).str.lower().isin(["true", "1"]).any())
    return {"synthetic_logs": synthetic, "n_runs": len(run_index)}


def sample_summary(run_index: pd.DataFrame | None, manifest_dirs: list[Path]) -> pd.DataFrame | None:
    """n per session and group (and age, gender, licence years when participants.csv has them)."""
    frames = [pd.read_csv(d / "participants.csv", dtype={"participant": str}) for d in manifest_dirs if (d / "participants.csv").exists()]
    if not frames:
        return None
    parts = pd.concat(frames, ignore_index=True)
    if run_index is not None:
        day2 = set(run_index.loc[run_index["hcr"].notna(), "participant"])
        parts["session"] = np.where(parts["participant"].isin(day2), "day 1 + day 2", "day 1 only")
    else:
        parts["session"] = "?"
    rows = []
    for (session, group), d in parts.groupby(["session", "group"], dropna=False):
        row = {"session": session, "group": group, "n": len(d)}
        if "age" in d:
            row["age_mean"] = d["age"].mean()
            row["age_sd"] = d["age"].std()
        if "gender" in d:
            row["gender"] = ", ".join(f"{k}: {v}" for k, v in d["gender"].value_counts().sort_index().items())
        if "licence_years" in d:
            row["licence_years_mean"] = d["licence_years"].mean()
        rows.append(row)
    return pd.DataFrame(rows)


def _anova_effect(anova: pd.DataFrame, measure: str, effect: str) -> pd.DataFrame:
    sel = anova[(anova["measure"] == measure) & (anova["effect"] == effect)]
    return sel


def _p_applied(row) -> float:
    return row["p_gg"] if str(row.get("correction", "")) == "gg" else (row["p_hf"] if str(row.get("correction", "")) == "hf" else row["p"])


def _all_significant(anova: pd.DataFrame | None, effect: str, alpha: float = 0.05) -> bool:
    if anova is None:
        return False
    sel = _anova_effect(anova, "conflict_time_pct", effect)
    return len(sel) > 0 and all(_p_applied(r) <= alpha for r in sel.to_dict("records"))


def _verdict(direction_as_predicted: bool, significant: bool) -> str:
    if not direction_as_predicted:
        return "not supported"
    return "supported" if significant else "in the predicted direction, not significant"


def evaluate_hypotheses(root: Path) -> list[dict]:
    """Each hypothesis with the result that bears on it, computed from the tables at hand."""
    T = root / "reports/tables"
    out = []
    anova = _read_optional(T / "objective_anova.csv")
    cond = _read_optional(root / "data/processed/condition_metrics.csv")
    fried = _read_optional(T / "subjective_friedman.csv")
    krus = _read_optional(T / "subjective_kruskal.csv")
    desc = _read_optional(T / "subjective_descriptives.csv")

    def anova_text(effect: str) -> str:
        if anova is None:
            return "objective ANOVA not computed"
        sel = _anova_effect(anova, "conflict_time_pct", effect)
        parts = []
        for r in sel.to_dict("records"):
            p = _p_applied(r)
            parts.append(f"{r['direction']}/{r['phase']}: F({r['df1']:.3g}, {r['df2']:.3g}) = {r['F']:.2f}, p = {p:.3g}{' (GG)' if r.get('correction') == 'gg' else ''}")
        return "; ".join(parts) or "no rows"

    # H1
    text = anova_text("hcr")
    if cond is not None and "conflict_time_pct" in cond:
        means = cond.groupby("hcr")["conflict_time_pct"].mean().sort_values()
        text += f". Mean conflict time per HCR: " + ", ".join(f"{k} {v:.1f} %" for k, v in means.items())
        verdict = _verdict(means.index[0] == "Personalised", _all_significant(anova, "hcr"))
    else:
        verdict = "not evaluated"
    out.append({"id": "H1", "text": HYPOTHESES[0][1], "evidence": "Main effect of HCR on conflict time: " + text, "verdict": verdict, "data": "synthetic logs"})
    # H2
    text = anova_text("ff")
    if cond is not None and "conflict_time_pct" in cond:
        means = cond.groupby("ff")["conflict_time_pct"].mean()
        text += ". Mean conflict time: " + ", ".join(f"K_LoHS {k:g}: {v:.1f} %" for k, v in means.items())
        verdict = _verdict(means.idxmin() == max(means.index), _all_significant(anova, "ff"))
    else:
        verdict = "not evaluated"
    out.append({"id": "H2", "text": HYPOTHESES[1][1], "evidence": "Main effect of FF on conflict time: " + text, "verdict": verdict, "data": "synthetic logs"})
    # H3
    if desc is not None:
        cars = desc[(desc["measure"] == "cars") & (desc["group"] == "all")] if "all" in set(desc["group"]) else desc[desc["measure"] == "cars"]
        med = cars.groupby("hcr")["median"].mean().sort_values(ascending=False)
        friedman_all = fried[(fried["measure"] == "cars") & (fried["group"] == "all")] if fried is not None else None
        significant = friedman_all is not None and len(friedman_all) and bool((friedman_all["p"] <= 0.05).any())
        verdict = _verdict(len(med) > 0 and med.index[0] == "Personalised", significant)
        evidence = "Median CARS per HCR (mean over gains" + (", all participants" if "all" in set(desc["group"]) else ", over groups") + "): " + ", ".join(f"{k} {v:.1f}" for k, v in med.items())
    else:
        verdict, evidence = "not evaluated", "subjective analysis not computed"
    out.append({"id": "H3", "text": HYPOTHESES[2][1], "evidence": evidence, "verdict": verdict, "data": "real questionnaires"})
    # H4
    if fried is not None:
        sel = fried[fried["measure"] == "cars"]
        parts = [f"{r['group']}, K_LoHS {r['ff']:g}: chi2({r['df']:.0f}) = {r['chi2']:.2f}, p = {r['p']:.3g}, W = {r['kendall_w']:.2f}, n = {r['n']:.0f}" for r in sel.to_dict("records")]
        sig = (sel["p"] <= 0.05).any()
        verdict = "supported for some groups/gains" if sig else "not supported"
        evidence = "Friedman on CARS across the 4 HCRs: " + "; ".join(parts)
    else:
        verdict, evidence = "not evaluated", "subjective analysis not computed"
    out.append({"id": "H4", "text": HYPOTHESES[3][1], "evidence": evidence, "verdict": verdict, "data": "real questionnaires"})
    # H5
    if krus is not None:
        sel = krus[krus["measure"] == "cars"]
        n_sig = int((sel["p"] <= 0.05).sum())
        parts = [f"{r['hcr']}-{r['ff']:g}: H({r['df']:.0f}) = {r['H']:.2f}, p = {r['p']:.3g}" for r in sel.to_dict("records")]
        verdict = f"supported in {n_sig} of {len(sel)} conditions" if n_sig else "not supported"
        evidence = "Kruskal-Wallis on CARS between groups per condition: " + "; ".join(parts)
    else:
        verdict, evidence = "not evaluated", "subjective analysis not computed"
    out.append({"id": "H5", "text": HYPOTHESES[4][1], "evidence": evidence, "verdict": verdict, "data": "real questionnaires"})
    return out


CSS = """
body{font-family:-apple-system,Segoe UI,Helvetica,Arial,sans-serif;max-width:1150px;margin:2em auto;padding:0 1em;color:#222;line-height:1.45}
h1{font-size:1.6em} h2{border-bottom:2px solid #ddd;padding-bottom:.2em;margin-top:2em} h3{margin-top:1.5em}
table{border-collapse:collapse;font-size:.82em;margin:.5em 0} th,td{border:1px solid #ccc;padding:.2em .5em;text-align:right}
th{background:#f2f2f2;position:sticky;top:0} td:first-child,th:first-child{text-align:left}
.scroll{max-height:420px;overflow:auto;display:inline-block;max-width:100%}
.prov{font-size:.8em;color:#555;margin:.2em 0} .note{font-size:.85em;color:#555}
.synthetic{background:#b00000;color:#fff;padding:0 .4em;border-radius:3px;font-weight:bold;font-size:.85em}
.real{background:#1b7f3b;color:#fff;padding:0 .4em;border-radius:3px;font-weight:bold;font-size:.85em}
.stale{background:#ffcc00;color:#000;padding:0 .4em;border-radius:3px;font-weight:bold}
.banner{border:2px solid #b00000;padding:.6em 1em;border-radius:6px;background:#fff5f5}
figure{display:inline-block;margin:.6em;vertical-align:top;max-width:100%} figure img{max-width:100%;border:1px solid #eee}
figcaption{font-size:.82em;color:#333;max-width:800px}
pre{background:#f7f7f7;padding:.6em;overflow:auto;font-size:.8em;max-height:400px}
"""

METHODS = """
<p>Logs are validated and converted to a canonical format (channels and sign conventions of
METHOD.md section 2). Every curve is cut into a 5 s prepositioning phase and a 6 s curve phase.
Each curve is classified with the rule-based 7-class classifier of Barendswaard et al. (2019)
(centreline band +-0.1 m; entry side and band transitions); each driver's dominant class per
direction gives the label R&lt;r&gt;L&lt;l&gt;. Reference trajectories (HCR) are the class average,
the driver's own average (personalised) and the centreline. Per curve and phase the pipeline
computes mean absolute driver, controller, feedback and feedforward torque and the conflict
metrics (driver and controller torque of opposite sign, driver torque above a Weber fraction of
0.1 of the window's maximum controller torque), aggregated per participant x condition x
direction x phase (median). Objective measures are analysed with mixed ANOVAs (within: HCR x
feedforward gain; between: driver group; Type III, as R afex), with Mauchly's test and the
Greenhouse-Geisser correction applied where Mauchly p &lt; .05 ({gg}). Questionnaires (CARS; Van
der Laan usefulness and satisfaction) are analysed with Kruskal-Wallis between groups per
condition and Friedman across HCRs per gain. Significance: ** p &lt; .01, * p &lt;= .05.</p>
"""


def build_report(root: Path, cfg, params_dict: dict, manifest_dirs: list[Path], out: Path) -> str:
    """Assemble the HTML text of the report from what is in ``root``."""
    root = Path(root)
    tables_dir = root / "reports/tables"
    figures_dir = root / "reports/figures"
    run_index = _read_optional(root / "data/processed/runs/index.csv", dtype={"participant": str})
    prov = data_provenance(run_index)
    synthetic = prov["synthetic_logs"]
    now = datetime.now(timezone.utc).isoformat(timespec="seconds")
    parts = [f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>{html.escape(cfg.title)}</title><style>{CSS}</style></head><body>"]
    parts.append(f"<h1>{html.escape(cfg.title)}</h1><p class='note'>Generated {now} by hsc-pipeline.</p>")
    if synthetic:
        banner = ("<b>Simulator logs: <span class='synthetic'>SYNTHETIC DATA</span></b> generated by the pipeline's own "
                  "simulation (<code>hsc synth</code>), because no raw logs of the thesis are public. Every objective "
                  "result (classification, reference trajectories, torques, conflicts, their ANOVAs) describes the "
                  "model-generated drivers, not real participants.")
    elif synthetic is None:
        banner = "<b>Simulator logs:</b> none ingested yet."
    else:
        banner = "<b>Simulator logs: <span class='real'>REAL</span></b> (from the ingested manifest)."
    banner += (f" ({prov['n_runs']} runs)<br><b>Questionnaires: <span class='real'>REAL</span></b> answers of the thesis "
               "(Appendix C, Ghys 2020), transcribed; the R3L5 group is incomplete (13 of 16 participants, some cells "
               "unreadable and left missing, never imputed). See <code>data/raw/README.md</code>.")
    parts.append(f"<div class='banner'>{banner}</div>")
    parts.append("<h2>Methods</h2>" + METHODS)

    parts.append("<h2>Sample</h2>")
    sample = sample_summary(run_index, manifest_dirs)
    if sample is not None:
        parts.append(("<p><span class='synthetic'>SYNTHETIC</span> participants of the simulator logs.</p>" if synthetic else "") + table_html(sample, cfg.max_table_rows))
    else:
        parts.append("<p class='note'>No participants.csv found.</p>")
    q = root / "data/raw/questionnaires.csv"
    if q.exists():
        qd = pd.read_csv(q)
        n = qd.groupby("group")["participant"].nunique()
        parts.append("<p>Questionnaire respondents (real): " + ", ".join(f"{k}: {v}" for k, v in n.items()) + ".</p>")

    parts.append("<h2>Hypotheses</h2><p class='note'>The wording of the thesis's five hypotheses is not among this project's sources (docs/METHOD.md); the five below are reconstructed from the thesis's design and abstract, and should be checked against the thesis before citing. Each verdict is computed from the tables of this run: 'supported' needs the predicted direction and a significant test.</p>")
    hyp = evaluate_hypotheses(root)
    rows = "".join(
        f"<tr><td>{h['id']}</td><td>{html.escape(h['text'])}</td><td>{html.escape(h['evidence'])}</td><td><b>{html.escape(h['verdict'])}</b></td>"
        f"<td>{'<span class=synthetic>SYNTHETIC</span>' if ('synthetic' in h['data'] and synthetic) else html.escape(h['data'])}</td></tr>"
        for h in hyp)
    parts.append(f"<table><thead><tr><th>id</th><th>hypothesis</th><th>result</th><th>verdict</th><th>data</th></tr></thead><tbody>{rows}</tbody></table>")

    intended = root / "data/raw/synthetic/intended_classes.csv"
    classes = root / "data/processed/driver_classes.csv"
    if intended.exists() and classes.exists():
        ic = pd.read_csv(intended, dtype={"participant": str})
        dc = pd.read_csv(classes, dtype={"participant": str})
        m = ic.merge(dc, on=["participant", "direction"], how="left")
        agree = (m["intended_class"] == m["dominant_class"])
        summary = m.assign(agree=agree).groupby("direction")["agree"].agg(["mean", "size"]).reset_index()
        summary.columns = ["direction", "share_classified_as_intended", "n_drivers"]
        parts.append("<h2>Synthetic drivers: intended vs classified class</h2><p><span class='synthetic'>SYNTHETIC</span> "
                     "The classes below come out of the classifier run on the generated logs, compared with the class the "
                     "generator intended.</p>" + table_html(summary, cfg.max_table_rows))
        cross = pd.crosstab(m["intended_class"], m["dominant_class"].fillna(-1).astype(int), rownames=["intended"], colnames=["classified"]).reset_index()
        parts.append("<p>Intended (rows) x classified (columns) dominant class, driver x direction:</p>" + table_html(cross, cfg.max_table_rows))
        wide = m.pivot_table(index="participant", columns="direction", values=["intended_class", "dominant_class"], aggfunc="first")
        per_driver = pd.DataFrame({
            "participant": wide.index,
            "intended": [f"R{int(r)}L{int(l)}" for r, l in zip(wide[("intended_class", "right")], wide[("intended_class", "left")])],
            "classified": [f"R{int(r)}L{int(l)}" if pd.notna(r) and pd.notna(l) else "unclassified"
                           for r, l in zip(wide[("dominant_class", "right")], wide[("dominant_class", "left")])],
        })
        per_driver["agree"] = per_driver["intended"] == per_driver["classified"]
        per_driver = per_driver.iloc[np.argsort(pd.to_numeric(per_driver["participant"], errors="coerce").fillna(np.inf).to_numpy(), kind="stable")]
        parts.append(f"<p>Per driver ({int(per_driver['agree'].sum())} of {len(per_driver)} labels as intended):</p>"
                     + table_html(per_driver, cfg.max_table_rows))

    parts.append("<h2>Tables</h2>")
    for path in sorted(tables_dir.glob("*.csv")):
        info = provenance(path, root)
        syn = bool(synthetic) and info["stage"] in SYNTHETIC_STAGES
        parts.append(f"<h3 id='{path.stem}'>{html.escape(path.stem)}</h3>" + _prov_html(info, syn))
        try:
            parts.append(table_html(pd.read_csv(path), cfg.max_table_rows))
        except pd.errors.EmptyDataError:
            parts.append("<p class='note'>empty table</p>")

    parts.append("<h2>Figures</h2>")
    for path in sorted(figures_dir.rglob("*.png")):
        info = provenance(path, root)
        syn = bool(synthetic) and info["stage"] in SYNTHETIC_STAGES
        caption = CAPTIONS.get(path.stem, path.relative_to(figures_dir).with_suffix("").as_posix().replace("_", " "))
        if syn:
            caption = "SYNTHETIC DATA. " + caption
        if cfg.embed_figures:
            src = "data:image/png;base64," + base64.b64encode(path.read_bytes()).decode()
        else:
            src = path.relative_to(out.parent).as_posix()
        pdf = path.with_suffix(".pdf")
        pdf_link = f" <a href='{pdf.relative_to(out.parent).as_posix()}'>PDF</a>" if pdf.exists() else ""
        parts.append(f"<figure><img src='{src}' alt='{html.escape(path.stem)}'><figcaption>{html.escape(caption)}{pdf_link}"
                     f"{_prov_html(info, syn)}</figcaption></figure>")

    parts.append("<h2>Parameters</h2><pre>" + html.escape(yaml.safe_dump(params_dict, sort_keys=False)) + "</pre>")
    parts.append("</body></html>")
    return "\n".join(parts)
