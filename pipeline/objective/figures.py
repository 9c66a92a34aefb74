"""Figures of the objective measures (thesis Figures 24-27 and the per-driver figures).

Each function takes tables/arrays and returns a matplotlib figure; saving is left to the
caller (``pipeline.io.save_figure``). Figures made from synthetic data carry the synthetic
stamp and say so in their title.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from pipeline.figures import style
from pipeline.objective.anova import DIRECTIONS, MEASURE_TITLE, PHASES

FF_HATCH = {0.5: "///", 0.92: ""}
FF_ALPHA = {0.5: 0.55, 0.92: 1.0}


def _conflict_cmap():
    from matplotlib.colors import ListedColormap

    return ListedColormap([(0, 0, 0, 0), (0.69, 0, 0, 0.25)])


_CONFLICT_CMAP = _conflict_cmap()
_MAX_LINE_POINTS = 3000


def _levels(values, order) -> list:
    present = list(pd.unique(values))
    return [v for v in order if v in present] + [v for v in present if v not in order]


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


def overview(conditions: pd.DataFrame, measure: str, interval: str = "iqr", synthetic: bool = False):
    """Grouped bars of ``measure``: group x condition, one panel per direction x phase.

    Bar = median over participants (``interval='iqr'``, error bar = interquartile range) or
    mean (``'sem'``, error bar = standard error). Colour = HCR, hatching and transparency = FF.
    """
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    style.apply()
    fig, axes = plt.subplots(len(DIRECTIONS), len(PHASES), figsize=(9, 6), sharey=True, squeeze=False)
    groups = _levels(conditions["group"], style.GROUP_ORDER)
    hcrs = _levels(conditions["hcr"], style.HCR_ORDER)
    ffs = _levels(conditions["ff"], style.FF_ORDER)
    width = 0.8 / (len(hcrs) * len(ffs))
    for i, direction in enumerate(DIRECTIONS):
        for j, phase in enumerate(PHASES):
            ax = axes[i, j]
            part = conditions[(conditions["direction"] == direction) & (conditions["phase"] == phase)]
            for g, group in enumerate(groups):
                k = 0
                for hcr in hcrs:
                    for ff in ffs:
                        vals = part.loc[(part["group"] == group) & (part["hcr"] == hcr) & (part["ff"] == ff), measure]
                        centre, lo, hi = _centre_and_interval(vals, interval)
                        x = g - 0.4 + (k + 0.5) * width
                        ax.bar(x, centre, width * 0.95, color=style.HCR_COLOR.get(hcr, "#777777"), alpha=FF_ALPHA.get(ff, 1.0),
                               hatch=FF_HATCH.get(ff, ""), edgecolor="black", linewidth=0.4)
                        ax.errorbar(x, centre, yerr=[[lo], [hi]], color="black", linewidth=0.8, capsize=1.5)
                        k += 1
            ax.set_xticks(range(len(groups)), [style.GROUP_LABEL.get(g, g) for g in groups])
            ax.set_title(f"{direction} curves, {phase}")
            if j == 0:
                ax.set_ylabel(MEASURE_TITLE.get(measure, measure))
            ax.set_xlabel("driver group")
    handles = [Patch(facecolor=style.HCR_COLOR.get(h, "#777777"), label=style.HCR_LABEL.get(h, h)) for h in hcrs]
    handles += [Patch(facecolor="white", edgecolor="black", hatch=FF_HATCH.get(f, ""), alpha=FF_ALPHA.get(f, 1.0),
                      label=f"K$_{{LoHS}}$={f:g}") for f in ffs]
    centre = "median, IQR" if interval == "iqr" else "mean, SEM"
    fig.legend(handles=handles, loc="lower center", ncol=len(handles), frameon=False, bbox_to_anchor=(0.5, -0.04))
    fig.suptitle(style.synthetic_title(f"{MEASURE_TITLE.get(measure, measure)} per group and condition ({centre} over drivers)", synthetic))
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    style.mark_synthetic(fig, synthetic)
    return fig


def timeseries(runs: list[tuple[dict, pd.DataFrame, np.ndarray]], participant: str, synthetic: bool = False):
    """One driver's 8 conditions: lateral position and curvature; the torques with conflict shaded.

    ``runs``: (condition dict with ``hcr``, ``ff``; canonical run DataFrame; per-sample bool
    conflict indicator) per condition, in display order.
    """
    import matplotlib.pyplot as plt

    style.apply()
    n = len(runs)
    fig, axes = plt.subplots(n, 2, figsize=(11, 1.6 * n + 0.8), sharex=True, squeeze=False)
    for r, (cond, df, conflict) in enumerate(runs):
        conflict_full = np.asarray(conflict, float)
        s_full = df["station"].to_numpy() / 1000.0
        # a few thousand points per line are all a figure this wide resolves
        df = df.iloc[:: max(1, len(df) // _MAX_LINE_POINTS)]
        s_km = df["station"].to_numpy() / 1000.0
        ax = axes[r, 0]
        ax.plot(s_km, df["lateral"], color=style.SIGNAL_COLOR["lateral"], linewidth=0.7, label="lateral position")
        ax.set_ylabel("lateral [m]")
        ax.set_title(style.condition_label(cond["hcr"], cond["ff"]), loc="left", fontsize=8)
        twin = ax.twinx()
        twin.plot(s_km, df["curvature"] * 1000.0, color=style.SIGNAL_COLOR["curvature"], linewidth=0.7, label="road curvature")
        twin.set_ylabel("curvature [1/km]")
        twin.grid(False)
        ax = axes[r, 1]
        for ch, label in [("torque_driver", "driver"), ("torque_hsc", "HSC"), ("torque_fb", "feedback"), ("torque_ff", "feedforward")]:
            if ch in df:
                ax.plot(s_km, df[ch], color=style.SIGNAL_COLOR[ch], linewidth=0.7, label=label)
        lo, hi = ax.get_ylim()
        # a 1-pixel-high raster of O(t): exact and cheap however often the indicator switches
        ax.imshow(conflict_full[None, :], extent=(s_full[0], s_full[-1], lo, hi), aspect="auto",
                  cmap=_CONFLICT_CMAP, vmin=0, vmax=1, interpolation="nearest", zorder=0)
        ax.plot([], [], color="#B00000", alpha=0.3, linewidth=6, label="conflict")
        ax.set_ylim(lo, hi)
        ax.set_ylabel("torque [Nm]")
        if r == 0:
            h1, l1 = axes[0, 0].get_legend_handles_labels()
            h2, l2 = twin.get_legend_handles_labels()
            axes[0, 0].legend(h1 + h2, l1 + l2, loc="upper right", ncol=2)
            ax.legend(loc="upper right", ncol=5)
    for ax in axes[-1]:
        ax.set_xlabel("station [km]")
    fig.suptitle(style.synthetic_title(f"Driver {participant}: lateral position, torques and conflict per condition", synthetic))
    fig.tight_layout()
    style.mark_synthetic(fig, synthetic)
    return fig


def trajectories(profiles: pd.DataFrame, participant: str, synthetic: bool = False):
    """One driver's lateral position against time from curve start, per condition and direction.

    ``profiles``: long table ``hcr, ff, direction, run_id, curve, t_rel_s, lateral`` (every
    sample of every measured curve window). Thin lines: single curves; thick: their mean.
    """
    import matplotlib.pyplot as plt

    style.apply()
    fig, axes = plt.subplots(1, len(DIRECTIONS), figsize=(10, 4), sharey=True, squeeze=False)
    hcrs = _levels(profiles["hcr"], style.HCR_ORDER)
    ffs = _levels(profiles["ff"], style.FF_ORDER)
    for j, direction in enumerate(DIRECTIONS):
        ax = axes[0, j]
        part = profiles[profiles["direction"] == direction]
        for hcr in hcrs:
            for ff in ffs:
                cell = part[(part["hcr"] == hcr) & (part["ff"] == ff)]
                if cell.empty:
                    continue
                color = style.HCR_COLOR.get(hcr, "#777777")
                for _, curve in cell.groupby(["run_id", "curve"]):
                    ax.plot(curve["t_rel_s"], curve["lateral"], color=color, linewidth=0.3, alpha=0.3,
                            linestyle=style.FF_LINESTYLE.get(ff, "-"))
                mean = cell.groupby(cell["t_rel_s"].round(2))["lateral"].mean()
                ax.plot(mean.index, mean.to_numpy(), color=color, linewidth=1.6, linestyle=style.FF_LINESTYLE.get(ff, "-"),
                        label=style.condition_label(hcr, ff))
        ax.axvline(0.0, color="black", linewidth=0.6)
        ax.axhspan(-0.1, 0.1, color="#999999", alpha=0.15, linewidth=0)
        ax.set_title(f"{direction} curves (positive lateral = left)")
        ax.set_xlabel("time from curve start [s]")
        if j == 0:
            ax.set_ylabel("lateral position [m]")
    axes[0, -1].legend(loc="best", fontsize=7)
    fig.suptitle(style.synthetic_title(f"Driver {participant}: driven trajectories per condition", synthetic))
    fig.tight_layout()
    style.mark_synthetic(fig, synthetic)
    return fig


def conflict_subgroups(conditions: pd.DataFrame, labels: pd.DataFrame, subgroups: list[str], synthetic: bool = False):
    """Conflict time and torque per condition for the driver sub-groups (e.g. R2L1 vs R2L2).

    Per participant the condition values are averaged over directions; bars = median over the
    sub-group's drivers, error bars = IQR. Rows: conflict time, conflict torque; columns: phase.
    Returns None when no participant carries one of the labels.
    """
    import matplotlib.pyplot as plt

    lab = labels.assign(participant=labels["participant"].astype(str))
    data = conditions.assign(participant=conditions["participant"].astype(str)).merge(
        lab[["participant", "label"]], on="participant", how="inner")
    data = data[data["label"].isin(subgroups)]
    if data.empty:
        return None
    style.apply()
    data = data.groupby(["label", "participant", "hcr", "ff", "phase"], as_index=False)[["conflict_time_pct", "conflict_torque_nm"]].mean()
    hcrs = _levels(data["hcr"], style.HCR_ORDER)
    ffs = _levels(data["ff"], style.FF_ORDER)
    conds = [(h, f) for h in hcrs for f in ffs]
    palette = ["#D55E00", "#56B4E9", "#009E73", "#CC79A7"]
    fig, axes = plt.subplots(2, len(PHASES), figsize=(10, 5.5), sharex=True, squeeze=False)
    width = 0.8 / len(subgroups)
    for i, measure in enumerate(["conflict_time_pct", "conflict_torque_nm"]):
        for j, phase in enumerate(PHASES):
            ax = axes[i, j]
            part = data[data["phase"] == phase]
            for g, sub in enumerate(subgroups):
                n = part.loc[part["label"] == sub, "participant"].nunique()
                for c, (hcr, ff) in enumerate(conds):
                    vals = part.loc[(part["label"] == sub) & (part["hcr"] == hcr) & (part["ff"] == ff), measure]
                    centre, lo, hi = _centre_and_interval(vals, "iqr")
                    x = c - 0.4 + (g + 0.5) * width
                    ax.bar(x, centre, width * 0.95, color=palette[g % len(palette)], edgecolor="black", linewidth=0.4,
                           label=f"{sub} (n={n})" if c == 0 else None)
                    ax.errorbar(x, centre, yerr=[[lo], [hi]], color="black", linewidth=0.8, capsize=1.5)
            ax.set_ylabel(MEASURE_TITLE[measure])
            ax.set_title(f"{phase} phase")
            ax.set_xticks(range(len(conds)), [f"{h}\n{f:g}" for h, f in conds], fontsize=7)
            if i == 1:
                ax.set_xlabel("condition (HCR, K$_{LoHS}$)")
    axes[0, 0].legend(loc="best")
    fig.suptitle(style.synthetic_title("Conflict per driver sub-group (median, IQR over drivers; both directions)", synthetic))
    fig.tight_layout()
    style.mark_synthetic(fig, synthetic)
    return fig
