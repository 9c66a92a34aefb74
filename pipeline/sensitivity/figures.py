"""The sensitivity figure: per reading, how far each headline quantity moves."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

#: Relative changes at or above this are drawn in the darkest colour [%].
COLOUR_CAP_PCT = 100.0


def family(quantity: str, subset: str) -> str:
    """The row of the figure a table row belongs to: its quantity, with its measure or label.

    >>> family("anova_F", "measure=conflict_time_pct, direction=left, phase=curve, effect=hcr")
    'anova_F hcr: conflict_time_pct'
    >>> family("label_share", "label=R3L5")
    'label_share R3L5'
    """
    parts = dict(p.split("=", 1) for p in subset.split(", ") if "=" in p)
    if quantity.startswith("label_"):
        return f"{quantity} {parts.get('label', '')}"
    if quantity.startswith("anova_"):
        return f"{quantity} {parts.get('effect', '')}: {parts.get('measure', '')}"
    if "measure" in parts:
        return f"{quantity}: {parts['measure']}"
    return quantity


#: Order of the figure's rows: the class quantities, then per measure the condition quantities.
QUANTITY_ORDER = ("label_share", "label_count", "class_share", "consistency", "condition_mean", "gain_change",
                  "anova_F", "anova_p")


def family_order(name: str) -> tuple:
    quantity = name.split(" ", 1)[0].rstrip(":")
    rank = QUANTITY_ORDER.index(quantity) if quantity in QUANTITY_ORDER else len(QUANTITY_ORDER)
    measure = name.rsplit(": ", 1)[-1] if ": " in name else ""
    return (rank >= QUANTITY_ORDER.index("condition_mean"), measure, rank, name)


def with_families(table: pd.DataFrame) -> pd.DataFrame:
    """The rows of the alternative readings, with their :func:`family`."""
    data = table[table["reading"] != "default"]
    return data.assign(family=[family(q, s) for q, s in zip(data["quantity"], data["subset"])])


def family_summary(table: pd.DataFrame, alpha: float = 0.05) -> pd.DataFrame:
    """Per reading x family: ``score`` (colour, 0..100) and ``text`` (cell label).

    For every family but ``anova_p``: the row of largest |change_pct| (a change from a default
    of 0 counts as :data:`COLOUR_CAP_PCT`); score = min(|change_pct|, cap), text = its signed
    change_pct in %. For ``anova_p``: the number of subsets whose significance (p < alpha)
    differs from the default's; score = 100 x that share, text = the count (``0 flips``).
    """
    rows = []
    data = with_families(table)
    for (reading, fam), part in data.groupby(["reading", "family"], sort=False):
        if fam.startswith("anova_p"):
            flips = int(((part["value"] < alpha) != (part["default_value"] < alpha)).sum())
            rows.append((reading, fam, 100.0 * flips / len(part), f"{flips} flip{'s' if flips != 1 else ''}"))
            continue
        pct = part["change_pct"].where(part["change_pct"].notna() | (part["change"] == 0), COLOUR_CAP_PCT)
        pct = pct.fillna(0.0)
        i = pct.abs().idxmax()
        value = float(pct[i])
        from_zero = bool(np.isnan(part.loc[i, "change_pct"]))
        text = "from 0" if from_zero else ("0" if value == 0 else f"{value:+.0f} %" if abs(value) >= 1 else f"{value:+.1f} %")
        rows.append((reading, fam, min(abs(value), COLOUR_CAP_PCT), text))
    return pd.DataFrame(rows, columns=["reading", "family", "score", "text"])


def sensitivity_figure(table: pd.DataFrame, alpha: float, synthetic: bool, cfg: Any = None):
    """Heat map: rows = headline quantity families, columns = readings; colour = the largest
    relative change (capped at 100 %), text = that change (ANOVA p: significance flips)."""
    from pipeline.figures import style

    summary = family_summary(table, alpha)
    if summary.empty:
        return None
    readings = list(pd.unique(summary["reading"]))
    families = sorted(pd.unique(with_families(table)["family"]), key=family_order)
    grid = np.full((len(families), len(readings)), np.nan)
    texts = [["" for _ in readings] for _ in families]
    for r in summary.itertuples():
        i, j = families.index(r.family), readings.index(r.reading)
        grid[i, j] = r.score
        texts[i][j] = r.text
    height = 40 + 5.2 * len(families)
    fig, axes = style.new_figure(cfg, "double", height)
    ax = axes[0, 0]
    ax.grid(False)
    import matplotlib

    cmap = matplotlib.colormaps["Oranges"].with_extremes(bad="#EEEEEE")
    image = ax.imshow(np.ma.masked_invalid(grid), cmap=cmap, vmin=0, vmax=COLOUR_CAP_PCT, aspect="auto")
    for i in range(len(families)):
        for j in range(len(readings)):
            label = texts[i][j] if texts[i][j] else "-"
            dark = np.isfinite(grid[i, j]) and grid[i, j] > 60
            ax.text(j, i, label, ha="center", va="center", fontsize=style.MIN_FONT_PT,
                    color="white" if dark else "black")
    ax.set_xticks(range(len(readings)), [r.split(".", 1)[-1] for r in readings], rotation=40, ha="right",
                  rotation_mode="anchor")
    ax.set_yticks(range(len(families)), families)
    ax.tick_params(length=0)
    for spine in ax.spines.values():
        spine.set_visible(False)
    style.labelled_colorbar(fig, image, ax, "largest |relative change| [%] (capped)")
    style.finish(fig, cfg, "Headline quantities under each alternative reading (one option changed)", synthetic)
    return fig


def write_figures(table: pd.DataFrame, out_dir: str | Path, alpha: float, synthetic: bool, cfg: Any = None,
                  force: bool = False) -> list[Path]:
    """``out_dir/sensitivity[_synthetic].png`` (kept while its data are unchanged)."""
    from pipeline.figures.render import FigureJob, render_figures
    from pipeline.figures.style import figure_stem

    job = FigureJob(figure_stem("sensitivity", synthetic), sensitivity_figure, (table, alpha, synthetic, cfg))
    return render_figures([job], out_dir, "sensitivity", force=force, workers=1, cfg=cfg)
