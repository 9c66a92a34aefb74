"""reports/index.html: one self-contained page describing what was analysed and what came out.

The report is rendered with jinja2 from a template (``report.template``; null = the package's
generic ``pipeline/report/templates/report.html.j2``), from a context built here out of the files
on disk and the params actually used: nothing about a particular study is written in this
module. Sections follow a paper (provenance, methods, sample, manual driving, subjective,
objective, hypotheses, sensitivity, simulation, parameters); tables and figures are numbered and
captioned (pipeline.report.captions), tables compact with the full CSV linked, figures embedded
downscaled with the full resolution linked.

The report describes the experiment its params declare: its factors, levels and groups, the
roles of ``design.roles`` (an output that needs a role the design lacks is left out and one
line of the methods says why, :func:`left_out_by_roles`), the factor the Friedman tests ran
across and why (:func:`friedman_choice`), and no simulation section unless ``sim.enabled``.
The generic template cites no study; the demo's template adds the thesis's wording.

The report never presents stale numbers as current: every table and figure carries the time it
was computed and the inputs of the stage that made it (from the stage graph), and is flagged
STALE when any of those inputs is newer than it. Whether the logs are synthetic comes from the
ingested run index's ``synthetic`` column; a failing stage marks an existing report at once with
:func:`pipeline.report.banner.mark_report_failed` and leaves a marker (``.hsc/failed/<stage>.json``)
from which every report built before it succeeds again carries the banner (:func:`with_failure_banner`).
"""

from __future__ import annotations

import base64
import html
import io
import math
import re
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from pipeline.report import captions
from pipeline.report.banner import FAILED_BEGIN, FAILED_END, mark_report_failed  # noqa: F401  (their old home)
from pipeline.report.hypotheses import apa_anova, applied_anova, evaluate_hypotheses, fmt_p

TEMPLATES = Path(__file__).parent / "templates"
GENERIC_TEMPLATE = "report.html.j2"
RUN_INDEX = "data/processed/runs/index.csv"


# -- provenance -----------------------------------------------------------------------------------
def _stage_of(rel: str, stages) -> object | None:
    best = None
    for s in stages:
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


def provenance(path: Path, root: Path, stages=None, mtimes: dict | None = None) -> dict:
    """When a file was computed, by which stage, from which inputs, and whether it is stale.

    ``stages``: the graph (``pipeline.workflow.stages.stages_for(params)``; objects with
    ``name, deps, outs``); default the graph of the default params. ``mtimes``: a dict kept
    over the calls of one report (input -> newest modification time), so that an input
    folder read by many outputs (the runs: hundreds of files) is walked once.
    """
    if stages is None:
        from pipeline.config import parse_params
        from pipeline.workflow.stages import stages_for

        stages = stages_for(parse_params({}))
    root = Path(root)
    path = Path(path)
    rel = path.relative_to(root).as_posix() if path.is_absolute() or str(path).startswith(str(root)) else path.as_posix()
    stage = _stage_of(rel, stages)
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
            if mtimes is None:
                newest = _newest_mtime(dep_path)
            elif dep_path not in mtimes:
                newest = mtimes[dep_path] = _newest_mtime(dep_path)
            else:
                newest = mtimes[dep_path]
            if dep_path.exists() and newest > computed + 1.0:
                info["stale"].append(dep)
    return info


def _read_optional(path: Path, **kwargs) -> pd.DataFrame | None:
    """The table at ``path``, or None when the stage that writes it has not run."""
    if not path.exists():
        return None
    try:
        return pd.read_csv(path, **kwargs)
    except pd.errors.EmptyDataError:
        return pd.DataFrame()


def _truthy(col: pd.Series) -> pd.Series:
    return col.astype(str).str.strip().str.lower().isin(["true", "1", "yes"])


def data_provenance(run_index: pd.DataFrame | None) -> dict:
    """Whether the ingested simulator logs are synthetic: True, False, "mixed" or None (none ingested)."""
    if run_index is None or run_index.empty:
        return {"synthetic_logs": None, "n_runs": 0, "n_synthetic": 0, "n_participants": 0}
    n_syn = int(_truthy(run_index["synthetic"]).sum()) if "synthetic" in run_index else 0
    n = len(run_index)
    state = True if n_syn == n else (False if n_syn == 0 else "mixed")
    return {"synthetic_logs": state, "n_runs": n, "n_synthetic": n_syn,
            "n_participants": int(run_index["participant"].nunique()) if "participant" in run_index else 0}


def participants_table(root: Path, params) -> pd.DataFrame | None:
    """participants.csv beside the manifest plus those of data/raw/added/* (hsc add-participant),
    read by the subjective stage's reader (:func:`pipeline.subjective.sources.read_all_participants`)."""
    from pipeline.subjective.sources import read_all_participants
    from pipeline.workflow.paths import ADDED

    root = Path(root)
    main = root / Path(params.experiment.manifest).with_name("participants.csv")
    table = read_all_participants(main if main.is_file() else None, root / ADDED)
    return table.drop(columns="source", errors="ignore").replace("", pd.NA).reset_index() if len(table) else None


# -- sample -----------------------------------------------------------------------------------------
def _median_iqr(values: pd.Series) -> str:
    v = pd.to_numeric(values, errors="coerce").dropna()
    if v.empty:
        return ""
    q1, med, q3 = np.quantile(v, [0.25, 0.5, 0.75])
    return f"{med:g} [{q1:g}, {q3:g}]"


def _mean_sd(values: pd.Series) -> str:
    v = pd.to_numeric(values, errors="coerce").dropna()
    if v.empty:
        return ""
    return f"{v.mean():.1f} ({v.std(ddof=1):.1f})" if len(v) > 1 else f"{v.mean():.1f}"


def sample_summary(participants: pd.DataFrame | None, run_index: pd.DataFrame | None, design) -> pd.DataFrame | None:
    """Per session and group: n, age and licence years as median [Q1, Q3] and mean (SD), gender counts.

    Sessions are the design's (``design.sessions``: the manifest's ``day`` values); a participant
    is in a session when the run index has a run of theirs on that day. Quartiles: numpy's
    linear interpolation (R type 7). Without a run index the table has one session, ``all``.
    """
    if participants is None or participants.empty:
        return None
    sessions = []
    if run_index is not None and "day" in run_index:
        days = {"manual": design.sessions.manual, "haptic": design.sessions.haptic}
        for name, day in days.items():
            if day is None:
                continue
            ids = set(run_index.loc[pd.to_numeric(run_index["day"], errors="coerce") == day, "participant"].astype(str))
            sessions.append((f"{name} (day {day})", participants[participants["participant"].isin(ids)]))
    else:
        sessions.append(("all", participants))
    rows = []
    for session, part in sessions:
        groups = part["group"].fillna("") if "group" in part else pd.Series([""] * len(part), index=part.index)
        for group, d in part.groupby(groups, sort=False):
            row = {"session": session, "group": group, "n": len(d)}
            for col, label in (("age", "age"), ("licence_years", "licence years")):
                if col in d:
                    row[f"{label}: median [IQR]"] = _median_iqr(d[col])
                    row[f"{label}: mean (SD)"] = _mean_sd(d[col])
            if "gender" in d:
                row["gender"] = ", ".join(f"{k} {v}" for k, v in d["gender"].value_counts().sort_index().items())
            rows.append(row)
    return pd.DataFrame(rows)


def questionnaire_summary(root: Path, params, participants: pd.DataFrame | None) -> dict | None:
    """Respondents per group in the questionnaire file, against the group's size in participants.csv."""
    path = params.experiment.questionnaires
    if path is None:
        return None
    from pipeline.subjective.sources import questionnaire_files
    from pipeline.workflow.paths import ADDED

    main = Path(root) / path
    frames = [_read_optional(f, dtype={"participant": str, "group": str})
              for f in questionnaire_files(main if main.is_file() else None, Path(root) / ADDED)]
    frames = [f for f in frames if f is not None]
    if not main.is_file() and not frames:
        return {"path": path, "exists": False, "groups": [], "n_rows": 0, "n_empty": 0}
    q = pd.concat(frames, ignore_index=True)
    expected = participants["group"].value_counts() if participants is not None and "group" in participants else pd.Series(dtype=int)
    groups = []
    names = list(dict.fromkeys([*params.design.groups, *q["group"].dropna().unique()])) if "group" in q else []
    for g in names:
        n = int(q.loc[q["group"] == g, "participant"].nunique())
        e = int(expected.get(g, 0)) or None
        groups.append({"group": g, "respondents": n, "participants": e, "complete": e is None or n >= e})
    items = [c for c in q.columns if c not in {"participant", "group", "manual_class", *params.design.within}]
    return {"path": path, "exists": True, "groups": groups, "n_rows": len(q),
            "n_empty": int(q[items].isna().sum().sum()) if items else 0}


# -- methods ---------------------------------------------------------------------------------------
_SECTION_REF = re.compile(r"\s*\(?\bMETHOD\.md(?:\s+section\s+[\w.-]+)?\)?", re.IGNORECASE)


def _without_section_refs(text: str) -> str:
    """``text`` without references to sections of METHOD.md (``Thesis (METHOD.md section 7): ...`` -> ``Thesis: ...``)."""
    return _SECTION_REF.sub("", text).strip()


def friedman_choice(root: Path, params) -> dict | None:
    """The factor the Friedman tests ran across and why, for the methods paragraph.

    From the ``across`` and ``across_reason`` columns of reports/tables/subjective_friedman.csv
    (what actually ran); where the table is absent or older than those columns, from params
    (:func:`pipeline.subjective.config.friedman_across`: the option, else the reference role,
    else the first within factor).

    Parameters
    ----------
    root : Path
        The project folder.
    params : Params
        The params the report is built with.

    Returns
    -------
    dict or None
        ``{"factor", "reason", "reason_text", "others", "sentence"}``; None without questionnaires.
    """
    from pipeline.subjective.config import ACROSS_REASONS, friedman_across

    if params.experiment.questionnaires is None:
        return None
    factors = list(params.design.factors)
    factor = reason = None
    table = _read_optional(Path(root) / "reports/tables/subjective_friedman.csv")
    if table is not None and "across" in table and table["across"].notna().any():
        factor = str(table["across"].dropna().iloc[0])
        if "across_reason" in table and table["across_reason"].notna().any():
            reason = str(table["across_reason"].dropna().iloc[0])
    if factor is None or factor not in factors:
        choice = friedman_across(params.subjective, params.design)
        factor, reason = choice.factor, choice.reason
    reason_text = ACROSS_REASONS.get(reason, reason or "")
    others = [f for f in factors if f != factor]
    at = f" at each level of {' × '.join(others)}" if others else ""
    sentence = f"Friedman tests ran across {factor}{at}" + (f": {reason_text}." if reason_text else ".")
    return {"factor": factor, "reason": reason, "reason_text": reason_text, "others": others, "sentence": sentence}


#: Outputs that need a role of ``design.roles``: role -> (what is left out without it, table
#: stems, figure keys' prefixes under reports/figures, the stage whose graph must hold it).
ROLE_OUTPUTS = {
    "gain": ("No gain-change table", ("objective_gain_change", "objective_ff_change"), (), "objective"),
    # the reclassification figures stay: without the role they are per level of the first factor
    "reference": ("No reference trajectories or reclassification by reference", ("hcr_", "reclassification_shares"),
                  ("hcr/",), "hcr"),
}


def left_out_by_roles(params, stages=None) -> list[str]:
    """One line per output the design leaves out for want of a role, saying why.

    Parameters
    ----------
    params : Params
        The params the report is built with.
    stages : list of Stage, optional
        The stage graph (a role's outputs are only missed where their stage is in it: without a
        manual session there are no reference trajectories to miss).

    Returns
    -------
    list of str
        E.g. ``["No gain-change table: design.roles.gain is null in params.yaml."]``.
    """
    names = None if stages is None else {s.name for s in stages}
    lines = []
    for role, (what, _, _, stage) in ROLE_OUTPUTS.items():
        if getattr(params.design.roles, role) is None and (names is None or stage in names):
            lines.append(f"{what}: design.roles.{role} is null in params.yaml.")
    return lines


#: Notes a stage writes when it leaves something out (one line each; see the stages' docs).
STAGE_NOTES = ("data/processed/classify_notes.txt", "data/processed/hcr/notes.txt")


def stage_notes(root: Path, known: list[str]) -> list[str]:
    """The lines of the stages' notes files (:data:`STAGE_NOTES`) not already said by ``known``
    (a role's missing output is said once, by :func:`left_out_by_roles`)."""
    roles_said = {role for role in ("reference", "gain") if any(f"design.roles.{role}" in line for line in known)}
    lines = []
    for rel in STAGE_NOTES:
        path = Path(root) / rel
        if path.is_file():
            for line in path.read_text(encoding="utf-8").splitlines():
                line = line.strip()
                if line and not any(f"design.roles.{role}" in line for role in roles_said) and line not in lines:
                    lines.append(line)
    return lines


def _needs_missing_role(kind: str, key: str, params) -> bool:
    """Whether the table stem or figure key ``key`` is an output of a role the design does not declare
    (a leftover of an earlier design: the report does not show it as a result of this one)."""
    for role, (_, stems, figure_prefixes, _) in ROLE_OUTPUTS.items():
        if getattr(params.design.roles, role) is not None:
            continue
        if kind == "table" and any(key.startswith(p) for p in stems):
            return True
        if kind == "figure" and any(key.startswith(p) for p in figure_prefixes):
            return True
    return False


def methods_context(params) -> dict:
    """The parameter values the Methods paragraph states (those actually used by this run)."""
    from pipeline.metrics.conflict import DEFINITIONS

    m = params.metrics
    definition = DEFINITIONS.get(m.conflict_definition)
    doc = (definition.__doc__ or "").strip().splitlines()[0] if definition else ""
    extra = {k: getattr(m, k) for k in ("conflict_max_window", "conflict_torque") if hasattr(m, k)}
    return {
        "prepositioning_s": params.segment.prepositioning_s,
        "curve_s": params.segment.curve_s,
        "segment_source": params.segment.source,
        "band_m": params.classify.band_m,
        "hysteresis_m": params.classify.hysteresis_m,
        "weber_fraction": m.weber_fraction,
        "conflict_definition": m.conflict_definition,
        # the generic report cites no section of the thesis's METHOD.md; the demo's template shows the docstring as written
        "conflict_definition_text": _without_section_refs(doc),
        "conflict_definition_doc": doc,
        "conflict_options": extra,
        "aggregate": m.aggregate,
        "correction": params.stats.correction,
        "alpha": params.stats.alpha,
        "measures": list(params.objective.measures),
        "sample_rate_hz": params.ingest.sample_rate_hz,
    }


# -- tables ----------------------------------------------------------------------------------------
def fmt_value(v, column: str = "") -> str:
    """A cell for reading: p-values in APA style, other floats to 3 significant digits."""
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "no"
    if isinstance(v, (float, np.floating)):
        if math.isnan(v):
            return ""
        if re.fullmatch(r"p(_.*)?|.*_p", column):
            return fmt_p(float(v)).removeprefix("p = ").removeprefix("p ")
        if float(v).is_integer() and abs(v) < 1e6:
            return f"{v:.0f}"
        return f"{v:.3g}" if abs(v) < 1e4 else f"{v:,.0f}"
    return html.escape(str(v))


def table_html(df: pd.DataFrame, max_rows: int, bold: pd.Series | None = None) -> str:
    """An HTML table of ``df`` (the first ``max_rows`` rows; the CSV keeps all)."""
    df = df.drop(columns=[c for c in ("synthetic",) if c in df])
    head = "".join(f"<th>{html.escape(str(c))}</th>" for c in df.columns)
    rows = []
    for i, rec in enumerate(df.head(max_rows).itertuples(index=False)):
        cells = "".join(f"<td>{fmt_value(v, c)}</td>" for v, c in zip(rec, df.columns))
        rows.append(f"<tr{' class=sig' if bold is not None and bool(bold.iloc[i]) else ''}>{cells}</tr>")
    more = f"<p class='note'>{len(df) - max_rows} more rows in the CSV.</p>" if len(df) > max_rows else ""
    return f"<div class='scroll'><table><thead><tr>{head}</tr></thead><tbody>{''.join(rows)}</tbody></table></div>{more}"


def anova_apa_html(anova: pd.DataFrame, alpha: float) -> str:
    """The ANOVA table compactly: one block per direction x phase, effects x measures, APA text.

    A cell is the table's ``apa`` text when present, else formatted from F, the quoted df
    (corrected where ``correction`` applies), p and partial eta squared; bold where p < alpha.
    """
    keys = [k for k in ("direction", "phase") if k in anova]
    blocks = anova.groupby(keys, sort=False) if keys else [((), anova)]
    parts = []
    for key, block in blocks:
        key = key if isinstance(key, tuple) else (key,)
        measures = list(pd.unique(block["measure"]))
        head = "<th>effect</th>" + "".join(f"<th>{html.escape(captions.MEASURE_NAMES.get(m, m))}</th>" for m in measures)
        rows = []
        for effect in pd.unique(block["effect"]):
            cells = []
            for m in measures:
                r = block[(block["effect"] == effect) & (block["measure"] == m)]
                if r.empty:
                    cells.append("<td></td>")
                    continue
                rec = r.iloc[0].to_dict()
                _, _, p = applied_anova(rec)
                strong = p is not None and math.isfinite(p) and p < alpha
                text = html.escape(apa_anova(rec))
                cells.append(f"<td class='apa'>{'<b>' + text + '</b>' if strong else text}</td>")
            rows.append(f"<tr><td>{html.escape(str(effect).replace(':', ' × '))}</td>{''.join(cells)}</tr>")
        title = ", ".join(f"{v}" for v in key)
        parts.append(f"<p class='block'>{html.escape(title)}</p><div class='scroll'><table><thead><tr>{head}</tr></thead>"
                     f"<tbody>{''.join(rows)}</tbody></table></div>")
    return "".join(parts)


#: Tables shown only as a link (their content is another table's in another layout).
LINK_ONLY = {"objective_anova_thesis"}
#: Tables shown only as a link where the named table is there too (a copy under a former name).
LINK_ONLY_BESIDE = {"objective_ff_change": ("objective_gain_change",)}


# -- figures ---------------------------------------------------------------------------------------
def screen_image(path: Path, max_width: int) -> tuple[str, int, int]:
    """A data URI of the figure downscaled to ``max_width`` px (Lanczos), as the smaller of a
    64-colour PNG and a quality-75 JPEG; returns (uri, width, height).

    Kept in the report's cache folder (``data/cache/report/screen/``) by the figure's content
    digest and the width: a figure that did not change is not decoded and re-encoded again
    (about 0.2 s a figure), which is most of a re-built report's time."""
    return screen_images([(path, max_width)])[0]


def screen_images(requests: list[tuple[Path, int]], workers: int = 0) -> list[tuple[str, int, int]]:
    """:func:`screen_image` of every (figure, max_width) of ``requests``, in their order.

    The figures not kept yet (new or changed: after an added participant, most of them) are
    downscaled in parallel (:func:`pipeline.parallel.map_runs`; ``workers=1``: in this process,
    as for a single one); each is ~0.12 s of decoding and encoding, which on two cores took
    1.6 s of the report's 2.5 s for 13 changed figures, serially.
    """
    import json

    from pipeline.cache import file_digest, stage_cache
    from pipeline.io import write_text
    from pipeline.parallel import map_runs

    folder = stage_cache("report") / "screen"
    kept = [folder / f"{file_digest(path)}_{max_width}.json" for path, max_width in requests]
    out: list = [None] * len(requests)
    for i, file in enumerate(kept):
        try:
            uri, width, height = json.loads(file.read_text())
            out[i] = (str(uri), int(width), int(height))
        except (OSError, ValueError, TypeError):
            pass  # not kept yet, or a damaged file: made anew
    todo = [i for i, made in enumerate(out) if made is None]
    made = map_runs(_screen_job, [requests[i] for i in todo], workers=1 if len(todo) < 2 else workers,
                    desc="figures", progress=False)
    for i, result in zip(todo, made):
        out[i] = tuple(result)
        kept[i].parent.mkdir(parents=True, exist_ok=True)
        write_text(json.dumps(list(result)), kept[i])
    return out


def _screen_job(request: tuple[Path, int]) -> tuple[str, int, int]:
    return _screen_image(*request)


def _screen_image(path: Path, max_width: int) -> tuple[str, int, int]:
    from PIL import Image

    with Image.open(path) as im:
        im.load()
        rgb = im.convert("RGB")
    w, h = rgb.size
    if w > max_width:
        rgb = rgb.resize((max_width, max(1, round(h * max_width / w))), Image.LANCZOS)
    png, jpg = io.BytesIO(), io.BytesIO()
    rgb.quantize(colors=64).save(png, "PNG", optimize=True)
    rgb.save(jpg, "JPEG", quality=75, optimize=True)
    data, mime = min((png.getvalue(), "image/png"), (jpg.getvalue(), "image/jpeg"), key=lambda x: len(x[0]))
    return f"data:{mime};base64," + base64.b64encode(data).decode(), rgb.size[0], rgb.size[1]


@dataclass
class Item:
    """A numbered table or figure of the report."""

    kind: str  # table | figure
    key: str  # stem (tables) or path under reports/figures without suffix (figures)
    section: str
    caption: str  # with "SYNTHETIC DATA. " in front where the item shows synthetic data
    prov: dict
    synthetic: bool
    number: int = 0
    text: str = ""  # the caption without that prefix (what a template's caption_overrides replace)
    html: str = ""  # tables: the compact table
    csv: str = ""  # tables: relative link to the CSV
    src: str = ""  # figures: embedded or relative image
    full: str = ""  # figures: relative link to the full resolution
    pdf: str = ""
    gallery: bool = False
    anchor: str = ""


@dataclass
class Section:
    id: str
    title: str
    number: int
    items: list[Item] = field(default_factory=list)


def _rel(path: Path, out: Path) -> str:
    import os

    return Path(os.path.relpath(path, out.parent)).as_posix()


def _is_synthetic_table(df: pd.DataFrame | None, info: dict, synthetic_stages: set[str], logs_synthetic) -> bool:
    if df is not None and "synthetic" in df and len(df):
        return bool(_truthy(df["synthetic"]).any())
    return bool(logs_synthetic) and info["stage"] in synthetic_stages


def collect_items(root: Path, params, out: Path, stages, logs_synthetic, friedman_across: str | None = None) -> list[Item]:
    """Every table of reports/tables and figure of reports/figures, captioned and assigned a section.

    Captions name the design's factors (``friedman_across``: the factor of the Friedman tests).
    Left out: the simulation's outputs unless ``sim.enabled`` (a lab's report has no simulation
    section it did not ask for), and the outputs of a role that ``design.roles`` does not declare
    (files of an earlier design; :func:`left_out_by_roles` says why they are absent).
    """
    cfg = params.report
    design = params.design

    def shown(kind: str, key: str) -> bool:
        if captions.section_of(key) == "simulation" and not params.sim.enabled:
            return False
        return not _needs_missing_role(kind, key, params)

    tables_dir, figures_dir = root / "reports/tables", root / "reports/figures"
    # stages whose outputs derive from the logs (not from questionnaires or the model alone)
    log_free = {"subjective", "simulate", "report"}
    synthetic_stages = {s.name for s in stages} - log_free
    items = []
    mtimes: dict = {}  # the inputs' newest modification times, once per report
    stems = {p.stem for p in tables_dir.glob("*.csv")}
    for path in sorted(tables_dir.glob("*.csv")):
        stem = path.stem
        if not shown("table", stem):
            continue
        info = provenance(path, root, stages, mtimes)
        df = _read_optional(path)
        syn = _is_synthetic_table(df, info, synthetic_stages, logs_synthetic)
        item = Item("table", stem, captions.section_of(stem), captions.table_caption(stem, design, friedman_across), info, syn,
                    csv=_rel(path, out), anchor=f"table-{stem}")
        if df is None or df.empty:
            item.html = "<p class='note'>empty table</p>"
        elif stem in LINK_ONLY or any(new in stems for new in LINK_ONLY_BESIDE.get(stem, ())):
            item.html = ""
        elif stem == "objective_anova":
            item.html = anova_apa_html(df, params.stats.alpha)
        elif stem == "sensitivity":
            from pipeline.sensitivity.readings import largest_changes

            # the full table has every quantity of every reading; the report shows what moved most
            item.html = ("<p class='note'>Per reading, the three quantities that changed most: an ANOVA effect whose "
                         "significance flips first, then a change from 0, then the largest relative change.</p>" + table_html(largest_changes(df, 3, params.stats.alpha), cfg.max_table_rows))
        else:
            item.html = table_html(df, cfg.max_table_rows)
        items.append(item)
    pngs = [p for p in sorted(figures_dir.rglob("*.png"))
            if shown("figure", p.relative_to(figures_dir).with_suffix("").as_posix())]
    per_folder = pd.Series([p.parent for p in pngs]).value_counts() if pngs else pd.Series(dtype=int)
    galleries = [bool(per_folder.get(p.parent, 0) > 6) for p in pngs]
    if cfg.embed_figures:  # all at once: the changed ones are downscaled in parallel
        screens = screen_images([(p, cfg.figure_max_width_px // 2 if g else cfg.figure_max_width_px)
                                 for p, g in zip(pngs, galleries)])
    for n, path in enumerate(pngs):
        key = path.relative_to(figures_dir).with_suffix("").as_posix()
        info = provenance(path, root, stages, mtimes)
        syn = bool(logs_synthetic) and info["stage"] in synthetic_stages
        gallery = galleries[n]
        item = Item("figure", key, captions.section_of(key), captions.figure_caption(path.stem, design), info, syn,
                    full=_rel(path, out), gallery=gallery, anchor="figure-" + key.replace("/", "-"))
        if cfg.embed_figures:
            item.src = screens[n][0]
        else:
            item.src = item.full
        if path.with_suffix(".pdf").exists():
            item.pdf = _rel(path.with_suffix(".pdf"), out)
        items.append(item)
    for it in items:
        it.text = it.caption
        if it.synthetic:
            it.caption = "SYNTHETIC DATA. " + it.caption
    return items


def _section_titles(params) -> list[tuple[str, str]]:
    """:data:`captions.SECTIONS` with the titles this design gives them (no reference trajectories without the role)."""
    titles = dict(captions.SECTIONS)
    if params is not None and params.design.reference_factor is None:
        titles["manual"] = "Manual driving: classification"
    return list(titles.items())


def _arrange(items: list[Item], params=None) -> list[Section]:
    sections = [Section(sid, title, i + 1) for i, (sid, title) in enumerate(_section_titles(params))]
    by_id = {s.id: s for s in sections}
    for it in items:
        by_id[it.section].items.append(it)
    n_table = n_figure = 0
    for s in sections:
        tables = sorted((i for i in s.items if i.kind == "table"), key=lambda i: captions.order_key(i.key, captions.TABLE_CAPTIONS))
        figures = sorted((i for i in s.items if i.kind == "figure"),
                         key=lambda i: captions.order_key(i.key.rsplit("/", 1)[-1], captions.FIGURE_CAPTIONS) + (i.key,))
        for t in tables:
            n_table += 1
            t.number = n_table
        for f in figures:
            n_figure += 1
            f.number = n_figure
        s.items = tables + figures
    return sections


# -- the report ----------------------------------------------------------------------------------
def synthetic_check(root: Path) -> pd.DataFrame | None:
    """Per direction: share of synthetic drivers classified as the class the generator intended."""
    ic = _read_optional(root / "data/raw/synthetic/intended_classes.csv", dtype={"participant": str})
    dc = _read_optional(root / "data/processed/driver_classes.csv", dtype={"participant": str})
    if ic is None or dc is None or ic.empty or dc.empty:
        return None
    m = ic.merge(dc, on=["participant", "direction"], how="left")
    agree = m["intended_class"] == m["dominant_class"]
    summary = m.assign(agree=agree).groupby("direction")["agree"].agg(["mean", "size"]).reset_index()
    summary.columns = ["direction", "share classified as intended", "drivers"]
    return summary


def _environment(root: Path, template: str | None):
    import jinja2

    loaders = []
    if template is not None:
        loaders.append(jinja2.FileSystemLoader(str((root / template).parent)))
    loaders += [jinja2.PrefixLoader({"hsc": jinja2.FileSystemLoader(str(TEMPLATES))}), jinja2.FileSystemLoader(str(TEMPLATES))]
    return jinja2.Environment(loader=jinja2.ChoiceLoader(loaders), autoescape=jinja2.select_autoescape(["html", "j2"]),
                              undefined=jinja2.StrictUndefined, trim_blocks=True, lstrip_blocks=True)


def params_shown(params, stages) -> dict:
    """The params.yaml sections the report shows: those the experiment's stages read.

    A section no stage of this experiment reads (``synth`` of a lab's own logs, ``sim`` with
    the simulation disabled) is named, not dumped: its defaults describe the demo, not the
    study. Keys are dumped in the models' order (``design.within`` as written), never sorted.

    Parameters
    ----------
    params : Params
        The params the report is built with.
    stages : list of Stage
        The experiment's stage graph (``pipeline.workflow.stages.stages_for``).

    Returns
    -------
    dict
        ``params_yaml`` (the YAML of the sections read) and ``params_unused`` (names of the others).
    """
    read = {"experiment", "design", "report"}
    for stage in stages:
        if stage.name != "report":  # the report lists every section as its input: it shows the parameters
            read.update(stage.params)
    everything = params.as_dict()
    shown = {name: value for name, value in everything.items() if name in read}
    return {"params_yaml": yaml.safe_dump(shown, sort_keys=False, allow_unicode=True),
            "params_unused": [name for name in everything if name not in read]}


def build_context(root: Path, params, out: Path, verdicts: list | None = None) -> dict:
    """Everything the template renders, from the files under ``root`` and ``params``
    (``verdicts``: :func:`~pipeline.report.hypotheses.evaluate_hypotheses` of them, when the
    caller has it already)."""
    from pipeline.workflow.stages import stages_for

    root = Path(root)
    stages = stages_for(params)
    run_index = _read_optional(root / RUN_INDEX, dtype={"participant": str})
    prov = data_provenance(run_index)
    participants = participants_table(root, params)
    sample = sample_summary(participants, run_index, params.design)
    friedman = friedman_choice(root, params)
    items = collect_items(root, params, out, stages, prov["synthetic_logs"], friedman["factor"] if friedman else None)
    sections = _arrange(items, params)
    check = synthetic_check(root) if prov["synthetic_logs"] else None
    cfg = params.report
    return {
        "title": cfg.title,
        "generated": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "experiment": params.experiment,
        "design": {"groups": list(params.design.groups),
                   "within": {k: [f"{v:g}" if isinstance(v, float) else str(v) for v in levels]
                              for k, levels in params.design.within.items()},
                   "sessions": params.design.sessions, "training": params.design.training,
                   "roles": {"reference": params.design.reference_factor, "gain": params.design.gain_factor}},
        "friedman": friedman,
        "left_out": (left_out := left_out_by_roles(params, stages)) + stage_notes(root, left_out),
        # a project's template may replace captions by stem or figure key (the demo's keeps the thesis's wording)
        "caption_overrides": {},
        "logs": prov,
        "questionnaires": questionnaire_summary(root, params, participants),
        "methods": methods_context(params),
        "sample_html": table_html(sample, cfg.max_table_rows) if sample is not None else "",
        "n_participants_file": 0 if participants is None else len(participants),
        "synthetic_check_html": table_html(check, cfg.max_table_rows) if check is not None else "",
        "sections": sections,
        "section": {s.id: s for s in sections},
        "hypotheses": verdicts if verdicts is not None else evaluate_hypotheses(cfg.hypotheses, root, params.design),
        **params_shown(params, stages),
    }


def build_report(root: Path, params, out: Path, verdicts: list | None = None) -> str:
    """The HTML text of the report of the project at ``root`` analysed with ``params``.

    ``out`` is where the HTML will be written (links to CSVs and full-resolution figures are
    relative to it). The template is ``params.report.template`` (relative to ``root``) or the
    package's generic one; a project template may ``{% extends "hsc/report.html.j2" %}`` and
    override its blocks. ``verdicts``: as for :func:`build_context`.
    """
    from pipeline.errors import PipelineError

    root = Path(root)
    template = params.report.template
    if template is not None and not (root / template).is_file():
        raise PipelineError(f"report template {template} not found", file=str(root / template),
                            hint="set report.template to a file in the project (copy pipeline/report/templates/report.html.j2), or null for the generic one")
    env = _environment(root, template)
    name = Path(template).name if template is not None else GENERIC_TEMPLATE
    text = env.get_template(name).render(**build_context(root, params, Path(out), verdicts))
    return with_failure_banner(text, root)


def with_failure_banner(text: str, root: Path) -> str:
    """``text`` with the banner of a failed stage when one left its marker (``.hsc/failed/<stage>.json``,
    written by ``hsc <stage>`` under ``hsc run`` and ``dvc repro`` alike, removed when it succeeds)."""
    from pipeline.report.banner import banner_into
    from pipeline.workflow.failed import failed_stages

    for marker in failed_stages(Path(root)):
        text = banner_into(text, marker["stage"], marker["when"], marker["hint"])
    return text
