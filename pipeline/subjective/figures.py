"""Figures of the subjective measures (METHOD.md section 9): built in memory, saved by the caller.

* :func:`cars_figure`: every CARS rating per condition (equal ratings fanned out side by side)
  with the group medians.
* :func:`satisfaction_usefulness_figure`: the Van der Laan plane, median and IQR per condition,
  one panel per group.

Both take the scored table (and the descriptives) and return a matplotlib figure; nothing is
written here.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from pipeline.figures import style
from pipeline.subjective.analysis import MEASURES, condition_rows, conditions, group_rows

#: Horizontal offset of each group inside a condition's slot in the CARS figure.
_GROUP_OFFSET = 0.2


def _spread(values: np.ndarray, half_width: float, step: float = 0.04) -> np.ndarray:
    """Horizontal offsets that fan out equal values side by side (a deterministic jitter).

    Ratings are integers, so random jitter still stacks many points on one spot; spreading the
    c copies of a value evenly over up to +-half_width shows how many there are.
    """
    offsets = np.zeros(len(values))
    for value in np.unique(values):
        where = np.flatnonzero(values == value)
        half = min(half_width, step * (len(where) - 1) / 2)
        offsets[where] = np.linspace(-half, half, len(where))
    return offsets


def _incomplete_note(scored: pd.DataFrame, cfg) -> str:
    """e.g. 'R3L5 group incomplete: 13 of 16 participants, some cells missing'."""
    notes = []
    for group in cfg.groups:
        rows = scored[scored["group"] == group]
        n_participants = rows["participant"].nunique()
        expected = cfg.participants_per_group.get(group, n_participants)
        cells_missing = rows[list(MEASURES)].isna().to_numpy().any()
        if n_participants < expected or cells_missing:
            parts = [f"{n_participants} of {expected} participants"] if n_participants < expected else []
            parts += ["some cells missing"] if cells_missing else []
            notes.append(f"{style.GROUP_LABEL.get(group, group)} group incomplete: {', '.join(parts)}")
    return "; ".join(notes)


def _group_subtitle(scored: pd.DataFrame, group: str, cfg) -> str:
    n = scored.loc[scored["group"] == group, "participant"].nunique()
    label = style.GROUP_LABEL.get(group, group)
    expected = cfg.participants_per_group
    if group in expected and expected[group] != n:
        return f"{label} ({n} of {expected[group]} participants)"
    return f"{label} ({n} participants)"


def cars_figure(scored: pd.DataFrame, descriptives: pd.DataFrame, cfg):
    """CARS ratings per condition: individual ratings as points, group medians as bars.

    Equal ratings of a group and condition are spread side by side (at most
    ``cfg.jitter_width`` either way), so the number of drivers giving each rating is visible.

    Conditions on x in HCR order, the feedforward gains within each HCR; one colour per group.
    Groups with fewer participants than ``cfg.participants_per_group`` say so ("13 of 16").
    """
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    style.apply()
    slots = conditions(cfg)
    fig, ax = plt.subplots(figsize=(7.2, 3.8))
    offsets = np.linspace(-_GROUP_OFFSET, _GROUP_OFFSET, len(cfg.groups))
    medians = descriptives[descriptives["measure"] == "cars"].set_index(["group", "hcr", "ff"])
    for slot, (hcr, ff) in enumerate(slots):
        for offset, group in zip(offsets, cfg.groups):
            ratings = condition_rows(group_rows(scored, group), hcr, ff)["cars"].dropna()
            x = slot + offset + _spread(ratings.to_numpy(), cfg.jitter_width)
            colour = style.GROUP_COLOR.get(group, "#444444")
            ax.scatter(x, ratings, s=14, color=colour, alpha=0.6, linewidths=0, zorder=4)
            median = medians.loc[(group, hcr, ff), "median"]
            if np.isfinite(median):
                ax.hlines(median, slot + offset - 0.14, slot + offset + 0.14, color=colour, linewidth=2.6, zorder=2)
                ax.hlines(median, slot + offset - 0.14, slot + offset + 0.14, color="black", linewidth=0.6, zorder=3)
            ax.text(slot + offset, 0.35, f"{len(ratings)}", ha="center", va="bottom", fontsize=6, color=colour)
    n_ff = len(cfg.ff_gains)
    for boundary in range(n_ff, len(slots), n_ff):
        ax.axvline(boundary - 0.5, color="#999999", linewidth=0.6, zorder=1)
    ax.set_xticks(range(len(slots)))
    ax.set_xticklabels([f"{ff:g}" for _, ff in slots])
    for i, hcr in enumerate(cfg.hcrs):
        centre = i * n_ff + (n_ff - 1) / 2
        ax.text(centre, -0.13, style.HCR_LABEL.get(hcr, hcr), transform=ax.get_xaxis_transform(),
                ha="center", va="top", fontsize=8, color=style.HCR_COLOR.get(hcr, "black"), fontweight="bold")
    ax.set_xlim(-0.6, len(slots) - 0.4)
    ax.set_ylim(0.2, 10.6)
    ax.set_yticks(range(1, 11))
    ax.grid(axis="x", visible=False)
    ax.set_xlabel("Feedforward gain K$_{LoHS}$ [-] within each reference trajectory (HCR)", labelpad=16)
    ax.set_ylabel("CARS rating [1 = worst .. 10 = best]")
    handles = [
        Line2D([], [], marker="o", linestyle="", color=style.GROUP_COLOR.get(g, "#444444"), alpha=0.7,
               label=_group_subtitle(scored, g, cfg))
        for g in cfg.groups
    ] + [Line2D([], [], color="black", linewidth=2, label="group median"),
         Line2D([], [], linestyle="", label="small numbers: ratings available")]
    ax.legend(handles=handles, loc="lower left", bbox_to_anchor=(0.0, 1.0), ncol=2, frameon=False, borderaxespad=0.2)
    note = _incomplete_note(scored, cfg)
    title = "CARS per condition (real questionnaire data)"
    ax.set_title(title + (f"\n{note}" if note else ""), pad=34, fontsize=9)
    fig.tight_layout()
    return fig


def satisfaction_usefulness_figure(descriptives: pd.DataFrame, scored: pd.DataFrame, cfg):
    """Van der Laan plane: median and IQR of usefulness (x) and satisfaction (y) per condition.

    One panel per group; colour per HCR, marker per feedforward gain (filled for the highest
    gain, open otherwise). Medians and IQRs of the two scales come from their own available
    values, so a condition's n can differ between the axes.
    """
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    style.apply()
    stats = descriptives.set_index(["measure", "group", "hcr", "ff"])
    fig, axes = plt.subplots(1, len(cfg.groups), figsize=(7.2, 3.9), sharex=True, sharey=True)
    axes = np.atleast_1d(axes)
    top_gain = max(cfg.ff_gains)
    for ax, group in zip(axes, cfg.groups):
        ax.axhline(0, color="#777777", linewidth=0.6, zorder=1)
        ax.axvline(0, color="#777777", linewidth=0.6, zorder=1)
        for hcr in cfg.hcrs:
            for ff in cfg.ff_gains:
                use = stats.loc[("usefulness", group, hcr, ff)]
                sat = stats.loc[("satisfaction", group, hcr, ff)]
                if not (np.isfinite(use["median"]) and np.isfinite(sat["median"])):
                    continue
                colour = style.HCR_COLOR.get(hcr, "black")
                ax.errorbar(
                    use["median"], sat["median"],
                    xerr=[[use["median"] - use["q1"]], [use["q3"] - use["median"]]],
                    yerr=[[sat["median"] - sat["q1"]], [sat["q3"] - sat["median"]]],
                    color=colour, elinewidth=0.9, capsize=2, alpha=0.8, zorder=2,
                    marker=style.FF_MARKER.get(ff, "o"), markersize=6.5,
                    markerfacecolor=colour if ff == top_gain else "white", markeredgecolor=colour,
                    markeredgewidth=1.3, linestyle="none",
                )
        ax.set_xlim(-2.1, 2.1)
        ax.set_ylim(-2.1, 2.1)
        ax.set_xticks(np.arange(-2, 2.5, 1))
        ax.set_yticks(np.arange(-2, 2.5, 1))
        ax.set_aspect("equal")
        n_cells = stats.loc[(["usefulness", "satisfaction"], group), "n"]
        n_text = f"n = {n_cells.min()}" if n_cells.min() == n_cells.max() else f"n = {n_cells.min()}-{n_cells.max()}"
        ax.set_title(f"{_group_subtitle(scored, group, cfg)}\n{n_text} per scale and condition", fontsize=9)
        ax.set_xlabel("Usefulness [-2 .. 2]")
    axes[0].set_ylabel("Satisfaction [-2 .. 2]")
    hcr_handles = [Line2D([], [], color=style.HCR_COLOR.get(h, "black"), marker="o", linestyle="", label=style.HCR_LABEL.get(h, h))
                   for h in cfg.hcrs]
    ff_handles = [Line2D([], [], color="black", marker=style.FF_MARKER.get(f, "o"), linestyle="",
                         markerfacecolor="black" if f == top_gain else "white", label=f"K$_{{LoHS}}$ = {f:g}")
                  for f in cfg.ff_gains]
    fig.legend(handles=hcr_handles + ff_handles, loc="center left", bbox_to_anchor=(1.0, 0.5), frameon=False,
               title="HCR / gain")
    note = _incomplete_note(scored, cfg)
    fig.suptitle("Van der Laan acceptance: median and IQR per condition (real questionnaire data)"
                 + (f"\n{note}" if note else ""), fontsize=9)
    fig.tight_layout()
    return fig
