"""Figures of the objective measures (thesis Figures 24-27 and the per-driver figures).

Each function takes tables/arrays, the design (``params.design``: group and level order) and
the ``figures`` section (width, journal mode) and returns a matplotlib figure drawn at print
width; :func:`pipeline.objective.tables.run_figures` saves them. Figures made from synthetic
data carry the synthetic stamp and say so in their title (in journal mode: in the file name).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd

from pipeline.errors import PipelineError
from pipeline.figures import style
from pipeline.objective.anova import DIRECTIONS, MEASURE_TITLE, PHASES

_MAX_LINE_POINTS = 3000


def _conflict_cmap():
    """Transparent where there is no conflict, the conflict colour at low alpha where there is."""
    from matplotlib.colors import ListedColormap, to_rgb

    return ListedColormap([(0, 0, 0, 0), (*to_rgb(style.CONFLICT_COLOR), style.CONFLICT_ALPHA)])


def _centre_and_interval(values: pd.Series, interval: str) -> tuple[float, float, float]:
    v = values.dropna().to_numpy(float)
    if v.size == 0:
        return np.nan, 0.0, 0.0
    if interval == "sem":
        m = float(v.mean())
        e = float(v.std(ddof=1) / np.sqrt(v.size)) if v.size > 1 else 0.0
        return m, e, e
    q1, med, q3 = np.percentile(v, [25, 50, 75])
    return float(med), float(med - q1), float(q3 - med)


def _design(design: Any):
    if design is None:
        from pipeline.experiment import DesignConfig

        return DesignConfig()
    return design


# -- pairwise comparisons --------------------------------------------------------------------------
PAIRWISE_COLUMNS = ["spec", "by", "level_a", "level_b", "p_adj"]


def pairwise_spec(measure: str, direction: str, phase: str) -> str:
    """The ``spec`` of the pairwise rows of one panel: ``measure/direction/phase``.

    A row matches a panel when ``measure``, ``direction`` and ``phase`` are all words of its
    ``spec`` (separated by ``/``, ``:``, ``|``, ``,``, ``;`` or spaces), so ``"driver_torque_nm left curve"``
    matches too.
    """
    return f"{measure}/{direction}/{phase}"


def _spec_words(spec: str) -> set[str]:
    import re

    return {w for w in re.split(r"[\s/:|,;]+", str(spec)) if w}


def parse_by(by: Any) -> dict[str, str]:
    """``"group=R3L5, ff=0.5"`` -> ``{"group": "R3L5", "ff": "0.5"}``; empty / NaN -> ``{}``.

    Pairs are separated by ``,``, ``;`` or ``&``; a pair without ``=`` is an error naming it.
    """
    import re

    if by is None or (isinstance(by, float) and np.isnan(by)) or not str(by).strip():
        return {}
    out = {}
    for pair in re.split(r"[,;&]", str(by)):
        if not pair.strip():
            continue
        if "=" not in pair:
            raise PipelineError(f"pairwise 'by' value {by!r}: {pair.strip()!r} is not factor=level", column="by",
                                hint="write the fixed factors as e.g. 'group=R3L5, ff=0.5'")
        key, value = pair.split("=", 1)
        out[key.strip()] = value.strip()
    return out


def pairwise_rows(pairwise: pd.DataFrame | None, measure: str) -> pd.DataFrame | None:
    """The rows of ``pairwise`` whose ``spec`` names ``measure`` (None stays None)."""
    if pairwise is None:
        return None
    _check_pairwise(pairwise)
    keep = [measure in _spec_words(spec) for spec in pairwise["spec"]]
    return pairwise.loc[keep, PAIRWISE_COLUMNS].reset_index(drop=True)


def _check_pairwise(pairwise: pd.DataFrame) -> None:
    missing = [c for c in PAIRWISE_COLUMNS if c not in pairwise.columns]
    if missing:
        raise PipelineError(f"pairwise table lacks column(s) {missing}", column=",".join(missing),
                            hint=f"the table needs the columns {PAIRWISE_COLUMNS}")


def _brackets(pairwise: pd.DataFrame | None, spec_words: set[str], positions: dict, factors: list[str],
              x_levels: list, group_colour: dict, alpha: float = 0.05) -> list[tuple[float, float, str, str]]:
    """(x_a, x_b, stars, colour) of every significant comparison of one panel.

    ``positions`` maps a trace (group, *levels of the other within factors) to its x
    positions (one per level of the x factor, in order). A comparison of two x-factor levels
    spans the mean positions of the traces its ``by`` selects; a comparison of two levels of
    another factor (or of two groups) needs the x level in ``by`` and spans the two traces there.
    Rows naming levels the panel does not show are skipped.
    """
    from pipeline.experiment import same_level

    if pairwise is None or pairwise.empty:
        return []
    x_factor, keys = factors[0], ["group", *factors[1:]]
    out = []
    for row in pairwise.itertuples(index=False):
        if not spec_words <= _spec_words(row.spec) or not np.isfinite(float(row.p_adj)) or float(row.p_adj) >= alpha:
            continue
        fixed = parse_by(row.by)

        def matches(trace, fixed=fixed):
            return all(same_level(trace[keys.index(k)], v) for k, v in fixed.items() if k in keys)

        traces = [t for t in positions if matches(t)]
        ia = next((i for i, lv in enumerate(x_levels) if same_level(lv, row.level_a)), None)
        ib = next((i for i, lv in enumerate(x_levels) if same_level(lv, row.level_b)), None)
        if ia is not None and ib is not None and x_factor not in fixed and traces:
            # levels of the x factor: between the mean positions of the matching traces
            xa = float(np.mean([positions[t][ia] for t in traces]))
            xb = float(np.mean([positions[t][ib] for t in traces]))
        else:
            # levels of a trace factor (or of group) at one level of the x factor
            factor = next((k for k in keys if k not in fixed and
                           any(same_level(t[keys.index(k)], row.level_a) for t in positions) and
                           any(same_level(t[keys.index(k)], row.level_b) for t in positions)), None)
            at = next((i for i, lv in enumerate(x_levels) if x_factor in fixed and same_level(lv, fixed[x_factor])), None)
            if factor is None or at is None:
                continue
            k = keys.index(factor)
            ta = [t for t in traces if same_level(t[k], row.level_a)]
            tb = [t for t in traces if same_level(t[k], row.level_b)]
            if not ta or not tb:
                continue
            xa = float(np.mean([positions[t][at] for t in ta]))
            xb = float(np.mean([positions[t][at] for t in tb]))
        colour = next((c for g, c in group_colour.items() if "group" in fixed and same_level(g, fixed["group"])), "#000000")
        out.append((min(xa, xb), max(xa, xb), style.significance_mark(float(row.p_adj)), colour))
    return out


def interaction(conditions: pd.DataFrame, measure: str, design: Any = None, cfg: Any = None,
                pairwise: pd.DataFrame | None = None, synthetic: bool = False, confidence: float = 0.95):
    """Interaction plot of ``measure``: mean +- within-subject CI per group and condition.

    One panel per curve direction x phase. x = the levels of the first within factor of
    ``design`` (the HCR); one line per group (colour) and level of the other within factors
    (marker and line style, the FF); error bars = the Cousineau-Morey interval of
    :func:`pipeline.figures.intervals.within_subject_ci` (normalised within each group,
    K = all within cells); each participant's values as light, jittered points behind.

    Parameters
    ----------
    conditions : condition table (one row per participant x condition x direction x phase,
        columns ``participant``, ``group``, the within factors, ``direction``, ``phase``, ``measure``).
    measure : the column shown.
    design : ``params.design`` (group and level order); None = its defaults.
    cfg : ``params.figures`` (width, journal mode); None = its defaults.
    pairwise : optional table of pairwise comparisons with columns ``spec, by, level_a, level_b,
        p_adj``: a bracket with ``*`` (p_adj < .05) or ``**`` (< .01) is drawn for each row of a
        panel (``spec`` as :func:`pairwise_spec`; ``by`` the fixed factors, e.g.
        ``"group=R3L5, ff=0.5"``; ``level_a``/``level_b`` two levels of the factor compared).
        None = no marks.
    synthetic : stamp and title the figure as synthetic data.
    """
    from matplotlib.lines import Line2D

    from pipeline.figures.intervals import within_subject_ci

    design = _design(design)
    factors = [f for f in design.factors if f in conditions.columns]
    if not factors:
        raise PipelineError("the condition table has none of the design's within factors", column=",".join(design.factors))
    if pairwise is not None:
        _check_pairwise(pairwise)
    x_factor, trace_factors = factors[0], factors[1:]
    has_group = "group" in conditions.columns
    data = conditions if has_group else conditions.assign(group="all")
    groups = style.ordered_levels(data["group"], design.groups)
    x_levels = style.ordered_levels(data[x_factor], design.within[x_factor])
    trace_levels = [style.ordered_levels(data[f], design.within[f]) for f in trace_factors]
    combos = [()]
    for levels in trace_levels:
        combos = [(*c, v) for c in combos for v in levels]
    group_colour = style.level_colors(groups, style.GROUP_PALETTE)
    combo_marker = style.level_markers(combos)
    combo_line = style.level_linestyles(combos)
    traces = [(g, *c) for g in groups for c in combos]
    width = 0.62
    offsets = {t: (i + 0.5) / len(traces) * width - width / 2 for i, t in enumerate(traces)}
    positions = {t: [j + offsets[t] for j in range(len(x_levels))] for t in traces}
    jitter_rng = np.random.default_rng(0)  # fixed: the same data give the same file

    # laid out once at the end (style.fit_layout), not at every draw
    fig, axes = style.new_figure(cfg, "double", 118, nrows=len(DIRECTIONS), ncols=len(PHASES), sharex=True,
                                 constrained=False)
    for i, direction in enumerate(DIRECTIONS):
        for j, phase in enumerate(PHASES):
            ax = axes[i, j]
            part = data[(data["direction"] == direction) & (data["phase"] == phase)]
            ci = within_subject_ci(part, measure, "participant", factors, "group", confidence) if len(part) else None
            for t in traces:
                g, combo = t[0], t[1:]
                sel = part["group"] == g
                for f, v in zip(trace_factors, combo):
                    sel &= part[f] == v
                cell = part[sel]
                xs = np.array([x_levels.index(v) if v in x_levels else -1 for v in cell[x_factor]], float) + offsets[t]
                ax.scatter(xs + jitter_rng.uniform(-0.025, 0.025, len(xs)), cell[measure], s=3, color=group_colour[g],
                           alpha=0.25, linewidths=0, zorder=1)
                if ci is None or ci.empty:
                    continue
                csel = ci["group"] == g
                for f, v in zip(trace_factors, combo):
                    csel &= ci[f] == v
                rows = ci[csel].set_index(x_factor).reindex(x_levels)
                ax.errorbar(positions[t], rows["mean"], yerr=rows["ci_half_width"], color=group_colour[g],
                            marker=combo_marker[combo], ls=combo_line[combo], lw=1.0, ms=3.5, capsize=1.8,
                            elinewidth=0.8, zorder=3)
            marks = _brackets(pairwise, {measure, direction, phase}, positions, factors, x_levels, group_colour)
            if marks:
                lo, hi = ax.get_ylim()
                step = 0.06 * (hi - lo)
                for n, (xa, xb, stars, colour) in enumerate(marks):
                    y = hi + n * step
                    ax.plot([xa, xa, xb, xb], [y - step * 0.3, y, y, y - step * 0.3], color=colour, lw=0.6)
                    ax.text((xa + xb) / 2, y, stars, ha="center", va="bottom", color=colour, fontsize=style.MIN_FONT_PT)
                ax.set_ylim(lo, hi + (len(marks) + 0.5) * step)
            ax.set_title(f"{direction} curves, {phase}")
            ax.set_xticks(range(len(x_levels)), [style.level_label(v) for v in x_levels])
            if j == 0:
                ax.set_ylabel(MEASURE_TITLE.get(measure, measure))
            if i == len(DIRECTIONS) - 1:
                ax.set_xlabel(style.factor_label(x_factor, design, cfg))
    handles = [Line2D([], [], color=group_colour[g], lw=1.0, label=style.GROUP_LABEL.get(g, style.level_label(g)))
               for g in groups if has_group]
    if trace_factors:
        handles += [Line2D([], [], color="#444444", marker=combo_marker[c], ls=combo_line[c], lw=1.0, ms=3.5,
                           label=", ".join(f"{style.factor_label(f, design, cfg)} = {style.level_label(v)}" for f, v in zip(trace_factors, c)))
                    for c in combos]
    legend = fig.legend(handles=handles, loc="lower center", ncol=max(1, len(handles)))
    pct = f"{confidence * 100:g}"
    style.finish(fig, cfg, f"{MEASURE_TITLE.get(measure, measure)}: mean and {pct} % within-subject CI "
                 "(Cousineau-Morey); points = participants", synthetic)
    style.fit_layout(fig, cfg, synthetic, legend)
    return fig


def _condition_styles(design: Any, factors: list[str], values: pd.DataFrame) -> tuple[list, dict, dict]:
    """The conditions of ``values`` (tuples of the ``factors`` levels) in design order, with a
    colour per level of the first factor and a line style per level of the others."""
    levels = [style.ordered_levels(values[f], design.within.get(f)) for f in factors]
    conds = [()]
    for lv in levels:
        conds = [(*c, v) for c in conds for v in lv]
    colour = style.level_colors(levels[0]) if levels else {}
    rest = list(dict.fromkeys(c[1:] for c in conds))
    line = style.level_linestyles(rest)
    return conds, {c: colour[c[0]] for c in conds}, {c: line[c[1:]] for c in conds}


def _condition_text(factors: list[str], cond: tuple, cfg: Any = None) -> str:
    return ", ".join(f"{style.factor_label(f, cfg=cfg)} {style.level_label(v)}" for f, v in zip(factors, cond))


def timeseries(runs: list[tuple[dict, pd.DataFrame, np.ndarray]], participant: str, synthetic: bool = False,
               cfg: Any = None, design: Any = None):
    """One driver's conditions: lateral position and curvature; the torques with conflict shaded.

    ``runs``: (condition dict of the within factors, e.g. ``hcr``, ``ff``; canonical run
    DataFrame; per-sample bool conflict indicator) per condition, in display order. Double
    column width (``cfg`` = ``params.figures``), one row per condition; the conflict samples are
    shaded at low alpha behind the torque lines, so no signal is hidden.
    """
    design = _design(design)
    n = len(runs)
    journal = style._figures_config(cfg).journal
    fig, axes = style.new_figure(cfg, "double", 21.0 * n + (26 if not journal else 20), nrows=n, ncols=2, sharex=True,
                                 constrained=False)
    width_in, height_in = fig.get_size_inches()
    # fixed margins: constrained layout over 3 n axes would cost more than drawing them
    fig.subplots_adjust(left=0.66 / width_in, right=1 - 0.08 / width_in, bottom=0.4 / height_in,
                        top=1 - (0.72 if not journal else 0.45) / height_in, hspace=0.45, wspace=0.36)
    for r, (cond, df, conflict) in enumerate(runs):
        conflict_full = np.asarray(conflict, float)
        s_full = df["station"].to_numpy() / 1000.0
        # a few thousand points per line are all a figure this wide resolves
        df = df.iloc[:: max(1, len(df) // _MAX_LINE_POINTS)]
        s_km = df["station"].to_numpy() / 1000.0
        ax = axes[r, 0]
        ax.plot(s_km, df["lateral"], color=style.SIGNAL_COLOR["lateral"], linewidth=0.6, label="lateral position", zorder=3)
        ax.set_ylabel("lateral [m]")
        factors = [f for f in design.factors if f in cond] or list(cond)
        ax.set_title(_condition_text(factors, tuple(cond[f] for f in factors), cfg), loc="left")
        twin = ax.twinx()
        twin.plot(s_km, df["curvature"] * 1000.0, color=style.SIGNAL_COLOR["curvature"], linewidth=0.6, label="road curvature $\\kappa$")
        twin.set_ylabel("$\\kappa$ [1/km]")  # short: the label must fit the row height
        twin.grid(False)
        twin.spines["right"].set_visible(True)
        ax.set_zorder(twin.get_zorder() + 1)  # the lateral line over the curvature
        ax.patch.set_visible(False)
        ax = axes[r, 1]
        for ch, label in [("torque_driver", "driver"), ("torque_hsc", "HSC"), ("torque_fb", "feedback"), ("torque_ff", "feedforward")]:
            if ch in df:
                ax.plot(s_km, df[ch], color=style.SIGNAL_COLOR[ch], linewidth=0.6, label=label, zorder=3)
        lo, hi = ax.get_ylim()
        # a 1-pixel-high raster of O(t): exact and cheap however often the indicator switches
        ax.imshow(conflict_full[None, :], extent=(s_full[0], s_full[-1], lo, hi), aspect="auto",
                  cmap=_conflict_cmap(), vmin=0, vmax=1, interpolation="nearest", zorder=0)
        ax.set_ylim(lo, hi)
        ax.set_ylabel("torque [Nm]")
        for a in (axes[r, 0], ax):
            a.locator_params(axis="y", nbins=3)
        if r == 0:
            from matplotlib.patches import Patch

            h1, l1 = axes[0, 0].get_legend_handles_labels()
            h2, l2 = twin.get_legend_handles_labels()
            h3, l3 = ax.get_legend_handles_labels()
            conflict_patch = Patch(color=style.CONFLICT_COLOR, alpha=0.35, label="conflict")
            fig.legend(h1 + h2 + h3 + [conflict_patch], l1 + l2 + l3 + ["conflict"], loc="upper center", ncol=8,
                       bbox_to_anchor=(0.5, 1 - (0.3 if not journal else 0.05) / height_in), borderaxespad=0,
                       handlelength=1.5, columnspacing=1.0)
    for ax in axes[-1]:
        ax.set_xlabel("station [km]")
    style.finish(fig, cfg, f"Driver {participant}: lateral position, torques and conflict per condition", synthetic)
    return fig


def trajectories(profiles: pd.DataFrame, participant: str, synthetic: bool = False, cfg: Any = None,
                 design: Any = None):
    """One driver's lateral position against time from curve start, per condition and direction.

    ``profiles``: long table of the within factors (``hcr, ff``), ``direction, run_id, curve,
    t_rel_s, lateral`` (every sample of every measured curve window). Thin lines: single
    curves; thick: their mean. Colour = level of the first within factor, line style = the
    others (design order). Double column width.
    """
    design = _design(design)
    factors = [f for f in design.factors if f in profiles.columns]
    fig, axes = style.new_figure(cfg, "double", 70, nrows=1, ncols=len(DIRECTIONS), sharey=True)
    conds, colour, line = _condition_styles(design, factors, profiles)
    for j, direction in enumerate(DIRECTIONS):
        ax = axes[0, j]
        part = profiles[profiles["direction"] == direction]
        for cond in conds:
            sel = np.ones(len(part), bool)
            for f, v in zip(factors, cond):
                sel &= (part[f] == v).to_numpy()
            cell = part[sel]
            if cell.empty:
                continue
            for _, curve in cell.groupby(["run_id", "curve"]):
                ax.plot(curve["t_rel_s"], curve["lateral"], color=colour[cond], linewidth=0.3, alpha=0.3, linestyle=line[cond])
            mean = cell.groupby(cell["t_rel_s"].round(2))["lateral"].mean()
            ax.plot(mean.index, mean.to_numpy(), color=colour[cond], linewidth=1.2, linestyle=line[cond],
                    label=_condition_text(factors, cond, cfg) if j == 0 else None)
        ax.axvline(0.0, color="black", linewidth=0.6)
        ax.axhspan(-0.1, 0.1, color="#999999", alpha=0.15, linewidth=0)
        ax.set_title(f"{direction} curves (positive lateral = left)")
        ax.set_xlabel("time from curve start [s]")
        if j == 0:
            ax.set_ylabel("lateral position [m]")
    fig.legend(loc="outside right center")
    style.finish(fig, cfg, f"Driver {participant}: driven trajectories per condition", synthetic)
    return fig


def conflict_subgroups(conditions: pd.DataFrame, labels: pd.DataFrame, subgroups: list[str], synthetic: bool = False,
                       cfg: Any = None, design: Any = None):
    """Conflict time and torque per condition for the driver sub-groups (e.g. R2L1 vs R2L2).

    Per participant the condition values are averaged over directions; bars = median over the
    sub-group's drivers, error bars = IQR. Rows: conflict time, conflict torque; columns: phase.
    Conditions in design order. Double column width. Returns None when no participant carries
    one of the labels.
    """
    design = _design(design)
    lab = labels.assign(participant=labels["participant"].astype(str))
    data = conditions.assign(participant=conditions["participant"].astype(str)).merge(
        lab[["participant", "label"]], on="participant", how="inner")
    data = data[data["label"].isin(subgroups)]
    if data.empty:
        return None
    factors = [f for f in design.factors if f in data.columns]
    data = data.groupby(["label", "participant", *factors, "phase"], as_index=False)[["conflict_time_pct", "conflict_torque_nm"]].mean()
    conds, _, _ = _condition_styles(design, factors, data)
    palette = style.level_colors(subgroups, style.GROUP_PALETTE[1:] + style.GROUP_PALETTE[:1])
    fig, axes = style.new_figure(cfg, "double", 100, nrows=2, ncols=len(PHASES), sharex=True)
    width = 0.8 / len(subgroups)
    for i, measure in enumerate(["conflict_time_pct", "conflict_torque_nm"]):
        for j, phase in enumerate(PHASES):
            ax = axes[i, j]
            part = data[data["phase"] == phase]
            for g, sub in enumerate(subgroups):
                n = part.loc[part["label"] == sub, "participant"].nunique()
                for c, cond in enumerate(conds):
                    sel = part["label"] == sub
                    for f, v in zip(factors, cond):
                        sel &= part[f] == v
                    centre, lo, hi = _centre_and_interval(part.loc[sel, measure], "iqr")
                    x = c - 0.4 + (g + 0.5) * width
                    ax.bar(x, centre, width * 0.95, color=palette[sub], edgecolor="black", linewidth=0.4,
                           label=f"{sub} (n={n})" if c == 0 and i == 0 and j == 0 else None)
                    ax.errorbar(x, centre, yerr=[[lo], [hi]], color="black", linewidth=0.8, capsize=1.5)
            ax.set_ylabel(MEASURE_TITLE[measure])
            ax.set_title(f"{phase} phase")
            ax.set_xticks(range(len(conds)), ["\n".join(style.level_label(v) for v in c) for c in conds])
            if i == 1:
                ax.set_xlabel("condition (" + ", ".join(style.factor_label(f, design, cfg) for f in factors) + ")")
    fig.legend(loc="outside lower center", ncol=len(subgroups))
    style.finish(fig, cfg, "Conflict per driver sub-group (median, IQR over drivers; both directions)", synthetic)
    return fig
