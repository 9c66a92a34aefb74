"""No YAML the project writes reorders keys: a lab edits files in the order the pipeline means.

A YAML writer that sorts keys turns ``within: {hcr: ..., ff: ...}`` into ``{ff: ..., hcr: ...}``,
and the first within factor (the order of tables, figures and interactions, and a default of
the Friedman tests) silently changes. Every mapping ``hsc init`` writes to params.yaml must be in
the order the config models declare (their fields; a dict-valued option's default dict), and
dvc.yaml must list the stages in the graph's order with each stage's keys as the code writes them.
"""

from __future__ import annotations

import types
import typing
from pathlib import Path

import pytest
import yaml

from pipeline._config_base import StageConfig
from pipeline.config import defaults_yaml, flow_yaml, parse_params, read_yaml, section_models
from pipeline.workflow.init import PROJECT_OVERRIDES, init_project
from pipeline.workflow.stages import dvc_yaml, stages_for

#: The keys of a dvc.yaml stage in the order :func:`pipeline.workflow.stages.dvc_yaml` writes them.
STAGE_KEYS = ["desc", "cmd", "deps", "params", "outs", "metrics", "plots", "always_changed"]


def _is_model(candidate) -> bool:
    return isinstance(candidate, type) and issubclass(candidate, StageConfig)


def _model_of(annotation) -> type[StageConfig] | None:
    """The config model of a field's annotation (``X``, ``X | None``), or None."""
    if _is_model(annotation):
        return annotation
    if typing.get_origin(annotation) in (typing.Union, types.UnionType):
        return next((a for a in typing.get_args(annotation) if _is_model(a)), None)
    return None


def _value_model_of(annotation) -> type[StageConfig] | None:
    """The model of a dict-of-models field's values (``dict[str, X]``, optionally ``| None``), or None."""
    for candidate in (annotation, *typing.get_args(annotation)):
        if typing.get_origin(candidate) is dict and _is_model(typing.get_args(candidate)[1]):
            return typing.get_args(candidate)[1]
    return None


def _declared_order(model: type[StageConfig], default: dict, path: str) -> dict[str, list]:
    """``path -> keys`` of every mapping of a section, in the order the model declares them.

    A model's keys are its fields in declaration order (``model_fields``); a dict-valued field's
    keys are those of its default dict, in that dict's order; nested models, dicts of models
    and lists of mappings are followed.
    """
    orders = {path: list(model.model_fields)}
    for key, field in model.model_fields.items():
        value = default[key]
        nested, values_model = _model_of(field.annotation), _value_model_of(field.annotation)
        if nested is not None and isinstance(value, dict):
            orders.update(_declared_order(nested, value, f"{path}.{key}"))
        elif values_model is not None and isinstance(value, dict):  # the default dict's order, each value a model
            orders[f"{path}.{key}"] = list(value)
            for k, v in value.items():
                orders.update(_declared_order(values_model, v, f"{path}.{key}.{k}"))
        else:
            orders.update(_value_order(value, f"{path}.{key}"))
    return orders


def _value_order(value, path: str) -> dict[str, list]:
    """``path -> keys`` of the mappings inside a plain value (a default dict, a list of dicts)."""
    orders = {}
    if isinstance(value, dict):
        orders[path] = list(value)
        for k, v in value.items():
            orders.update(_value_order(v, f"{path}.{k}"))
    elif isinstance(value, list):
        for i, v in enumerate(value):
            orders.update(_value_order(v, f"{path}[{i}]"))
    return orders


def _written_order(value, path: str) -> dict[str, list]:
    return _value_order(value, path)


@pytest.fixture(scope="module")
def project(tmp_path_factory) -> Path:
    return init_project(tmp_path_factory.mktemp("lab") / "study")


def test_init_params_keys_are_in_the_models_order(project):
    raw = read_yaml((project / "params.yaml").read_text(encoding="utf-8"), "params.yaml")  # PyYAML keeps the file's order
    models = section_models()
    assert list(raw) == list(models)
    for name, model in models.items():
        # the defaults, with what hsc init writes instead (its example's roles and factor labels) in their place
        default = {**model().model_dump(mode="json"), **PROJECT_OVERRIDES.get(name, {})}
        expected = _declared_order(model, default, name)
        written = _written_order(raw[name] or {}, name) if default else {}
        for path, keys in expected.items():
            if path in written or keys:  # an empty mapping is written as {}
                assert written.get(path) == keys, f"{path}: written {written.get(path)}, declared {keys}"


def test_init_params_within_roles_and_sim_as_documented(project):
    text = (project / "params.yaml").read_text(encoding="utf-8")
    raw = read_yaml(text, "params.yaml")
    assert list(raw["design"]["within"]) == ["hcr", "ff"]  # the documented order, not sorted
    assert "within: {hcr: [R4L4, R3L5, R2L1, Personalised], ff: [0.5, 0.92]}" in text
    assert raw["design"]["roles"] == {"reference": "hcr", "gain": "ff"}  # the example factors' roles (model default: null)
    assert list(raw["design"]["training"][0]) == ["hcr", "ff"]
    assert raw["sim"]["enabled"] is False
    params = parse_params(raw)
    assert params.design.reference_factor == "hcr" and params.design.gain_factor == "ff"
    assert "simulate" not in [s.name for s in stages_for(params)]


def test_a_lab_edit_survives_a_round_trip_in_its_order():
    # the lab reorders nothing: factors named otherwise, in the lab's order, stay in it
    raw = read_yaml(defaults_yaml(PROJECT_OVERRIDES), "params.yaml")
    raw["design"].update({"within": {"visibility": ["shown", "hidden"], "reference": ["inner", "centre", "outer"], "gain": [0.2, 0.8]},
                          "roles": {"reference": "reference", "gain": "gain"}, "training": []})
    params = parse_params(raw)
    dumped = params.as_dict()["design"]
    assert list(dumped["within"]) == ["visibility", "reference", "gain"]
    assert flow_yaml(dumped["within"]) == "{visibility: [shown, hidden], reference: [inner, centre, outer], gain: [0.2, 0.8]}"
    again = parse_params(yaml.safe_load(yaml.safe_dump(params.as_dict(), sort_keys=False)))
    assert list(again.design.within) == ["visibility", "reference", "gain"]


def test_defaults_yaml_refuses_an_unknown_override():
    with pytest.raises(ValueError, match="design has no option"):
        defaults_yaml({"design": {"factors": []}})
    with pytest.raises(ValueError, match="no section"):
        defaults_yaml({"desing": {}})


def test_dvc_yaml_stages_in_graph_order_keys_as_written(project):
    params = parse_params(read_yaml((project / "params.yaml").read_text(encoding="utf-8"), "params.yaml"))
    for text in ((project / "dvc.yaml").read_text(encoding="utf-8"), dvc_yaml(params)):
        stages = yaml.safe_load(text)["stages"]
        graph = stages_for(params)
        assert list(stages) == [s.name for s in graph]
        for stage in graph:
            entry = stages[stage.name]
            assert list(entry) == [k for k in STAGE_KEYS if k in entry], stage.name
            assert entry["deps"] == list(stage.all_deps()) if stage.all_deps() else "deps" not in entry
            assert [o if isinstance(o, str) else next(iter(o)) for o in entry["outs"]] == list(stage.outs)
            assert [o for o in entry["outs"] if isinstance(o, dict)] == [{o: {"cache": False}} for o in stage.uncached]
            for written, (path, props) in zip(entry.get("plots", []), stage.plots):
                assert list(written[path]) == ["cache", *props], stage.name
