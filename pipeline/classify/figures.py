"""Figures of the classification (METHOD.md section 9): heat map, consistency, reclassification.

Each function takes the tables of :mod:`pipeline.classify.drivers`, the ``figures`` section
(``cfg``: width, journal mode) and, where groups appear, the design, and returns a matplotlib
figure drawn at print width; :func:`write_figures` saves them (``figures.formats``). Counts
have integer ticks and labelled colour scales.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from pipeline.figures import style

CLASSES = np.arange(1, 8)


def _count_matrix(rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    mat = np.zeros((CLASSES.size, CLASSES.size), dtype=int)
    ok = (rows >= 1) & (rows <= 7) & (cols >= 1) & (cols <= 7)
    np.add.at(mat, (rows[ok] - 1, cols[ok] - 1), 1)
    return mat


def _matrix_axes(ax, mat: np.ndarray, xlabel: str, ylabel: str, vmax: int | None = None, labels: bool = True,
                 ticks: bool = True):
    """A 7 x 7 count matrix with its counts written in; returns the image (for a colour bar).

    ``ticks=False`` leaves the ticks alone: panels sharing their axes get them from the first
    (setting them on each of n shared panels would update all n each time)."""
    vmax = max(int(mat.max()) if vmax is None else int(vmax), 1)
    im = ax.imshow(mat, cmap="Blues", origin="lower", vmin=0, vmax=vmax)
    for (i, j), n in np.ndenumerate(mat):
        if n:
            ax.text(j, i, str(n), ha="center", va="center", fontsize=style.MIN_FONT_PT,
                    color="white" if n > 0.6 * vmax else "black")
    if ticks:
        ax.set_xticks(range(7), CLASSES if labels else [])
        ax.set_yticks(range(7), CLASSES)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(False)
    return im


def classification_heatmap(labels: pd.DataFrame, synthetic: bool = False, cfg: Any = None):
    """Drivers per (right class, left class) of their day-1 dominant classes, with counts."""
    mat = _count_matrix(labels["right_class"].to_numpy(int), labels["left_class"].to_numpy(int))
    fig, axes = style.new_figure(cfg, "single", 80)
    ax = axes[0, 0]
    im = _matrix_axes(ax, mat, "left-curve class [-]", "right-curve class [-]")
    style.labelled_colorbar(fig, im, ax, "drivers [-]", integer=True, shrink=0.85)
    unclassified = int(((labels["right_class"] == 0) | (labels["left_class"] == 0)).sum())
    note = f"; {unclassified} without a class not shown" if unclassified else ""
    style.finish(fig, cfg, f"Day-1 classes of {len(labels)} drivers{note}", synthetic)
    return fig


def consistency_figure(classes: pd.DataFrame, synthetic: bool = False, cfg: Any = None):
    """Distribution of consistency (share of curves in the dominant class) per direction."""
    classes = classes[classes["dominant_class"] != 0]
    fig, axes = style.new_figure(cfg, "single", 62)
    ax = axes[0, 0]
    n_max = int(classes["n_curves"].max()) if len(classes) else 12
    edges = (np.arange(n_max + 2) - 0.5) / max(n_max, 1)  # one bin per possible share k / n_max
    width = 0.4 / max(n_max, 1)
    centres = (edges[:-1] + edges[1:]) / 2
    for k, direction in enumerate(["left", "right"]):
        vals = classes.loc[classes["direction"] == direction, "consistency"].to_numpy(float)
        counts, _ = np.histogram(vals, edges)
        ax.bar(centres + (k - 0.5) * width, counts, width=width, color=style.DIRECTION_COLOR[direction],
               label=f"{direction} curves (median {np.median(vals):.2f})" if vals.size else f"{direction} curves")
    ax.set_xlim(-0.5 / max(n_max, 1), 1 + 0.5 / max(n_max, 1))
    ax.set_xlabel("consistency: share of curves in the dominant class [-]")
    ax.set_ylabel("drivers [-]")
    style.integer_ticks(ax, "y")
    ax.legend(loc="best")
    style.finish(fig, cfg, "Consistency of the day-1 class", synthetic)
    return fig


def figure_factor(design: Any) -> str:
    """The factor with one reclassification figure per level: the reference role
    (``design.roles.reference``), else the first within factor."""
    return design.reference_factor or design.factors[0]


def reclassification_figure(by_driver: pd.DataFrame, level: Any, synthetic: bool = False, cfg: Any = None,
                            design: Any = None):
    """Day-1 class -> day-2 class under one level of the figure's factor (:func:`figure_factor`,
    the reference trajectory): a count matrix per group, direction and condition of the other factors.

    Rows = curve direction; columns = group x each combination of the other within factors'
    levels (e.g. the FF gains; groups in design order, each headed by its name), so the groups
    are told apart by panel. Each panel's title: group, each other factor's level, drivers kept. One colour
    scale for all panels, with a labelled colour bar (drivers). Double column width; the
    height fits the square panels (at most 108 mm). Tick labels on the outer panels only.

    Laid out by :func:`_panel_grid` (margins computed once from the font sizes and the
    measured titles) instead of constrained layout, which measured every panel's decorations
    twice per draw: 1.7 of the figure's 2.1 s with 12 panels.
    """
    import itertools

    from pipeline.experiment import DesignConfig, same_level

    design = design if design is not None else DesignConfig()
    factor = figure_factor(design)
    others = [f for f in design.factors if f != factor]
    part = by_driver[by_driver[factor].map(lambda v: same_level(v, level))]
    present = {f: style.ordered_levels(part[f], design.within[f]) for f in others} if len(part) else {}
    combos = list(itertools.product(*[present.get(f) or list(design.within[f]) for f in others]))
    groups = style.ordered_levels(part["group"], design.groups) if "group" in part and len(part) else ["all"]
    cells = [(g, combo) for g in groups for combo in combos]
    directions = ["left", "right"]
    mats = {}
    for direction in directions:
        for g, combo in cells:
            sel = (part["direction"] == direction) & ((part["group"] == g) if g != "all" else True)
            for f, v in zip(others, combo):
                sel &= part[f].map(lambda x, v=v: same_level(x, v))
            cell = part[sel]
            mats[(direction, g, combo)] = (_count_matrix(cell["day1_class"].to_numpy(int), cell["day2_class"].to_numpy(int)),
                                           int(cell["kept"].sum()), len(cell))
    vmax = max([int(m.max()) for m, _, _ in mats.values()] + [1])
    titles = {}
    for direction in directions:
        for g, combo in cells:
            _, kept, n = mats[(direction, g, combo)]
            # a line per factor: a title as narrow as its panel, however many factors
            condition = [f"{style.factor_label(f, design, cfg)}={style.level_label(v)}" for f, v in zip(others, combo)]
            lines = [style.GROUP_LABEL.get(g, style.level_label(g)), *condition, f"{kept}/{n} kept"]
            titles[(direction, g, combo)] = "\n".join(lines)
    journal = style.journal(cfg)
    fig, axes, cax = _panel_grid(cfg, len(directions), len(cells), list(titles.values()),
                                 top_in=0.0 if journal else 0.3, bottom_in=_STAMP_IN if synthetic and not journal else 0.0)
    colour = style.level_colors(groups, style.GROUP_PALETTE)
    im = None
    for i, direction in enumerate(directions):
        for j, (g, combo) in enumerate(cells):
            mat, kept, n = mats[(direction, g, combo)]
            ax = axes[i, j]
            im = _matrix_axes(ax, mat, "day-2 class [-]" if i == len(directions) - 1 else "",
                              f"{direction}: day-1 class [-]" if j == 0 else "", vmax=vmax, ticks=i == j == 0)
            ax.plot([-0.5, 6.5], [-0.5, 6.5], color="#999999", lw=0.6, ls=":")
            # at the axes' top, as matplotlib would place it (no ticks on top); given, it is not searched for
            ax.set_title(titles[(direction, g, combo)], y=1.0)
            for side in ("top", "right", "bottom", "left"):
                # the group's colour frames its panels: groups told apart at a glance, too
                ax.spines[side].set_visible(True)
                ax.spines[side].set_color(colour[g])
                ax.spines[side].set_linewidth(1.2)
    if im is not None:
        style.labelled_colorbar(fig, im, None, "drivers [-]", integer=True, cax=cax)
    style.finish(fig, cfg, f"Reclassification day 1 -> day 2 with {style.factor_label(factor, design, cfg)} {style.level_label(level)}", synthetic)
    return fig


#: Height of the synthetic stamp's strip at the bottom of a figure [in] (as :func:`pipeline.figures.style.mark_synthetic`).
_STAMP_IN = 3.2 / style.MM_PER_INCH


def _panel_grid(cfg: Any, nrows: int, ncols: int, titles: list[str], *, top_in: float, bottom_in: float,
                max_height_mm: float = 108.0):
    """A double-column figure of ``nrows`` x ``ncols`` square count-matrix panels (shared axes)
    and a colour bar beside them, laid out once: returns (figure, 2-D axes, colour bar axes).

    Margins come from the style's font sizes (single-digit class ticks, one-line axis labels)
    and the widest / tallest of ``titles`` (measured), so no title touches its neighbour's and
    no label an axis. ``top_in`` is kept free for the figure title, ``bottom_in`` for the stamp.
    The figure's height fits the square panels, at most ``max_height_mm``.
    """
    import matplotlib.pyplot as plt
    from matplotlib.text import Text

    style.apply()
    rc = plt.rcParams
    width = style.width_inches(cfg, "double")
    fig = plt.figure(figsize=(width, max_height_mm / style.MM_PER_INCH))
    renderer = fig.canvas.get_renderer()
    probe = Text(0, 0, "", fontsize=rc["axes.titlesize"], figure=fig)
    title_w = title_h = 0.0
    for text in dict.fromkeys(titles):
        probe.set_text(text)
        box = probe.get_window_extent(renderer)
        title_w, title_h = max(title_w, box.width / fig.dpi), max(title_h, box.height / fig.dpi)
    pt = 1 / 72
    tick = (rc["xtick.major.size"] + rc["xtick.major.pad"]) * pt
    label = (rc["axes.labelpad"] + 1.25 * rc["axes.labelsize"]) * pt  # one line of axis label
    digits = 1.4 * rc["xtick.labelsize"] * pt  # a tick label of one or two digits
    left = 0.04 + label + digits + tick
    bottom = bottom_in + 0.04 + label + 1.25 * rc["xtick.labelsize"] * pt + tick
    bar_w, bar_gap = 0.1, 0.18
    right = 0.04 + label + 2 * digits + tick + bar_w + bar_gap
    head = title_h + rc["axes.titlepad"] * pt + 0.03  # a panel's title above it
    top = top_in + head
    min_gap = 0.08
    avail_w = width - left - right
    # the panel pitch must hold the widest title; else the gaps grow and the panels shrink
    gap = max(min_gap, ncols * (title_w + 0.06) - avail_w)
    side = (avail_w - (ncols - 1) * gap) / ncols
    side_h = (max_height_mm / style.MM_PER_INCH - top - bottom - (nrows - 1) * (head + tick)) / nrows
    if side_h < side:  # height-limited: narrower panels, the spare width in the gaps
        side = side_h
    side = max(side, 0.3)  # titles too wide for so many panels: the panels keep a readable size
    gap = (avail_w - ncols * side) / (ncols - 1) if ncols > 1 else 0.0
    row_gap = head + tick  # the titles of a row below the tick marks of the row above
    height = top + bottom + nrows * side + (nrows - 1) * row_gap
    fig.set_size_inches(width, height)
    grid_right = left + ncols * side + (ncols - 1) * gap
    axes = fig.subplots(nrows, ncols, sharex=True, sharey=True, squeeze=False, gridspec_kw=dict(
        left=left / width, right=grid_right / width, bottom=bottom / height, top=1 - top / height,
        wspace=gap / side, hspace=row_gap / side))
    cax = fig.add_axes(((grid_right + bar_gap) / width, bottom / height, bar_w / width, (height - top - bottom) / height))
    return fig, axes, cax


def write_figures(tables: dict[str, pd.DataFrame], out_dir: str | Path, synthetic: bool, force: bool = False,
                  cfg: Any = None, design: Any = None) -> list[Path]:
    """Save every classification figure into ``out_dir``; returns the files written.

    ``cfg`` is the ``figures`` section (formats, widths, journal mode), ``design`` orders the
    groups and names the factors (one reclassification figure per level of
    :func:`figure_factor`, ``reclassification_<level>``); stems end in ``_synthetic`` for
    synthetic data. Figures whose data are unchanged since they were written are kept
    (``force`` redraws them); the others are drawn in parallel
    (:func:`pipeline.figures.render.render_figures`).
    """
    from pipeline.experiment import DesignConfig, level_text
    from pipeline.figures.render import FigureJob, render_figures
    from pipeline.figures.style import figure_stem

    design = design if design is not None else DesignConfig()
    jobs = [FigureJob(figure_stem("classification_heatmap", synthetic), classification_heatmap,
                      (tables["driver_labels"], synthetic, cfg)),
            FigureJob(figure_stem("consistency", synthetic), consistency_figure, (tables["driver_classes"], synthetic, cfg))]
    by_driver = tables["reclassification_drivers"]
    factor = figure_factor(design)
    levels = sorted(by_driver[factor].dropna().unique()) if len(by_driver) and factor in by_driver else []
    for level in levels:
        # only this level's rows are drawn: keyed by them, the figure is redrawn only when they change
        part = by_driver[by_driver[factor] == level]
        jobs.append(FigureJob(figure_stem(f"reclassification_{level_text(level)}", synthetic), reclassification_figure,
                              (part, level, synthetic, cfg, design)))
    return render_figures(jobs, out_dir, "classify", force=force, cfg=cfg)
