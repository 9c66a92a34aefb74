"""Figures of the classification (METHOD.md section 9): heat map, consistency, reclassification.

Each function takes the tables of :mod:`pipeline.classify.drivers` and returns a matplotlib
figure; :func:`write_figures` saves them (PNG + PDF).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from pipeline.figures import style

CLASSES = np.arange(1, 8)


def _count_matrix(rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    mat = np.zeros((CLASSES.size, CLASSES.size), dtype=int)
    ok = (rows >= 1) & (rows <= 7) & (cols >= 1) & (cols <= 7)
    np.add.at(mat, (rows[ok] - 1, cols[ok] - 1), 1)
    return mat


def _matrix_axes(ax, mat: np.ndarray, xlabel: str, ylabel: str) -> None:
    import matplotlib.pyplot as plt

    ax.imshow(mat, cmap=plt.get_cmap("Blues"), origin="lower", vmin=0, vmax=max(int(mat.max()), 1))
    for (i, j), n in np.ndenumerate(mat):
        if n:
            ax.text(j, i, str(n), ha="center", va="center", fontsize=7,
                    color="white" if n > 0.6 * mat.max() else "black")
    ax.set_xticks(range(7), CLASSES)
    ax.set_yticks(range(7), CLASSES)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(False)


def classification_heatmap(labels: pd.DataFrame, synthetic: bool = False):
    """Drivers per (right class, left class) of their day-1 dominant classes, with counts."""
    import matplotlib.pyplot as plt

    style.apply()
    mat = _count_matrix(labels["right_class"].to_numpy(int), labels["left_class"].to_numpy(int))
    fig, ax = plt.subplots(figsize=(4.2, 3.8))
    _matrix_axes(ax, mat, "left-curve class [-]", "right-curve class [-]")
    unclassified = int(((labels["right_class"] == 0) | (labels["left_class"] == 0)).sum())
    note = f"; {unclassified} without a class not shown" if unclassified else ""
    ax.set_title(style.synthetic_title(f"Day-1 classes of {len(labels)} drivers{note}", synthetic))
    style.mark_synthetic(fig, synthetic)
    return fig


def consistency_figure(classes: pd.DataFrame, synthetic: bool = False):
    """Distribution of consistency (share of curves in the dominant class) per direction."""
    import matplotlib.pyplot as plt

    style.apply()
    classes = classes[classes["dominant_class"] != 0]
    fig, ax = plt.subplots(figsize=(5, 3.2))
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
    ax.set_title(style.synthetic_title("Consistency of the day-1 class", synthetic))
    ax.legend()
    style.mark_synthetic(fig, synthetic)
    return fig


def reclassification_figure(by_driver: pd.DataFrame, hcr: str, synthetic: bool = False):
    """Day-1 class -> day-2 class under one HCR: one count matrix per direction and FF gain."""
    import matplotlib.pyplot as plt

    style.apply()
    part = by_driver[by_driver["hcr"] == hcr]
    gains = sorted(part["ff"].astype(float).unique()) or style.FF_ORDER
    fig, axes = plt.subplots(2, len(gains), figsize=(3.3 * len(gains), 6.2), squeeze=False)
    for i, direction in enumerate(["left", "right"]):
        for j, ff in enumerate(gains):
            cell = part[(part["direction"] == direction) & (part["ff"].astype(float) == ff)]
            mat = _count_matrix(cell["day1_class"].to_numpy(int), cell["day2_class"].to_numpy(int))
            ax = axes[i, j]
            _matrix_axes(ax, mat, "day-2 class [-]", "day-1 class [-]")
            ax.plot([-0.5, 6.5], [-0.5, 6.5], color="#999999", lw=0.6, ls=":")
            kept = int(cell["kept"].sum())
            ax.set_title(f"{direction}, K$_{{LoHS}}$={ff:g}: {kept}/{len(cell)} kept", fontsize=8)
    fig.suptitle(style.synthetic_title(f"Reclassification day 1 -> day 2 with HCR {style.HCR_LABEL.get(hcr, hcr)}", synthetic))
    fig.tight_layout()
    style.mark_synthetic(fig, synthetic)
    return fig


def write_figures(tables: dict[str, pd.DataFrame], out_dir: str | Path, synthetic: bool, force: bool = False) -> list[Path]:
    """Save every classification figure into ``out_dir``; returns the files written.

    Figures whose data are unchanged since they were written are kept (``force`` redraws
    them); the others are drawn in parallel (:func:`pipeline.figures.render.render_figures`).
    """
    from pipeline.figures.render import FigureJob, render_figures

    jobs = [FigureJob("classification_heatmap", classification_heatmap, (tables["driver_labels"], synthetic)),
            FigureJob("consistency", consistency_figure, (tables["driver_classes"], synthetic))]
    by_driver = tables["reclassification_drivers"]
    for hcr in sorted(by_driver["hcr"].dropna().unique()) if len(by_driver) else []:
        # only this HCR's rows are drawn: keyed by them, the figure is redrawn only when they change
        part = by_driver[by_driver["hcr"] == hcr]
        jobs.append(FigureJob(f"reclassification_{hcr}", reclassification_figure, (part, hcr, synthetic)))
    return render_figures(jobs, out_dir, "classify", force=force)
