"""Figure labels and colours by the design's roles and levels (pipeline.figures.style)."""

from pathlib import Path

from pipeline.config import load_params, parse_params
from pipeline.figures import style

ROOT = Path(__file__).resolve().parents[2]
DEMO_PARAMS = load_params(ROOT / "params.yaml")
DEMO, DEMO_FIGURES = DEMO_PARAMS.design, DEMO_PARAMS.figures
LAB = parse_params({"design": {"groups": ["young", "old"], "training": [], "roles": {"gain": "gain"},
                               "within": {"reference": ["inner", "centre", "outer"], "gain": [0.2, 0.8], "visual_field": ["wide", "narrow"]}}}).design


def test_demo_labels_are_its_declared_labels():
    # the demo's params declare figures.factor_labels {hcr: HCR, ff: K_LoHS}: the labels it always had
    assert style.factor_label("hcr", DEMO, DEMO_FIGURES) == "HCR"
    assert style.factor_label("ff", DEMO, DEMO_FIGURES) == "K$_{LoHS}$"
    assert style.condition_label({"hcr": "R4L4", "ff": 0.92}, DEMO, DEMO_FIGURES) == "R4L4 (centreline), K$_{LoHS}$=0.92"
    assert style.factor_colors("hcr", DEMO) == style.HCR_COLOR


def test_lab_factors_are_labelled_by_name_unless_labelled():
    assert style.factor_label("gain", LAB) == "gain"  # no name is assumed: hcr/ff too are just names
    assert style.factor_label("hcr", LAB) == "hcr"
    assert style.factor_label("visual_field", LAB) == "visual field"
    labelled = parse_params({"figures": {"factor_labels": {"gain": "$K$ [-]"}}}).figures
    assert style.factor_label("gain", LAB, labelled) == "$K$ [-]"
    assert style.factor_level_label("reference", "inner", LAB) == "inner"
    assert style.condition_label({"reference": "inner", "gain": 0.8}, LAB, labelled) == "reference=inner, $K$ [-]=0.8"


def test_one_colour_per_level_in_the_design_order():
    colours = style.factor_colors("reference", LAB)
    assert list(colours) == ["inner", "centre", "outer"] and len(set(colours.values())) == 3
    assert colours == style.level_colors(["inner", "centre", "outer"])
    # values as a table has them (numbers), and a value not declared gets a colour of its own
    gains = style.factor_colors("gain", LAB, [0.8, 0.2, 0.5])
    assert gains[0.2] == style.PALETTE[0] and gains[0.8] == style.PALETTE[1] and gains[0.5] not in (gains[0.2], gains[0.8])
