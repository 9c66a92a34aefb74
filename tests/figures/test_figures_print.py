"""Every figure at its declared print width: fonts >= 7 pt, integer count ticks, labelled
colour scales, journal mode without titles and stamps, significance marks from pairwise tables."""

import struct

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest
from matplotlib.text import Text

from pipeline.experiment import DesignConfig
from pipeline.figures.config import Config as FiguresConfig
from pipeline.figures.render import figure_bytes
from pipeline.figures.style import MIN_FONT_PT, figure_stem

SINGLE = FiguresConfig(width_mm={"single": 88, "double": 180})
JOURNAL = FiguresConfig(journal=True)
DESIGN = DesignConfig(groups=["B", "A"], within={"cond": ["low", "mid", "high"], "gain": [1, 2]}, training=[])


def _texts(fig):
    fig.canvas.draw()
    return [t for t in fig.findobj(Text) if t.get_visible() and t.get_text().strip()]


def _png_width_px(data: bytes) -> int:
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    return struct.unpack(">I", data[16:20])[0]


def _check_print(fig, width_mm, cfg=SINGLE):
    assert fig.get_size_inches()[0] * 25.4 == pytest.approx(width_mm, abs=1e-6)
    small = [(t.get_text()[:30], t.get_fontsize()) for t in _texts(fig) if t.get_fontsize() < MIN_FONT_PT - 1e-9]
    assert not small, f"text below {MIN_FONT_PT} pt: {small}"
    # the saved file has the declared width (no tight bounding box changing it)
    png = figure_bytes(fig, ("png",), cfg.dpi)["png"]
    assert _png_width_px(png) == pytest.approx(width_mm / 25.4 * cfg.dpi, abs=1)


def _integer_ticks(values):
    values = np.asarray(values, float)
    return np.allclose(values, np.round(values))


# -- data ----------------------------------------------------------------------------------------
def conditions():
    rng = np.random.default_rng(0)
    rows = []
    for p in range(8):
        group = "A" if p < 4 else "B"
        for c in ["high", "low", "mid"]:  # not in design order: the figure orders them
            for gain in [1.0, 2.0]:
                for direction in ["left", "right"]:
                    for phase in ["prepositioning", "curve"]:
                        rows.append(dict(participant=str(p), group=group, cond=c, gain=gain, direction=direction,
                                         phase=phase, driver_torque_nm=p * 0.2 + (c == "high") * 0.5 + rng.normal(0, 0.05)))
    return pd.DataFrame(rows)


def driver_classes():
    # 3 drivers: counts per bin at most 2 -> matplotlib would tick 0, 0.25, 0.5, ...
    return pd.DataFrame({"participant": ["1", "1", "2", "2", "3", "3"], "direction": ["left", "right"] * 3,
                         "dominant_class": [1, 2, 1, 3, 4, 2], "consistency": [0.5, 0.75, 0.5, 1.0, 0.75, 0.75],
                         "n_curves": [4] * 6})


def labels():
    return pd.DataFrame({"participant": ["1", "2", "3"], "right_class": [2, 3, 2], "left_class": [1, 1, 4]})


def by_driver():
    return pd.DataFrame({"participant": ["1", "2", "3", "4"] * 2, "group": ["A", "A", "B", "B"] * 2,
                         "direction": ["left"] * 4 + ["right"] * 4, "cond": "mid", "gain": [1.0, 2.0] * 4,
                         "day1_class": [1, 2, 2, 3, 1, 1, 2, 4], "day2_class": [1, 3, 2, 3, 1, 2, 2, 4],
                         "kept": [True, False, True, True, True, False, True, True]})


@pytest.fixture(scope="module")
def grid():
    from pipeline.sim.config import Config
    from pipeline.sim.grid import simulation_grid

    return simulation_grid(Config())


# -- tests ---------------------------------------------------------------------------------------
def test_single_column_figures_fonts_and_integer_count_ticks():
    from pipeline.classify.figures import classification_heatmap, consistency_figure

    fig = consistency_figure(driver_classes(), synthetic=True, cfg=SINGLE)
    _check_print(fig, 88)
    ax = fig.axes[0]
    ticks = [t for t in ax.get_yticks() if ax.get_ylim()[0] <= t <= ax.get_ylim()[1]]
    assert len(ticks) >= 2 and _integer_ticks(ticks), ticks
    plt.close(fig)

    fig = classification_heatmap(labels(), synthetic=False, cfg=SINGLE)
    _check_print(fig, 88)
    bar = fig.axes[-1]  # the colour bar: labelled, integer ticks for driver counts
    assert bar.get_ylabel() == "drivers [-]"
    assert _integer_ticks(bar.get_yticks())
    plt.close(fig)


def test_double_column_figures_fonts(grid):
    from pipeline.classify.figures import reclassification_figure
    from pipeline.objective.figures import interaction
    from pipeline.sim.figures import grid_figure, scenarios_figure

    for fig in [interaction(conditions(), "driver_torque_nm", DESIGN, SINGLE, synthetic=True),
                reclassification_figure(by_driver(), "mid", True, SINGLE, DESIGN),
                scenarios_figure(grid, 0.1, SINGLE),
                grid_figure(grid.table, SINGLE)]:
        _check_print(fig, 180)
        plt.close(fig)


def test_per_driver_and_hcr_figures_fonts():
    from pipeline.hcr.figures import hcr_traces
    from pipeline.objective.figures import conflict_subgroups, timeseries, trajectories

    design = DesignConfig(training=[], groups=["A", "B"], within={"hcr": ["x", "y"], "ff": [0.5, 0.9]})
    s = np.linspace(0, 2000, 4000)
    run = pd.DataFrame({"station": s, "lateral": np.sin(s / 100), "curvature": (s % 500 < 100) / 204.0,
                        "torque_driver": np.sin(s / 80), "torque_hsc": np.cos(s / 80), "torque_fb": 0.1 * s / 2000,
                        "torque_ff": 0.2 + 0 * s})
    runs = [({"hcr": h, "ff": f}, run, np.sin(s / 30) > 0.5) for h in ["x", "y"] for f in [0.5, 0.9]]
    t = np.linspace(-5, 6, 50)
    profiles = pd.DataFrame([dict(hcr=h, ff=f, direction=d, run_id=f"{h}{f}", curve=1, t_rel_s=v, lateral=np.sin(v))
                             for h in ["x", "y"] for f in [0.5, 0.9] for d in ["left", "right"] for v in t])
    cond = pd.DataFrame([dict(participant=str(p), hcr=h, ff=f, phase=ph, direction="left", conflict_time_pct=p + 1.0,
                              conflict_torque_nm=0.1 * p) for p in range(4) for h in ["x", "y"] for f in [0.5, 0.9]
                         for ph in ["prepositioning", "curve"]])
    labs = pd.DataFrame({"participant": ["0", "1", "2", "3"], "label": ["R2L1", "R2L1", "R2L2", "R2L2"]})
    hcr = pd.DataFrame([dict(direction=d, name=n, station_rel_m=x, lateral_m=0.1 * x / 100, n_curves=3)
                        for d in ["left", "right"] for n in ["personalised_1", "class_x"] for x in range(0, 200, 10)])
    for fig in [timeseries(runs, "1", True, SINGLE, design), trajectories(profiles, "1", True, SINGLE, design),
                conflict_subgroups(cond, labs, ["R2L1", "R2L2"], True, SINGLE, design),
                hcr_traces(hcr, 0.1, True, SINGLE, design)]:
        _check_print(fig, 180)
        plt.close(fig)


def test_reclassification_groups_in_separate_panels_with_labelled_integer_scale():
    from pipeline.classify.figures import reclassification_figure

    fig = reclassification_figure(by_driver(), "mid", False, SINGLE, DESIGN)
    titles = [ax.get_title() for ax in fig.axes if ax.get_title()]
    # design order B before A, two gains each, both directions
    assert len(titles) == 8 and titles[0].startswith("B") and titles[2].startswith("A")
    # left curves: B at 0.5 (participant 3) and 0.92 (4) kept; A at 0.5 (1) kept, at 0.92 (2) not
    # each title: group, condition, drivers kept (one line each: no title wider than its panel pitch)
    assert [t.splitlines() for t in titles[:2]] == [["B", "gain=1", "1/1 kept"], ["B", "gain=2", "1/1 kept"]]
    assert [t.splitlines()[-1] for t in titles[:4]] == ["1/1 kept", "1/1 kept", "1/1 kept", "0/1 kept"]
    bars = [ax for ax in fig.axes if ax.get_ylabel() == "drivers [-]"]
    assert len(bars) == 1 and _integer_ticks(bars[0].get_yticks())
    plt.close(fig)


def test_interaction_plot_orders_levels_by_design_and_shows_within_ci():
    from pipeline.figures.intervals import within_subject_ci
    from pipeline.objective.figures import interaction

    data = conditions()
    fig = interaction(data, "driver_torque_nm", DESIGN, SINGLE)
    ax = fig.axes[2]  # right curves, prepositioning (bottom row: tick labels shown)
    assert ax.get_title() == "right curves, prepositioning"
    assert [t.get_text() for t in ax.get_xticklabels()] == ["low", "mid", "high"]
    part = data[(data.direction == "right") & (data.phase == "prepositioning")]
    want = within_subject_ci(part, "driver_torque_nm", "participant", ["cond", "gain"], "group")
    want = want[(want.group == "B") & (want.gain == 1.0)].set_index("cond").loc[["low", "mid", "high"]]
    # the first error-bar line drawn is group B (design order), gain 1: its means and caps
    data_line, caplines, _ = ax.containers[0].lines
    np.testing.assert_allclose(np.asarray(data_line.get_ydata(), float), want["mean"], rtol=1e-12)
    np.testing.assert_allclose(np.asarray(caplines[0].get_ydata(), float), want["ci_low"], rtol=1e-12)
    np.testing.assert_allclose(np.asarray(caplines[1].get_ydata(), float), want["ci_high"], rtol=1e-12)
    plt.close(fig)


def test_significance_marks_only_for_adjusted_p_below_005():
    from pipeline.objective.figures import interaction, pairwise_rows

    pairwise = pd.DataFrame({"spec": ["driver_torque_nm/left/curve", "driver_torque_nm/left/curve", "other_measure/left/curve",
                                      "driver_torque_nm right curve"],
                             "by": ["group=A, gain=1", "group=B, cond=high", "group=A, gain=1", "gain=2"],
                             "level_a": ["low", "1", "low", "low"], "level_b": ["high", "2", "high", "mid"],
                             "p_adj": [0.004, 0.03, 0.001, 0.2]})
    rows = pairwise_rows(pairwise, "driver_torque_nm")
    assert len(rows) == 3
    fig = interaction(conditions(), "driver_torque_nm", DESIGN, SINGLE, pairwise=rows)
    marks = {(ax.get_title(), t.get_text()) for ax in fig.axes for t in ax.texts}
    assert marks == {("left curves, curve", "**"), ("left curves, curve", "*")}
    plt.close(fig)
    fig = interaction(conditions(), "driver_torque_nm", DESIGN, SINGLE, pairwise=None)
    assert not [t for ax in fig.axes for t in ax.texts]
    plt.close(fig)


def test_journal_mode_drops_titles_and_stamps_keeps_synthetic_in_file_name(grid):
    from pipeline.classify.figures import consistency_figure
    from pipeline.sim.figures import grid_figure

    for fig in [consistency_figure(driver_classes(), synthetic=True, cfg=JOURNAL), grid_figure(grid.table, JOURNAL)]:
        texts = [t.get_text() for t in _texts(fig)]
        assert not any("SYNTHETIC" in t or "synthetic" in t for t in texts), texts
        assert fig._suptitle is None
        plt.close(fig)
    fig = consistency_figure(driver_classes(), synthetic=True, cfg=FiguresConfig())
    assert "SYNTHETIC DATA" in [t.get_text() for t in fig.texts] and "synthetic" in fig._suptitle.get_text()
    plt.close(fig)
    assert figure_stem("consistency", True) == "consistency_synthetic"
    assert figure_stem("consistency", False) == "consistency"


def test_png_default_and_pdf_on_request():
    with pytest.raises(ValueError, match="png"):
        FiguresConfig(formats=["pdf"])
    assert FiguresConfig().formats == ["png"]
    assert FiguresConfig(formats=["png", "pdf", "svg"]).formats == ["png", "pdf", "svg"]


def test_questionnaire_figures_at_double_width_and_without_titles_in_journal_mode():
    """The CARS and Van der Laan figures (the thesis's real questionnaires) follow the figures
    section like every other figure: they were 7.2 x 3.8 in with 6 pt counts, PNG + PDF always."""
    from pathlib import Path

    from pipeline.config import load_params
    from pipeline.subjective import analysis
    from pipeline.subjective.config import Config as SubjectiveConfig
    from pipeline.subjective.figures import cars_figure, satisfaction_usefulness_figure
    from pipeline.subjective.questionnaire import participants_per_group, read_questionnaires, score_van_der_laan

    root = Path(__file__).resolve().parents[2]
    design = load_params(root / "params.yaml").design
    cfg = SubjectiveConfig()
    scored = score_van_der_laan(read_questionnaires(root / "data/raw/questionnaires.csv", design), cfg)
    descriptives = analysis.descriptives(scored, cfg, design)
    expected = participants_per_group(scored, design)
    for figures_cfg, titled in ((SINGLE, True), (JOURNAL, False)):
        for fig in (cars_figure(scored, descriptives, cfg, design, expected, figures_cfg),
                    satisfaction_usefulness_figure(descriptives, scored, cfg, design, expected, figures_cfg)):
            _check_print(fig, 180, figures_cfg)
            assert (fig._suptitle is not None) == titled
            if titled:
                assert "real questionnaire data" in fig._suptitle.get_text()
            plt.close(fig)


def _tick_labels(ax):
    """The tick labels drawn (matplotlib keeps labels of ticks beyond the view limits, undrawn)."""
    out = []
    for ticks, labels, (lo, hi) in [(ax.get_xticks(), ax.get_xticklabels(), sorted(ax.get_xlim())),
                                    (ax.get_yticks(), ax.get_yticklabels(), sorted(ax.get_ylim()))]:
        out += [label for tick, label in zip(ticks, labels) if lo - 1e-9 <= tick <= hi + 1e-9]
    return out


def _overlaps(fig, texts):
    """Pairs of the given texts whose drawn boxes overlap (after a draw)."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    boxes = [(t.get_text()[:20], t.get_window_extent(renderer)) for t in texts if t.get_visible() and t.get_text().strip()]
    return [(a, b) for n, (a, ba) in enumerate(boxes) for b, bb in boxes[n + 1:] if ba.overlaps(bb)]


def test_reclassification_fixed_layout_keeps_titles_labels_and_panels_apart():
    """The many-panel figure is laid out once (no layout engine): titles do not touch each other
    or the panels' tick labels, every panel is inside the figure, the colour bar beside them."""
    from pipeline.classify.figures import reclassification_figure

    design = DesignConfig(groups=["curve_cutters", "R3L5"], within={"cond": ["low", "mid"], "gain": [0.5, 0.92, 1.5]},
                          training=[])
    by = by_driver().assign(group=["curve_cutters", "curve_cutters", "R3L5", "R3L5"] * 2, gain=[0.5, 0.92, 1.5, 0.5] * 2)
    for cfg in (SINGLE, JOURNAL):
        fig = reclassification_figure(by, "mid", True, cfg, design)
        assert fig.get_layout_engine() is None
        panels = [ax for ax in fig.axes if ax.get_title()]
        assert len(panels) == 2 * 2 * 3
        fig.canvas.draw()
        renderer = fig.canvas.get_renderer()
        texts = [ax.title for ax in panels] + [t for ax in panels for t in _tick_labels(ax)]
        texts += [ax.xaxis.label for ax in panels] + [ax.yaxis.label for ax in panels] + list(fig.texts)  # title, stamp
        assert not _overlaps(fig, texts)
        whole = fig.bbox
        for ax in fig.axes:
            box = ax.get_tightbbox(renderer)
            assert box.x0 >= whole.x0 - 1 and box.x1 <= whole.x1 + 1 and box.y0 >= whole.y0 - 1 and box.y1 <= whole.y1 + 1
        bar = fig.axes[-1]
        assert bar.get_ylabel() == "drivers [-]" and bar.get_position().x0 > max(ax.get_position().x1 for ax in panels)
        _check_print(fig, 180, cfg)
        plt.close(fig)


def test_interaction_laid_out_once_without_overlaps():
    """The interaction figure is laid out by one tight-layout pass: no layout engine is left for
    savefig to run again, and the legend, the stamp, titles and labels stay apart."""
    from pipeline.objective.figures import interaction

    fig = interaction(conditions(), "driver_torque_nm", DESIGN, SINGLE, synthetic=True)
    assert fig.get_layout_engine() is None
    legend = fig.legends[0]
    texts = [ax.title for ax in fig.axes] + [ax.xaxis.label for ax in fig.axes] + [ax.yaxis.label for ax in fig.axes]
    texts += [t for ax in fig.axes for t in _tick_labels(ax)] + list(fig.texts)
    assert not _overlaps(fig, texts)
    renderer = fig.canvas.get_renderer()
    box = legend.get_window_extent(renderer)
    assert all(not box.overlaps(ax.get_tightbbox(renderer)) for ax in fig.axes)
    assert all(not box.overlaps(t.get_window_extent(renderer)) for t in fig.texts)  # the stamp
    assert box.x0 >= 0 and box.x1 <= fig.bbox.x1 and box.y0 >= 0
    plt.close(fig)
