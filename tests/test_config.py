"""params.yaml: typed, validated, complete, documented."""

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
