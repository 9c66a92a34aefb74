"""HCR traces (METHOD.md section 9): personalised vs class-average profiles per direction."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pandas as pd

from pipeline.figures import style


def hcr_traces(profiles: pd.DataFrame, band_m: float = 0.1, synthetic: bool = False, cfg: Any = None,
               design: Any = None):
    """Lateral offset against station from curve start: every personalised profile (thin grey)
    and every class average (coloured), left and right curves side by side.

    ``profiles`` is the long table of :func:`pipeline.hcr.references.profiles_long`; ``cfg`` the
    ``figures`` section; ``design`` gives the colour of each reference level (its order among
    the levels of the reference factor, ``design.roles.reference``, as in every other figure).
    Double column width.
    """
    from matplotlib.collections import LineCollection

    from pipeline.experiment import DesignConfig

    design = design if design is not None else DesignConfig()
    reference = design.reference_factor
    colours = style.level_colors([str(v) for v in design.within[reference]] if reference is not None else [])
    fig, axes = style.new_figure(cfg, "double", 72, nrows=1, ncols=2, sharey=True)
    axes = axes[0]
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
            ax.plot(p["station_rel_m"], p["lateral_m"], color=colours.get(hcr, "#000000"), lw=1.4,
                    label=f"{style.level_label(hcr)}" + (f" (n={n} curves)" if n else ""))
        ax.set_title(f"{direction} curves (inner side is {'+' if direction == 'left' else '-'})")
        ax.set_xlabel("station from curve start [m]")
    axes[0].set_ylabel("lateral offset, positive left [m]")
    axes[1].legend(loc="best")
    style.finish(fig, cfg, "HCR profiles: personalised vs class average", synthetic)
    return fig


def write_figures(profiles: pd.DataFrame, out_dir: str | Path, band_m: float, synthetic: bool, force: bool = False,
                  cfg: Any = None, design: Any = None) -> list[Path]:
    """Save the HCR traces figure into ``out_dir`` (kept when its data are unchanged, unless ``force``);
    ``cfg`` = the ``figures`` section, ``design`` = ``params.design``."""
    from pipeline.figures.render import FigureJob, render_figures
    from pipeline.figures.style import figure_stem

    job = FigureJob(figure_stem("hcr_traces", synthetic), hcr_traces, (profiles, band_m, synthetic, cfg, design))
    return render_figures([job], out_dir, "hcr", force=force, cfg=cfg)
