"""HCR traces (METHOD.md section 9): personalised vs class-average profiles per direction."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from pipeline.figures import style


def hcr_traces(profiles: pd.DataFrame, band_m: float = 0.1, synthetic: bool = False):
    """Lateral offset against station from curve start: every personalised profile (thin grey)
    and every class average (coloured), left and right curves side by side.

    ``profiles`` is the long table of :func:`pipeline.hcr.run.profiles_long`.
    """
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection

    style.apply()
    fig, axes = plt.subplots(1, 2, figsize=(8, 3.4), sharey=True)
    for ax, direction in zip(axes, ["left", "right"]):
        part = profiles[profiles["direction"] == direction]
        ax.axhspan(-band_m, band_m, color="#DDDDDD", alpha=0.6, lw=0, label=f"centreline band +-{band_m:g} m")
        ax.axvline(0, color="#777777", lw=0.6, ls=":")
        personal = [n for n in part["name"].unique() if n.startswith("personalised_")]
        if personal:
            # one collection, not a line per driver: drawing and layout cost one artist however many drivers
            lines = [part.loc[part["name"] == name, ["station_rel_m", "lateral_m"]].to_numpy(float) for name in personal]
            ax.add_collection(LineCollection(lines, colors="#888888", linewidths=0.5, alpha=0.5,
                                             label=f"personalised ({len(personal)} drivers)"))
            ax.autoscale_view()
        for name in [n for n in part["name"].unique() if n.startswith("class_")]:
            p = part[part["name"] == name]
            hcr = name.removeprefix("class_")
            n = int(p["n_curves"].iloc[0])
            ax.plot(p["station_rel_m"], p["lateral_m"], color=style.HCR_COLOR.get(hcr, "#000000"), lw=1.6,
                    label=f"{style.HCR_LABEL.get(hcr, hcr)}" + (f" (n={n} curves)" if n else ""))
        ax.set_title(f"{direction} curves (inner side is {'+' if direction == 'left' else '-'})")
        ax.set_xlabel("station from curve start [m]")
    axes[0].set_ylabel("lateral offset, positive left [m]")
    axes[1].legend(loc="best", fontsize=7)
    fig.suptitle(style.synthetic_title("HCR profiles: personalised vs class average", synthetic))
    fig.tight_layout()
    style.mark_synthetic(fig, synthetic)
    return fig


def write_figures(profiles: pd.DataFrame, out_dir: str | Path, band_m: float, synthetic: bool, force: bool = False) -> list[Path]:
    """Save the HCR traces figure into ``out_dir`` (kept when its data are unchanged, unless ``force``)."""
    from pipeline.figures.render import FigureJob, render_figures

    return render_figures([FigureJob("hcr_traces", hcr_traces, (profiles, band_m, synthetic))], out_dir, "hcr", force=force)
