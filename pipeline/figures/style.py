"""One look for every figure of the pipeline, sized for print.

Every figure is drawn at a journal's column width (``figures.width_mm``: single or double
column) with fonts of at least :data:`MIN_FONT_PT` at that width, so a figure placed in a paper
at its declared width is never scaled down. Colours are fixed per level, in the order of the
design (``params.design``), so that a condition has the same colour in every figure of a paper;
the second within factor differs by marker and line style. Colour-blind-safe (Okabe-Ito).
A factor is labelled by its role (``design.roles``: the reference trajectory "HCR", the
feedforward gain "K$_{LoHS}$"), else by its name made readable (:func:`factor_label`).

``figures.journal: true`` drops figure titles and stamps (:func:`finish`): the caption then says
what the title said, and a figure of synthetic data keeps ``synthetic`` in its file name
(:func:`figure_stem`). Use the helpers from any stage::

    from pipeline.figures import style
    fig, axes = style.new_figure(cfg, "single", 60, nrows=1, ncols=2)
    ...
    style.finish(fig, cfg, "Title of the figure", synthetic=True)
    stem = style.figure_stem("my_figure", synthetic=True)   # 'my_figure_synthetic'

Importing this module does not import matplotlib (analyses read its level orders); the first
figure does.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from typing import Any

MM_PER_INCH = 25.4
#: Smallest font of any text of a figure at its declared width [pt].
MIN_FONT_PT = 7.0

# Okabe & Ito (2008) colour-blind-safe palette, in the order levels are given them.
PALETTE = ["#0072B2", "#E69F00", "#009E73", "#CC79A7", "#D55E00", "#56B4E9", "#F0E442", "#000000"]
GROUP_PALETTE = ["#56B4E9", "#D55E00", "#009E73", "#CC79A7", "#0072B2", "#E69F00", "#F0E442", "#000000"]
MARKERS = ["o", "s", "^", "D", "v", "P", "X", "*"]
LINESTYLES = ["--", "-", ":", "-."]

#: The roles of design.roles.
ROLES = ("reference", "gain")

# The thesis's levels (the default design): kept for figures that have no design yet.
HCR_ORDER = ["R4L4", "R3L5", "R2L1", "Personalised"]
HCR_LABEL = {"R4L4": "R4L4 (centreline)", "R3L5": "R3L5", "R2L1": "R2L1", "Personalised": "Personalised"}
HCR_COLOR = {"R4L4": "#0072B2", "R3L5": "#E69F00", "R2L1": "#009E73", "Personalised": "#CC79A7"}
FF_ORDER = [0.5, 0.92]
FF_MARKER = {0.5: "o", 0.92: "s"}
FF_LINESTYLE = {0.5: "--", 0.92: "-"}
GROUP_ORDER = ["curve_cutters", "R3L5"]
GROUP_LABEL = {"curve_cutters": "Curve cutters", "R3L5": "R3L5", "all": "All"}
GROUP_COLOR = {"curve_cutters": "#D55E00", "R3L5": "#56B4E9", "all": "#444444"}
DIRECTION_COLOR = {"left": "#332288", "right": "#AA4499"}
#: Signals of a time-series figure.
SIGNAL_COLOR = {
    "torque_driver": "#D55E00",
    "torque_hsc": "#0072B2",
    "torque_fb": "#009E73",
    "torque_ff": "#CC79A7",
    "torque_wheel": "#000000",
    "lateral": "#000000",
    "curvature": "#999999",
}
#: Shading of conflict behind the torque lines: low alpha so that no signal is hidden.
CONFLICT_COLOR = "#B00000"
CONFLICT_ALPHA = 0.18

SYNTHETIC_TAG = "SYNTHETIC DATA"
SYNTHETIC_SUFFIX = "_synthetic"

_RC = {
    "figure.dpi": 100,
    "savefig.dpi": 200,
    "font.size": 8,
    "axes.titlesize": 8,
    "axes.labelsize": 8,
    "legend.fontsize": 7,
    "legend.title_fontsize": 7,
    "xtick.labelsize": 7,
    "ytick.labelsize": 7,
    "figure.titlesize": 9,
    "axes.linewidth": 0.6,
    "lines.linewidth": 1.0,
    "xtick.major.width": 0.6,
    "ytick.major.width": 0.6,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "grid.linewidth": 0.5,
    "legend.frameon": False,
    "pdf.fonttype": 42,
    "ps.fonttype": 42,
    "svg.fonttype": "none",
}


def apply() -> None:
    """Matplotlib defaults for print figures (call before creating a figure)."""
    import matplotlib

    matplotlib.use("Agg")  # figures are files; never needs a display
    import matplotlib.pyplot as plt

    plt.rcParams.update(_RC)


def _figures_config(cfg: Any):
    if cfg is None:
        from pipeline.figures.config import Config

        return Config()
    return cfg


def width_inches(cfg: Any, width: str = "single") -> float:
    """The declared ``single`` or ``double`` column width of ``cfg`` (``figures`` section) [in]."""
    cfg = _figures_config(cfg)
    if width not in ("single", "double"):
        raise ValueError(f"width must be 'single' or 'double', not {width!r}")
    return getattr(cfg.width_mm, width) / MM_PER_INCH


def new_figure(cfg: Any, width: str = "single", height_mm: float = 60.0, *, nrows: int = 1, ncols: int = 1,
               constrained: bool = True, **subplots: Any):
    """A figure of the declared column ``width`` and ``height_mm`` with its axes (always 2-D).

    ``constrained`` lays out with matplotlib's constrained layout, which keeps the figure's size
    (``bbox_inches="tight"`` would change it, and with it the printed font size).
    """
    import matplotlib.pyplot as plt

    apply()
    cfg = _figures_config(cfg)
    size = (width_inches(cfg, width), height_mm / MM_PER_INCH)
    fig, axes = plt.subplots(nrows, ncols, figsize=size, squeeze=False, layout="constrained" if constrained else None,
                             **subplots)
    return fig, axes


def finish(fig, cfg: Any, title: str | None, synthetic: bool) -> None:
    """Title and synthetic stamp of a figure, both dropped in journal mode (``figures.journal``)."""
    cfg = _figures_config(cfg)
    if cfg.journal:
        return
    if title:
        fig.suptitle(synthetic_title(title, synthetic))
    mark_synthetic(fig, synthetic)


def journal(cfg: Any) -> bool:
    """Whether the ``figures`` section asks for journal mode (no titles, no stamps)."""
    return bool(_figures_config(cfg).journal)


def figure_stem(name: str, synthetic: bool) -> str:
    """File stem of a figure: ``name``, with ``_synthetic`` when it shows synthetic data."""
    return f"{name}{SYNTHETIC_SUFFIX}" if synthetic and not name.endswith(SYNTHETIC_SUFFIX) else name


def base_stem(stem: str) -> str:
    """``stem`` without the synthetic suffix (to look up a caption)."""
    return stem.removesuffix(SYNTHETIC_SUFFIX)


def caption(text: str, synthetic: bool) -> str:
    """A caption that says so when the figure shows synthetic data (the stamp's place in journal mode)."""
    return f"{SYNTHETIC_TAG}. {text}" if synthetic else text


def synthetic_title(text: str, synthetic: bool) -> str:
    """A figure title that says so when the figure shows synthetic data."""
    return f"{text} (synthetic data)" if synthetic else text


def mark_synthetic(fig, synthetic: bool) -> None:
    """Stamp a figure made from synthetic data, so it cannot be mistaken for real results."""
    if synthetic:
        engine = fig.get_layout_engine()
        if engine is not None and type(engine).__name__ == "ConstrainedLayoutEngine":
            # a strip of its own at the bottom, so the stamp never overlaps an axis label
            strip = 3.2 / MM_PER_INCH / fig.get_size_inches()[1]
            engine.set(rect=(0, strip, 1, 1 - strip))
        fig.text(0.995, 0.002, SYNTHETIC_TAG, ha="right", va="bottom", fontsize=MIN_FONT_PT, color="#B00000", alpha=0.8)


def fit_layout(fig, cfg: Any, synthetic: bool, legend=None, *, legend_side: str = "bottom") -> None:
    """Lay out a figure made with ``new_figure(..., constrained=False)`` once, after its title and stamp (:func:`finish`).

    One pass of matplotlib's tight layout (:meth:`matplotlib.figure.Figure.tight_layout`:
    axes, tick labels, axis labels, titles and the figure title kept apart), with room kept for
    a figure ``legend`` (placed at the ``legend_side``, ``"bottom"`` or ``"right"``, measured)
    and the synthetic stamp's strip at the bottom. The constrained layout engine instead lays
    the figure out at every draw, and a saved figure is drawn twice: for a 2 x 2 interaction
    figure that was 0.5 of its 1.2 s; with this pass (and one draw) it takes ~0.8 s in all.
    """
    width, height = fig.get_size_inches()
    stamp = 3.2 / MM_PER_INCH / height if synthetic and not journal(cfg) else 0.0
    rect = [0.0, stamp, 1.0, 1.0]
    if legend is not None:
        box = legend.get_window_extent(fig.canvas.get_renderer()).transformed(fig.dpi_scale_trans.inverted())
        pad = 0.03  # [in]
        if legend_side == "bottom":
            legend.set_loc("lower center")
            legend.set_bbox_to_anchor((0.5, stamp), transform=fig.transFigure)
            rect[1] = stamp + (box.height + pad) / height
        elif legend_side == "right":
            legend.set_loc("center right")
            legend.set_bbox_to_anchor((1.0, 0.5), transform=fig.transFigure)
            rect[2] = 1.0 - (box.width + pad) / width
        else:
            raise ValueError(f"legend_side must be 'bottom' or 'right', not {legend_side!r}")
    fig.tight_layout(rect=tuple(rect))
    # tight_layout leaves a placeholder layout engine behind, for which savefig draws the
    # figure once more before drawing it (a layout pass that does nothing): none at all
    fig.set_layout_engine(None)


# -- levels of the design ----------------------------------------------------------------------
def ordered_levels(values, order: Sequence | None = None) -> list:
    """The distinct ``values`` in the order of ``order`` (design levels, compared as
    :func:`pipeline.experiment.same_level`), then any value not in ``order`` as first seen.
    Returned values are those of ``values`` (so they select rows)."""
    import pandas as pd

    from pipeline.experiment import same_level

    present = list(pd.unique(pd.Series(list(values)).dropna()))
    ordered = []
    for level in order or []:
        ordered += [v for v in present if same_level(v, level) and v not in ordered]
    return ordered + [v for v in present if v not in ordered]


def level_label(value) -> str:
    """A level as text in a figure: 0.5 -> '0.5', 'curve_cutters' -> 'curve cutters'."""
    if isinstance(value, float):
        return f"{value:g}"
    return str(value).replace("_", " ")


def level_colors(levels: Sequence, palette: Sequence[str] = PALETTE) -> dict:
    """One palette colour per level, by position."""
    return {level: palette[i % len(palette)] for i, level in enumerate(levels)}


def level_markers(levels: Sequence) -> dict:
    return {level: MARKERS[i % len(MARKERS)] for i, level in enumerate(levels)}


def level_linestyles(levels: Sequence) -> dict:
    """Line style per level; with two levels the first is dashed, the second solid (as the thesis's FF)."""
    return {level: LINESTYLES[i % len(LINESTYLES)] for i, level in enumerate(levels)}


def role_of(factor: str, design=None) -> str | None:
    """The role (``"reference"`` or ``"gain"``) that ``design.roles`` gives ``factor``, or None."""
    roles = getattr(design, "roles", None)
    for role in ROLES:
        if roles is not None and getattr(roles, role, None) == factor:
            return role
    return None


def factor_label(factor: str, design=None, cfg=None) -> str:
    """Axis or legend text of a within factor: the lab's label for it, else its name made readable.

    Parameters
    ----------
    factor : str
        A factor of ``design.within`` (or ``"group"``).
    design : DesignConfig, optional
        The experiment's design (``params.design``; kept for callers that pass it).
    cfg : figures Config, optional
        ``params.figures``: its ``factor_labels`` maps a factor to its label (the demo's
        ``{hcr: HCR, ff: 'K$_{LoHS}$'}``); a factor not listed, or no cfg, is its name with
        spaces for underscores.

    Returns
    -------
    str
        E.g. ``factor_label("ff", cfg=demo_figures)`` -> ``'K$_{LoHS}$'``; ``factor_label("visual_field")`` -> ``'visual field'``.
    """
    if factor == "group":
        return "group"
    labels = getattr(cfg, "factor_labels", None) or {}
    return labels.get(factor, factor.replace("_", " "))


def factor_level_label(factor: str, value, design=None) -> str:
    """A level of ``factor`` as text in a figure: class levels of the reference factor say what they are.

    ``R4L4`` of the reference factor is ``R4L4 (centreline)`` (class 4 both ways is the
    centreline, :data:`HCR_LABEL`); every other level is :func:`level_label`.
    """
    if role_of(factor, design) == "reference" and str(value) in HCR_LABEL:
        return HCR_LABEL[str(value)]
    return level_label(value)


def factor_colors(factor: str, design, levels: Sequence | None = None, palette: Sequence[str] = PALETTE) -> dict:
    """One colour per level of ``factor``, the same in every figure.

    Parameters
    ----------
    factor : str
        A factor of ``design.within``.
    design : DesignConfig
        The experiment's design: the levels' order.
    levels : sequence, optional
        The values to colour (as they appear in a table, e.g. numbers); default the declared levels.
    palette : sequence of str
        Colours by level position.

    Returns
    -------
    dict
        value -> colour. Where every level is a class label of :data:`HCR_COLOR` (the thesis's
        class-average references), those fixed colours; else the palette by the level's position
        in ``design.within`` (a value not declared after them).
    """
    from pipeline.experiment import level_text

    declared = [level_text(v) for v in design.within[factor]]
    values = list(levels) if levels is not None else list(design.within[factor])
    if all(level in HCR_COLOR for level in declared):
        fixed = {level: HCR_COLOR[level] for level in declared}
    else:
        fixed = level_colors(declared, palette)
    # a value the design does not declare gets the colours no declared level has, then any
    extra = itertools.cycle([*palette[len(declared):], *palette[:len(declared)]])
    out = {}
    for value in values:
        text = level_text(value)
        out[value] = fixed.get(text) or next(extra)
    return out


def condition_label(condition: dict, design=None, cfg=None) -> str:
    """A haptic condition as legend text: each factor's label and level, in factor order.

    ``condition_label({"hcr": "R4L4", "ff": 0.92}, demo_design, demo_figures)`` ->
    ``'R4L4 (centreline), K$_{LoHS}$=0.92'`` (the reference factor's level alone, the others
    as ``label=level``; labels by :func:`factor_label`).
    """
    parts = []
    for factor, value in condition.items():
        if role_of(factor, design) == "reference":
            parts.append(factor_level_label(factor, value, design))
        else:
            parts.append(f"{factor_label(factor, design, cfg)}={level_label(value)}")
    return ", ".join(parts)


# -- axes helpers ------------------------------------------------------------------------------
def integer_ticks(ax, axis: str = "y") -> None:
    """Integer tick positions on a count axis (no fractional drivers)."""
    from matplotlib.ticker import MaxNLocator

    target = ax.yaxis if axis == "y" else ax.xaxis
    target.set_major_locator(MaxNLocator(integer=True))


def labelled_colorbar(fig, mappable, ax, label: str, *, integer: bool = False, **kw: Any):
    """A colour bar with its quantity and unit; integer ticks for counts."""
    from matplotlib.ticker import MaxNLocator

    bar = fig.colorbar(mappable, ax=ax, **kw)
    bar.ax.grid(False)  # a colour bar in an axes of its own (``cax``) would take the style's grid
    bar.set_label(label)
    if integer:
        bar.locator = MaxNLocator(integer=True)
        bar.update_ticks()
    return bar


def significance_mark(p: float) -> str:
    """``**`` p < .01, ``*`` p < .05, empty otherwise (the marks of the report's ANOVA tables)."""
    return "**" if p < 0.01 else "*" if p < 0.05 else ""
