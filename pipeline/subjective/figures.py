"""Figures of the subjective measures (METHOD.md section 9): built in memory, saved by the caller.

* :func:`cars_figure`: every CARS rating per condition (equal ratings fanned out side by side)
  with the group medians.
* :func:`satisfaction_usefulness_figure`: the Van der Laan plane, median and IQR per condition,
  one panel per group.

The conditions are laid out by the Friedman factor
(:func:`~pipeline.subjective.config.friedman_across`): its levels are the outer groups of the
CARS figure's x axis and the colours of the Van der Laan plane, the other factors' combinations
inside them. Words and styles of the thesis figures (fixed colours and labels of the
reference trajectories, gain markers) are used by role (``design.roles``), never by factor
name.

Both take the scored table (and the descriptives) and return a matplotlib figure at the
double-column width of the ``figures`` section, fonts of at least
:data:`pipeline.figures.style.MIN_FONT_PT` (:mod:`pipeline.figures.style`; the stage renders them
with :func:`pipeline.figures.render.render_figures`); nothing is written here. The data are the
real questionnaires: no synthetic stamp; ``figures.journal`` drops the titles.
"""

from __future__ import annotations

import itertools

import numpy as np
import pandas as pd

from pipeline.experiment import level_text
from pipeline.figures import style
from pipeline.subjective.analysis import MEASURES, condition_rows, group_rows
from pipeline.subjective.config import friedman_across
from pipeline.subjective.questionnaire import ALL_GROUPS

#: Half the horizontal span the groups of a condition take in the CARS figure (2 groups; 3+ use _WIDE_SPAN).
_GROUP_OFFSET = 0.2
_WIDE_SPAN = 0.3
#: Half-width of a group's median bar in the CARS figure (2 groups).
_MEDIAN_HALF_WIDTH = 0.14
#: Okabe-Ito, the colour-blind-safe palette of :mod:`pipeline.figures.style`, for names it does not fix.
_PALETTE = ("#E69F00", "#56B4E9", "#009E73", "#0072B2", "#D55E00", "#CC79A7", "#F0E442", "#000000")
_MARKERS = ("o", "s", "^", "D", "v", "P")


def _factor_label(design, factor: str, figures_cfg=None) -> str:
    """Axis wording of a factor: the lab's label (``figures.factor_labels``), else what its role
    says it is, else the factor's own name."""
    labels = getattr(figures_cfg, "factor_labels", None) or {}
    if factor in labels:
        return labels[factor]
    if factor == design.reference_factor:
        return f"reference trajectory ({factor})"
    if factor == design.gain_factor:
        return f"feedforward gain {factor} [-]"
    return factor


def _colours(names: list[str], fixed: dict[str, str]) -> dict[str, str]:
    """One colour per name, in order: the style's colour where it fixes one, else the next free palette colour.

    The same design gives the same colours in every figure (they depend on the names and
    their order only).
    """
    free = itertools.cycle([c for c in _PALETTE if c not in {fixed[n] for n in names if n in fixed}] or list(_PALETTE))
    return {n: fixed[n] if n in fixed else next(free) for n in names}


def group_colours(design) -> dict[str, str]:
    """Colour of each design group (and of 'all')."""
    return {**_colours(list(design.groups), style.GROUP_COLOR), ALL_GROUPS: style.GROUP_COLOR[ALL_GROUPS]}


def _fixed_level_colours(design, factor: str) -> dict[str, str]:
    """The style's fixed colours of reference trajectories (by level name) when ``factor`` is the reference role."""
    return style.HCR_COLOR if factor == design.reference_factor else {}


def _level_colours(design, factor: str) -> dict:
    """One colour per level of ``factor`` (the Friedman factor), in declared order."""
    names = design.level_names(factor)
    by_name = _colours(names, _fixed_level_colours(design, factor))
    return {level: by_name[name] for level, name in zip(design.within[factor], names)}


def _level_label(design, factor: str, level) -> str:
    text = level_text(level)
    return style.HCR_LABEL.get(text, text) if factor == design.reference_factor else text


def _group_label(group: str) -> str:
    return style.GROUP_LABEL.get(group, group)


def _inner(design, across: str) -> tuple[list[str], list[tuple]]:
    """The factors other than ``across`` (design order) and their combinations (one empty combination when none)."""
    others = [f for f in design.factors if f != across]
    return others, list(itertools.product(*(design.within[f] for f in others)))


def _condition(design, across: str, level, others: list[str], combo: tuple) -> tuple:
    """The condition (levels in ``design.factors`` order, as the tables key it) of a level of ``across`` and a combination of the others."""
    levels = {across: level, **dict(zip(others, combo))}
    return tuple(levels[f] for f in design.factors)


def _combo_text(others: list[str], combo: tuple) -> str:
    return ", ".join(level_text(v) for v in combo)


def _combo_label(others: list[str], combo: tuple) -> str:
    return ", ".join(f"{f} = {level_text(v)}" for f, v in zip(others, combo))


def _combo_markers(design, others: list[str], combos: list[tuple]) -> list[str]:
    if others == [design.gain_factor] and design.gain_factor is not None:
        # the style's markers of the feedforward gains, by value, where it has one
        return [style.FF_MARKER.get(c[0], _MARKERS[i % len(_MARKERS)]) for i, c in enumerate(combos)]
    return [_MARKERS[i % len(_MARKERS)] for i in range(len(combos))]


def _stats_group(design, group: str) -> str:
    """The descriptives' group of a design group ('all' when the design has one group)."""
    return ALL_GROUPS if len(design.groups) == 1 else group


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


def _incomplete_note(scored: pd.DataFrame, design, expected: dict[str, int]) -> str:
    """e.g. 'R3L5 group incomplete: 13 of 16 participants, some cells missing'."""
    notes = []
    for group in design.groups:
        rows = scored[scored["group"] == group]
        n_participants = rows["participant"].nunique()
        n_expected = expected.get(group, n_participants)
        cells_missing = rows[list(MEASURES)].isna().to_numpy().any()
        if n_participants < n_expected or cells_missing:
            parts = [f"{n_participants} of {n_expected} participants"] if n_participants < n_expected else []
            parts += ["some cells missing"] if cells_missing else []
            notes.append(f"{_group_label(group)} group incomplete: {', '.join(parts)}")
    return "; ".join(notes)


def _group_subtitle(scored: pd.DataFrame, group: str, expected: dict[str, int]) -> str:
    n = scored.loc[scored["group"] == group, "participant"].nunique()
    label = _group_label(group)
    if group in expected and expected[group] != n:
        return f"{label} ({n} of {expected[group]} participants)"
    return f"{label} ({n} participants)"


def cars_figure(scored: pd.DataFrame, descriptives: pd.DataFrame, cfg, design, expected: dict[str, int],
                figures_cfg=None):
    """CARS ratings per condition: individual ratings as points, group medians as bars.

    Equal ratings of a group and condition are spread side by side (at most
    ``cfg.jitter_width`` either way), so the number of drivers giving each rating is visible.

    Conditions on x: the levels of the Friedman factor
    (:func:`~pipeline.subjective.config.friedman_across`) in declared order, the combinations
    of the other factors (design order) within each; one colour per group (:func:`group_colours`), groups in
    ``design.groups`` order. ``expected`` gives each group's participants in the experiment;
    a group with fewer in the file says so ("13 of 16"). ``figures_cfg``: the ``figures``
    section (width, journal mode; default its defaults).
    """
    from matplotlib.lines import Line2D

    first = friedman_across(cfg, design).factor
    others, combos = _inner(design, first)
    slots = [_condition(design, first, level, others, combo) for level in design.within[first] for combo in combos]
    colours = group_colours(design)
    n_groups = len(design.groups)
    fig, axes = style.new_figure(figures_cfg, "double", 100.0)
    ax = axes[0, 0]
    span = _GROUP_OFFSET if n_groups <= 2 else _WIDE_SPAN
    offsets = np.linspace(-span, span, n_groups) if n_groups > 1 else np.zeros(1)
    spacing = 2 * span / (n_groups - 1) if n_groups > 1 else 1.0
    bar_half = min(_MEDIAN_HALF_WIDTH, 0.35 * spacing)
    jitter = min(cfg.jitter_width, 0.45 * spacing)
    medians = descriptives[descriptives["measure"] == "cars"].set_index(["group", *design.factors])
    for slot, condition in enumerate(slots):
        for offset, group in zip(offsets, design.groups):
            ratings = condition_rows(group_rows(scored, group), design, condition)["cars"].dropna()
            x = slot + offset + _spread(ratings.to_numpy(), jitter)
            colour = colours[group]
            ax.scatter(x, ratings, s=14, color=colour, alpha=0.6, linewidths=0, zorder=4)
            median = medians.loc[(_stats_group(design, group), *condition), "median"]
            if np.isfinite(median):
                ax.hlines(median, slot + offset - bar_half, slot + offset + bar_half, color=colour, linewidth=2.6, zorder=2)
                ax.hlines(median, slot + offset - bar_half, slot + offset + bar_half, color="black", linewidth=0.6, zorder=3)
            ax.text(slot + offset, 0.35, f"{len(ratings)}", ha="center", va="bottom", fontsize=style.MIN_FONT_PT,
                    color=colour)
    n_inner = len(combos)
    for boundary in range(n_inner, len(slots), n_inner):
        ax.axvline(boundary - 0.5, color="#999999", linewidth=0.6, zorder=1)
    ax.set_xticks(range(len(slots)))
    level_colours = _level_colours(design, first)
    # coloured only with the style's fixed colours: palette colours here would read as groups
    fixed = _fixed_level_colours(design, first)
    colour_levels = all(name in fixed for name in design.level_names(first))
    if others:
        ax.set_xticklabels([_combo_text(others, c) for _ in design.within[first] for c in combos])
        for i, level in enumerate(design.within[first]):
            centre = i * n_inner + (n_inner - 1) / 2
            # below the tick labels by a distance in points: an axes fraction moves with the figure's height
            ax.annotate(_level_label(design, first, level), xy=(centre, 0), xycoords=ax.get_xaxis_transform(),
                        xytext=(0, -14), textcoords="offset points", ha="center", va="top", fontsize=8, fontweight="bold",
                        color=level_colours[level] if colour_levels else "black", annotation_clip=False)
        inner_label = " x ".join(_factor_label(design, f, figures_cfg) for f in others)
        ax.set_xlabel(f"{inner_label} within each {_factor_label(design, first, figures_cfg)}", labelpad=16)
    else:
        ax.set_xticklabels([_level_label(design, first, level) for level in design.within[first]])
        ax.set_xlabel(_factor_label(design, first, figures_cfg))
    ax.set_xlim(-0.6, len(slots) - 0.4)
    ax.set_ylim(0.2, 10.6)
    ax.set_yticks(range(1, 11))
    ax.grid(axis="x", visible=False)
    ax.set_ylabel("CARS rating [1 = worst .. 10 = best]")
    handles = [
        Line2D([], [], marker="o", linestyle="", color=colours[g], alpha=0.7, label=_group_subtitle(scored, g, expected))
        for g in design.groups
    ] + [Line2D([], [], color="black", linewidth=2, label="group median"),
         Line2D([], [], linestyle="", label="small numbers: ratings available")]
    ax.legend(handles=handles, loc="lower left", bbox_to_anchor=(0.0, 1.0), ncol=2, frameon=False, borderaxespad=0.2)
    if not style.journal(figures_cfg):
        note = _incomplete_note(scored, design, expected)
        fig.suptitle("CARS per condition (real questionnaire data)" + (f"\n{note}" if note else ""))
    return fig


def satisfaction_usefulness_figure(descriptives: pd.DataFrame, scored: pd.DataFrame, cfg, design, expected: dict[str, int],
                                   figures_cfg=None):
    """Van der Laan plane: median and IQR of usefulness (x) and satisfaction (y) per condition.

    One panel per group (``design.groups`` order); colour per level of the Friedman factor
    (:func:`~pipeline.subjective.config.friedman_across`), marker per combination of the other factors (filled for the last combination, e.g.
    the highest gain, open otherwise). Medians and IQRs of the two scales come from their own
    available values, so a condition's n can differ between the axes. ``figures_cfg``: the
    ``figures`` section (width, journal mode; default its defaults).
    """
    from matplotlib.lines import Line2D

    stats = descriptives.set_index(["measure", "group", *design.factors])
    first = friedman_across(cfg, design).factor
    others, combos = _inner(design, first)
    markers = _combo_markers(design, others, combos)
    level_colours = _level_colours(design, first)
    n_panels = len(design.groups)
    fig, axes = style.new_figure(figures_cfg, "double", 90.0, ncols=n_panels, sharex=True, sharey=True)
    axes = axes[0]
    last = len(combos) - 1
    for ax, group in zip(axes, design.groups):
        in_stats = _stats_group(design, group)
        ax.axhline(0, color="#777777", linewidth=0.6, zorder=1)
        ax.axvline(0, color="#777777", linewidth=0.6, zorder=1)
        for level in design.within[first]:
            for i, combo in enumerate(combos):
                condition = _condition(design, first, level, others, combo)
                use = stats.loc[("usefulness", in_stats, *condition)]
                sat = stats.loc[("satisfaction", in_stats, *condition)]
                if not (np.isfinite(use["median"]) and np.isfinite(sat["median"])):
                    continue
                colour = level_colours[level]
                ax.errorbar(
                    use["median"], sat["median"],
                    xerr=[[use["median"] - use["q1"]], [use["q3"] - use["median"]]],
                    yerr=[[sat["median"] - sat["q1"]], [sat["q3"] - sat["median"]]],
                    color=colour, elinewidth=0.9, capsize=2, alpha=0.8, zorder=2,
                    marker=markers[i], markersize=6.5,
                    markerfacecolor=colour if i == last else "white", markeredgecolor=colour,
                    markeredgewidth=1.3, linestyle="none",
                )
        ax.set_xlim(-2.1, 2.1)
        ax.set_ylim(-2.1, 2.1)
        ax.set_xticks(np.arange(-2, 2.5, 1))
        ax.set_yticks(np.arange(-2, 2.5, 1))
        ax.set_aspect("equal")
        n_cells = stats.loc[(["usefulness", "satisfaction"], in_stats), "n"]
        n_text = f"n = {n_cells.min()}" if n_cells.min() == n_cells.max() else f"n = {n_cells.min()}-{n_cells.max()}"
        ax.set_title(f"{_group_subtitle(scored, group, expected)}\n{n_text} per scale and condition")
        ax.set_xlabel("Usefulness [-2 .. 2]")
    axes[0].set_ylabel("Satisfaction [-2 .. 2]")
    level_handles = [Line2D([], [], color=level_colours[level], marker="o", linestyle="", label=_level_label(design, first, level))
                     for level in design.within[first]]
    combo_handles = [Line2D([], [], color="black", marker=markers[i], linestyle="",
                            markerfacecolor="black" if i == last else "white", label=_combo_label(others, combo))
                     for i, combo in enumerate(combos)] if others else []
    legend_title = " / ".join([first, *others])
    fig.legend(handles=level_handles + combo_handles, loc="outside right center", frameon=False, title=legend_title)
    if not style.journal(figures_cfg):
        note = _incomplete_note(scored, design, expected)
        fig.suptitle("Van der Laan acceptance: median and IQR per condition (real questionnaire data)"
                     + (f"\n{note}" if note else ""))
    return fig
