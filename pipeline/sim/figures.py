"""Figures of the offline simulation grid (METHOD.md section 10), sized for print.

* :func:`scenarios_figure`: every scenario as small multiples -- per K_LoHS a 3 x 3 block
  (driver tuning rows x HCR tuning columns), each cell the lateral position (driver alone, HCR,
  shared control) over the torques (driver, controller) with the conflict samples shaded
  behind the lines. One figure instead of one file per scenario.
* :func:`grid_figure`: conflict time and conflict torque as driver x HCR heat maps with
  labelled colour bars, one column per K_LoHS.

The simulation is a model, not participants: its figures are labelled synthetic (stamp and
title, or in journal mode the file name, :func:`pipeline.figures.style.figure_stem`).
"""

from __future__ import annotations

import textwrap
from typing import Any

import numpy as np
import pandas as pd

from pipeline.figures import style

TUNING_LABEL = {"centreline": "centreline", "curve_cutting": "curve cutting", "counter_curve_cutting": "counter curve cutting"}
ALONE_COLOR = "#D55E00"
HCR_COLOR = "#0072B2"


def tuning_label(name: str) -> str:
    return TUNING_LABEL.get(name, name.replace("_", " "))


def _wrap(text: str, width: int = 14) -> str:
    return "\n".join(textwrap.wrap(text, width)) or text


def conflict_mask(run: pd.DataFrame, weber_fraction: float) -> np.ndarray:
    """Per-sample thesis conflict of a grid run (the mask :func:`pipeline.sim.scenario.run_conflict` sums)."""
    from pipeline.metrics.conflict import thesis_conflict_mask

    td = run["torque_driver"].to_numpy()
    th = run["torque_hsc"].to_numpy()
    return thesis_conflict_mask(td, th, weber_fraction, window_max_hsc=float(np.max(np.abs(th))))


def _shade(ax, x: np.ndarray, mask: np.ndarray, color: str, alpha: float) -> None:
    """Shade the spans where ``mask`` holds over the full height of ``ax``, behind its lines."""
    if mask.any():
        ax.fill_between(x, 0, 1, where=mask, transform=ax.get_xaxis_transform(), color=color, alpha=alpha,
                        linewidth=0, step="mid", zorder=0)


def scenarios_figure(result: Any, weber_fraction: float, cfg: Any = None):
    """Small multiples of every scenario of the grid: lateral position and torques against time.

    Parameters
    ----------
    result : :class:`pipeline.sim.grid.GridResult` (its ``alone`` and ``shared`` runs).
    weber_fraction : ``sim.weber_fraction`` (the conflict shaded is the thesis definition the
        grid table reports).
    cfg : the ``figures`` section (width, journal mode); None = its defaults.

    Layout: one block per K_LoHS side by side; in a block, rows = driver tunings, columns =
    HCR tunings, each cell two panels sharing the time axis: lateral position on top (driver
    alone dashed, HCR dotted, shared control solid) and driver and controller torque below,
    conflict samples shaded at low alpha behind the lines. Double column width.

    The HCR columns of a block are drawn side by side in one Axes (time shifted by a column
    offset, each panel framed): a third of the Axes a grid of separate panels needs, which is
    most of the figure's drawing time.
    """
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch, Rectangle
    from matplotlib.transforms import blended_transform_factory

    shared = result.shared
    gains = sorted({k for (_, _, k) in shared})
    drivers = list(dict.fromkeys(d for (d, _, _) in shared))
    hcrs = list(dict.fromkeys(h for (_, h, _) in shared))
    first = next(iter(shared.values()))
    t_end = float(first["t"].iloc[-1])
    gap = 0.22 * t_end
    offsets = [j * (t_end + gap) for j in range(len(hcrs))]
    ticks = [float(v) for v in _nice_ticks(t_end)]
    n_rows = 2 * len(drivers)
    journal = style._figures_config(cfg).journal
    fig, axes = style.new_figure(cfg, "double", 21.0 * n_rows + (34 if not journal else 26), nrows=n_rows,
                                 ncols=len(gains), constrained=False, sharex=True)
    width_in, height_in = fig.get_size_inches()
    fig.subplots_adjust(left=0.78 / width_in, right=1 - 0.05 / width_in, bottom=0.62 / height_in,
                        top=1 - (0.95 if not journal else 0.55) / height_in, hspace=0.16, wspace=0.08)
    lat_lim = _limits([r["lateral"] for r in (*shared.values(), *result.alone.values())])
    torque_lim = _limits([r[c] for r in shared.values() for c in ("torque_driver", "torque_hsc")])
    for b, k in enumerate(gains):
        for i, drv in enumerate(drivers):
            top_ax, low_ax = axes[2 * i, b], axes[2 * i + 1, b]
            for j, hcr in enumerate(hcrs):
                run = shared[(drv, hcr, float(k))]
                alone, reference = result.alone[drv], result.alone[hcr]
                dx = offsets[j]
                t = run["t"].to_numpy() + dx
                _shade(top_ax, t, run["curvature"].to_numpy() != 0, "#999999", 0.15)
                top_ax.plot(alone["t"].to_numpy() + dx, alone["lateral"], color=ALONE_COLOR, ls="--", lw=0.8)
                top_ax.plot(reference["t"].to_numpy() + dx, reference["lateral"], color=HCR_COLOR, ls=":", lw=1.1)
                top_ax.plot(t, run["lateral"], color="#000000", lw=0.8)
                _shade(low_ax, t, conflict_mask(run, weber_fraction), style.CONFLICT_COLOR, style.CONFLICT_ALPHA)
                low_ax.plot(t, run["torque_driver"], color=style.SIGNAL_COLOR["torque_driver"], lw=0.8)
                low_ax.plot(t, run["torque_hsc"], color=style.SIGNAL_COLOR["torque_hsc"], lw=0.8)
                for ax in (top_ax, low_ax):
                    # the frame of this HCR's panel
                    ax.add_patch(Rectangle((dx, 0), t_end, 1, transform=blended_transform_factory(ax.transData, ax.transAxes),
                                           fill=False, edgecolor="#555555", linewidth=0.6, clip_on=False))
                    ax.plot([dx, dx + t_end], [0, 0], color="#BBBBBB", lw=0.5, zorder=0.5)
                if i == 0:
                    top_ax.text(dx + t_end / 2, 1.04, _wrap(f"HCR {tuning_label(hcr)}", 16), transform=top_ax.get_xaxis_transform(),
                                ha="center", va="bottom", fontsize=style.MIN_FONT_PT)
            top_ax.set_ylim(*lat_lim)
            low_ax.set_ylim(*torque_lim)
            for ax in (top_ax, low_ax):
                ax.grid(False)
                for side in ("top", "right", "bottom", "left"):
                    ax.spines[side].set_visible(False)
                ax.locator_params(axis="y", nbins=3)
                if b:
                    ax.tick_params(labelleft=False, left=False)
            if b == 0:
                top_ax.set_ylabel("lateral [m]")
                low_ax.set_ylabel("torque [Nm]")
                top_ax.annotate(_wrap(f"driver {tuning_label(drv)}", 24), xy=(0, 0), xycoords="axes fraction",
                                xytext=(-0.62 * 72, 0), textcoords="offset points", rotation=90,
                                ha="center", va="center", fontsize=style.MIN_FONT_PT)
        bottom_ax = axes[-1, b]
        bottom_ax.set_xticks([dx + v for dx in offsets for v in ticks], [f"{v:g}" for _ in offsets for v in ticks])
        bottom_ax.set_xlim(-0.02 * t_end, offsets[-1] + 1.02 * t_end)
        bottom_ax.set_xlabel("time [s]")
        head = axes[0, b].get_position()
        fig.text((head.x0 + head.x1) / 2, head.y1 + 0.36 / height_in, f"K$_{{LoHS}}$ = {k:g}", ha="center",
                 va="bottom", fontsize=8, fontweight="bold")
    for ax in axes[:-1].ravel():
        ax.tick_params(labelbottom=False, bottom=False)
    handles = [Line2D([], [], color=ALONE_COLOR, ls="--", lw=0.8, label="driver alone"),
               Line2D([], [], color=HCR_COLOR, ls=":", lw=1.1, label="HCR"),
               Line2D([], [], color="#000000", lw=0.8, label="shared control"),
               Patch(color="#999999", alpha=0.3, label="curve"),
               Line2D([], [], color=style.SIGNAL_COLOR["torque_driver"], lw=0.8, label="driver torque"),
               Line2D([], [], color=style.SIGNAL_COLOR["torque_hsc"], lw=0.8, label="controller torque"),
               Patch(color=style.CONFLICT_COLOR, alpha=style.CONFLICT_ALPHA + 0.1, label="conflict")]
    fig.legend(handles=handles, loc="lower center", ncol=len(handles), bbox_to_anchor=(0.45, 0.12 / height_in),
               handlelength=1.8, columnspacing=1.0, borderaxespad=0)
    style.finish(fig, cfg, "Offline simulation: every scenario of the grid (positive = left)", synthetic=True)
    return fig


def _nice_ticks(t_end: float) -> np.ndarray:
    """Three or four round tick positions in [0, t_end]."""
    step = next(s for s in (1, 2, 2.5, 5, 10, 20, 25, 50, 100) if t_end / s <= 3.5)
    return np.arange(0, t_end + 1e-9, step)


def _limits(series: list) -> tuple[float, float]:
    lo = min(float(np.min(s)) for s in series)
    hi = max(float(np.max(s)) for s in series)
    pad = 0.06 * (hi - lo or 1.0)
    return lo - pad, hi + pad


def grid_figure(table: pd.DataFrame, cfg: Any = None):
    """Conflict time and conflict torque as driver x HCR heat maps, one column per K_LoHS.

    Each metric has one colour scale over all gains (a labelled colour bar per row), so the
    gains compare by colour. Double column width.
    """
    gains = sorted(table["k_lohs"].unique())
    drivers = list(dict.fromkeys(table["driver"]))
    hcrs = list(dict.fromkeys(table["hcr"]))
    metrics = [("conflict_time_pct", "conflict time [%]", "Reds", "{:.1f}"),
               ("conflict_torque_nm", "conflict torque [Nm]", "Purples", "{:.2f}")]
    journal = style._figures_config(cfg).journal
    fig, axes = style.new_figure(cfg, "double", 52 * len(metrics) + 18, nrows=len(metrics), ncols=len(gains),
                                 sharex=True, sharey=True, constrained=False)
    width_in, height_in = fig.get_size_inches()
    # fixed margins: constrained layout would cost more than the drawing of this figure
    fig.subplots_adjust(left=0.95 / width_in, right=1 - 0.75 / width_in, bottom=0.62 / height_in,
                        top=1 - (0.5 if not journal else 0.25) / height_in, hspace=0.3, wspace=0.08)
    for r, (col, label, cmap, fmt) in enumerate(metrics):
        vmax = max(float(table[col].max()), 1e-9)
        for c, k in enumerate(gains):
            ax = axes[r][c]
            sub = table[table["k_lohs"] == k].pivot(index="driver", columns="hcr", values=col).reindex(index=drivers, columns=hcrs)
            values = sub.to_numpy(float)
            im = ax.imshow(values, cmap=cmap, vmin=0, vmax=vmax, aspect="auto")
            for (i, j), val in np.ndenumerate(values):
                ax.text(j, i, fmt.format(val), ha="center", va="center", color="white" if val > 0.6 * vmax else "black",
                        fontsize=style.MIN_FONT_PT)
            ax.set_xticks(range(len(hcrs)), [_wrap(tuning_label(h), 12) for h in hcrs])
            ax.set_yticks(range(len(drivers)), [_wrap(tuning_label(d), 12) for d in drivers])
            if r == len(metrics) - 1:
                ax.set_xlabel("HCR (driver-alone run of tuning)")
            if c == 0:
                ax.set_ylabel("driver tuning")
            ax.set_title(f"{label.split(' [')[0]}, K$_{{LoHS}}$ = {k:g}")
            ax.grid(False)
        style.labelled_colorbar(fig, im, list(axes[r]), label, fraction=0.04, pad=0.015, aspect=12)
    style.finish(fig, cfg, "Offline simulation grid: thesis conflict over the scenario window", synthetic=True)
    return fig


__all__ = ["scenarios_figure", "grid_figure", "conflict_mask", "tuning_label"]
