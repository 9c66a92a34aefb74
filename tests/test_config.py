"""params.yaml: typed, validated, complete, documented."""

import re
from pathlib import Path

import pytest
import yaml

from pipeline.config import defaults_yaml, load_params, parse_params, section_models
from pipeline.errors import PipelineError

ROOT = Path(__file__).resolve().parents[1]


def test_repository_params_validate():
    params = load_params(ROOT / "params.yaml")
    assert params.road.radius_m == 204.0
    assert params.segment.prepositioning_s == 5.0


def test_every_option_is_documented():
    for name, model in section_models().items():
        assert model.__doc__, f"section {name} has no docstring"
        for key, field in model.model_fields.items():
            assert field.description, f"{name}.{key} has no description"


def test_repository_params_list_every_option():
    # DVC tracks params by key, so params.yaml must spell out every option of every stage.
    raw = yaml.safe_load((ROOT / "params.yaml").read_text())
    for name, model in section_models().items():
        assert name in raw, f"section {name} missing from params.yaml"
        missing = set(model.model_fields) - set(raw[name] or {})
        assert not missing, f"{name}: {sorted(missing)} missing from params.yaml"


def test_defaults_yaml_round_trips():
    raw = yaml.safe_load(defaults_yaml())
    params = parse_params(raw)
    assert params.as_dict() == parse_params({}).as_dict()


def test_defaults_yaml_keeps_the_declared_order_of_mappings():
    # PyYAML sorts keys unless told not to: design.within's order is the order of the analyses
    text = defaults_yaml()
    assert "  within: {hcr: [R4L4, R3L5, R2L1, Personalised], ff: [0.5, 0.92]}" in text
    assert "  roles: {reference: null, gain: null}" in text
    assert list(yaml.safe_load(text)["design"]) == list(section_models()["design"].model_fields)


def test_defaults_yaml_overrides_write_in_place_and_are_validated():
    text = defaults_yaml({"design": {"roles": {"reference": "hcr", "gain": "ff"}}})
    assert "  roles: {reference: hcr, gain: ff}" in text
    assert parse_params(yaml.safe_load(text)).design.gain_factor == "ff"
    with pytest.raises(PipelineError, match="design.roles"):
        defaults_yaml({"design": {"roles": {"reference": "trajectory", "gain": None}}})


def test_misspelt_option_is_an_error_naming_it():
    with pytest.raises(PipelineError, match=r"unknown option 'segment\.prepositoning_s'"):
        parse_params({"segment": {"prepositoning_s": 4}})


def test_unknown_section_is_an_error():
    with pytest.raises(PipelineError, match="unknown section"):
        parse_params({"segmnet": {}})


def test_wrong_type_is_an_error_naming_the_key():
    with pytest.raises(PipelineError, match=r"'segment\.curve_s'"):
        parse_params({"segment": {"curve_s": "six"}})
    with pytest.raises(PipelineError, match=r"'segment\.curve_s'"):
        parse_params({"segment": {"curve_s": -1}})


def test_speed_stated_in_two_sections_must_agree():
    with pytest.raises(PipelineError, match=r"sim\.vehicle\.V \(25\.0\) and road\.speed_mps \(22\.22\) differ"):
        parse_params({"sim": {"vehicle": {"V": 25.0}}})
    assert parse_params({"sim": {"vehicle": {"V": 25.0}}, "road": {"speed_mps": 25.0}}).road.speed_mps == 25.0


# -- params.yaml cannot mislead ---------------------------------------------------------------------
from pipeline.cli import main  # noqa: E402
from pipeline.config import sections_on_defaults  # noqa: E402


def _load(tmp_path, text):
    path = tmp_path / "params.yaml"
    path.write_text(text)
    return load_params(path)


def test_repeated_section_is_an_error_naming_both_lines(tmp_path):
    text = "ingest:\n  workers: 2\n  columns:\n    steer: {column: SWA, unit: deg}\nroad: {}\ningest:\n  workers: 3\n"
    with pytest.raises(PipelineError, match=r"params\.yaml: section 'ingest' is written twice, at lines 1 and 6 -- keep one"):
        _load(tmp_path, text)


@pytest.mark.parametrize("text, key, lines", [
    ("ingest:\n  columns:\n    steer: {column: A, unit: deg}\n    steer: {column: B, unit: rad}\n", "ingest.columns.steer", (3, 4)),
    ("segment:\n  curve_s: 6\n  prepositioning_s: 5\n  curve_s: 7\n", "segment.curve_s", (2, 4)),
    ("segment: {curve_s: 6, curve_s: 7}\n", "segment.curve_s", (1, 1)),
    ("design:\n  training:\n    - {hcr: R4L4, ff: 0.92}\n    - {hcr: R2L1, ff: 0.92, ff: 0.5}\n", "design.training[1].ff", (4, 4)),
])
def test_repeated_option_is_an_error_naming_its_path_and_lines(tmp_path, text, key, lines):
    where = f"twice on line {lines[0]}" if lines[0] == lines[1] else f"twice, at lines {lines[0]} and {lines[1]}"
    with pytest.raises(PipelineError, match=re.escape(f"option '{key}' is written {where}")):
        _load(tmp_path, text)


def test_merge_keys_are_not_repeats(tmp_path):
    text = ("sim:\n  wheel_sets:\n    thesis_simulation: &wheel {J_w: 0.005, B_w: 0.03, K_w: 1.0}\n"
            "    experiment: {<<: *wheel, K_w: 0.5}\n")
    params = _load(tmp_path, text)
    assert params.sim.wheel_sets["experiment"].model_dump() == {"J_w": 0.005, "B_w": 0.03, "K_w": 0.5}


@pytest.mark.parametrize("text", ["", "\n\n", "# only a comment\n# and another\n", "---\n", "null\n"])
def test_empty_file_is_an_error(tmp_path, text):
    with pytest.raises(PipelineError, match=r"params\.yaml: the parameter file is empty \(or only comments\)"):
        _load(tmp_path, text)


def test_hsc_with_a_repeated_section_stops_with_one_line(tmp_path, capsys):
    path = tmp_path / "p.yaml"
    path.write_text("ingest: {workers: 2}\ningest: {workers: 3}\n")
    assert main(["--params", str(path), "schedule", "--ids", "1"]) == 2
    assert capsys.readouterr().err.strip().splitlines() == [
        f"hsc schedule: error: {path}: section 'ingest' is written twice, at lines 1 and 2 -- "
        "keep one of them (YAML would silently use the last and ignore the first)"]


def test_sections_left_out_are_listed_as_on_defaults(tmp_path, monkeypatch):
    from pipeline.config import defaults_note

    names = list(section_models())
    params = _load(tmp_path, "ingest:\n  workers: 2\nroad: {}\nsegment:\n")
    assert sections_on_defaults(params) == [n for n in names if n != "ingest"]
    assert params.road == section_models()["road"]()  # left empty = defaults
    assert defaults_note(params) == f"section(s) not in {tmp_path / 'params.yaml'}, running on defaults: " + ", ".join(n for n in names if n != "ingest")
    assert sections_on_defaults(load_params(ROOT / "params.yaml")) == []  # the repository's file gives every section
    assert defaults_note(load_params(ROOT / "params.yaml")) is None
    monkeypatch.chdir(tmp_path / "..")
    nowhere = load_params()  # no params.yaml here: all defaults, and said so
    assert sections_on_defaults(nowhere) == names
    assert defaults_note(nowhere) == "every section runs on its defaults (params.yaml not found)"


@pytest.mark.parametrize("section, values, loc", [
    ("ingest", {"sample_rate_hz": 0}, "ingest.sample_rate_hz"),
    ("ingest", {"sample_rate_hz": -100}, "ingest.sample_rate_hz"),
    ("sim", {"controller": {"K_LoHS": 1.2}}, "sim.controller.K_LoHS"),
    ("sim", {"controller": {"K_LoHS": -0.1}}, "sim.controller.K_LoHS"),
    ("sim", {"controller": {"thesis_k_co_dr": 1.5}}, "sim.controller.thesis_k_co_dr"),
    ("sim", {"grid_k_lohs": [0.5, 1.5]}, "sim.grid_k_lohs.1"),
    ("sim", {"dt_s": 0}, "sim.dt_s"),
    ("synth", {"seed": -1}, "synth.seed"),
    ("synth", {"training_ff": 0}, "synth.training_ff"),
    ("synth", {"ff_gains": [0.5, 2]}, "synth.ff_gains.1"),
    ("synth", {"off_class_mean": 1.0}, "synth.off_class_mean"),
    ("synth", {"adaptation_beta": [2.0, 0.0]}, "synth.adaptation_beta.1"),
    ("synth", {"onset_range_s": [-1.0, 7.0]}, "synth.onset_range_s.0"),
    ("segment", {"curve_s": 0}, "segment.curve_s"),
    ("road", {"lane_width_m": 0}, "road.lane_width_m"),
    ("stats", {"alpha": 1.0}, "stats.alpha"),
    ("metrics", {"weber_fraction": 1.0}, "metrics.weber_fraction"),
])
def test_values_outside_their_physical_range_are_errors(section, values, loc):
    with pytest.raises(PipelineError, match=rf"'{loc}': Input should be"):
        parse_params({section: values})


def test_range_boundaries_are_accepted():
    params = parse_params({"sim": {"controller": {"K_LoHS": 1.0}, "grid_k_lohs": [0.0, 1.0]}, "synth": {"seed": 0, "training_ff": 1.0}})
    assert params.sim.controller.K_LoHS == 1.0 and params.sim.grid_k_lohs == [0.0, 1.0]
    assert parse_params({"sim": {"controller": {"K_LoHS": 0.0}}}).sim.controller.K_LoHS == 0.0


def test_a_factor_named_like_a_table_column_is_refused_with_the_reserved_names():
    """Issue 23: a factor may not take the name of a column the tables have for something else
    (no table gets two columns of one name); `reference` and `gain` stay free for a lab's factors."""
    from pipeline.experiment import RESERVED_COLUMNS
    from pipeline.metrics.phase_metrics import METRIC_COLUMNS

    assert set(METRIC_COLUMNS) <= set(RESERVED_COLUMNS)
    assert not {"reference", "gain", "hcr", "ff"} & set(RESERVED_COLUMNS)
    for name in ("phase", "cars", "q3", "driver_torque_nm", "status"):
        with pytest.raises(PipelineError, match=f"within factor '{name}'.*reserved: participant, group"):
            parse_params({"design": {"within": {name: ["a", "b"]}, "training": []}})
    parse_params({"design": {"within": {"reference": ["a", "b"], "gain": [1, 2]}, "training": [],
                             "roles": {"reference": "reference", "gain": "gain"}}})


def test_roles_must_name_declared_factors():
    with pytest.raises(PipelineError, match="design.roles.gain names 'ff'"):
        parse_params({"design": {"within": {"trajectory": ["a", "b"]}, "training": [], "roles": {"gain": "ff"}}})
    with pytest.raises(PipelineError, match="both the reference and the gain"):
        parse_params({"design": {"within": {"t": ["a", "b"]}, "training": [], "roles": {"reference": "t", "gain": "t"}}})
    with pytest.raises(PipelineError, match="1 to 3"):
        parse_params({"design": {"within": {f"f{i}": ["a", "b"] for i in range(4)}, "training": []}})


@pytest.mark.parametrize("section, key, value", [("ingest", "sample_rate_hz", float("inf")),
                                                 ("metrics", "weber_fraction", float("nan")),
                                                 ("road", "lane_width_m", float("-inf"))])
def test_n19_a_non_finite_float_is_refused_naming_the_key(section, key, value):
    """Issue 26, N19: `sample_rate_hz: .inf` was accepted (and disabled the rate check)."""
    with pytest.raises(PipelineError, match=rf"'{section}\.{key}': Input should be a finite number"):
        parse_params({section: {key: value}})


def test_n19_non_finite_floats_from_the_yaml_text_are_refused(tmp_path):
    path = tmp_path / "params.yaml"
    path.write_text("ingest:\n  sample_rate_hz: .inf\n")
    with pytest.raises(PipelineError, match=r"'ingest\.sample_rate_hz': Input should be a finite number"):
        load_params(path)
