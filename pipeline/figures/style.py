"""One look for every figure of the pipeline.

Colours are fixed per reference trajectory (HCR) and per driver group so that a condition has
the same colour in every figure of a paper; feedforward gains differ by marker and line style.
Colour-blind-safe (Okabe-Ito palette).
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")  # figures are files; never needs a display
import matplotlib.pyplot as plt  # noqa: E402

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
    "lateral": "#000000",
    "curvature": "#999999",
}

SYNTHETIC_TAG = "SYNTHETIC DATA"


def condition_label(hcr: str, ff: float) -> str:
    return f"{HCR_LABEL.get(hcr, hcr)}, K$_{{LoHS}}$={ff:g}"


def apply() -> None:
    """Matplotlib defaults for publication figures (call before creating a figure)."""
    plt.rcParams.update({
        "figure.dpi": 100,
        "savefig.dpi": 200,
        "font.size": 9,
        "axes.titlesize": 10,
        "axes.labelsize": 9,
        "legend.fontsize": 8,
        "xtick.labelsize": 8,
        "ytick.labelsize": 8,
        "axes.spines.top": False,
        "axes.spines.right": False,
        "axes.grid": True,
        "grid.alpha": 0.3,
        "pdf.fonttype": 42,
        "ps.fonttype": 42,
    })


def synthetic_title(text: str, synthetic: bool) -> str:
    """A figure title that says so when the figure shows synthetic data."""
    return f"{text} (synthetic data)" if synthetic else text


def mark_synthetic(fig, synthetic: bool) -> None:
    """Stamp a figure made from synthetic data, so it cannot be mistaken for real results."""
    if synthetic:
        fig.text(0.995, 0.005, SYNTHETIC_TAG, ha="right", va="bottom", fontsize=7, color="#B00000", alpha=0.8)
