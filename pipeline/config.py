"""One typed, validated configuration: ``params.yaml``.

Each stage owns one section, modelled by a ``Config`` class in ``pipeline/<stage>/config.py``
(defaults and a description for every option). :func:`load_params` validates the whole file:
an unknown or misspelt key, or a value of the wrong type, is an error naming the key.
A stage receives only its own section (:func:`stage_params`), which is also the list of keys
its DVC stage declares under ``params:`` so that changing an option re-runs only the stages
that read it.

The file cannot mislead: a key or a section written twice is an error naming both lines (plain
YAML would keep the last and silently drop the first), an empty file is an error, and a
section left out runs on its defaults, which :func:`sections_on_defaults` lists so that
``hsc run`` can say so. Values with a physical range (a rate > 0, a gain in [0, 1], ...) are
range-checked by their section's model.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml
from pydantic import ValidationError

from pipeline._config_base import StageConfig
from pipeline.errors import PipelineError

DEFAULT_PARAMS = Path("params.yaml")


def _sections() -> dict[str, type[StageConfig]]:
    from pipeline.classify.config import Config as ClassifyConfig
    from pipeline.figures.config import Config as FiguresConfig
    from pipeline.hcr.config import Config as HcrConfig
    from pipeline.ingest.config import Config as IngestConfig
    from pipeline.metrics.config import Config as MetricsConfig
    from pipeline.objective.config import Config as ObjectiveConfig
    from pipeline.report.config import Config as ReportConfig
    from pipeline.road.config import Config as RoadConfig
    from pipeline.segment.config import Config as SegmentConfig
    from pipeline.sensitivity.config import Config as SensitivityConfig
    from pipeline.sim.config import Config as SimConfig
    from pipeline.stats.config import Config as StatsConfig
    from pipeline.subjective.config import Config as SubjectiveConfig
    from pipeline.synth.config import Config as SynthConfig

    from pipeline.experiment import DesignConfig, ExperimentConfig

    return {
        "experiment": ExperimentConfig,
        "design": DesignConfig,
        "road": RoadConfig,
        "ingest": IngestConfig,
        "segment": SegmentConfig,
        "classify": ClassifyConfig,
        "hcr": HcrConfig,
        "metrics": MetricsConfig,
        "stats": StatsConfig,
        "objective": ObjectiveConfig,
        "subjective": SubjectiveConfig,
        "sim": SimConfig,
        "sensitivity": SensitivityConfig,
        "figures": FiguresConfig,
        "synth": SynthConfig,
        "report": ReportConfig,
    }


def section_models() -> dict[str, type[StageConfig]]:
    """The section name -> config model mapping (for documentation and tests)."""
    return _sections()


class Params:
    """All sections of params.yaml, validated. Access a section as an attribute."""

    def __init__(self, sections: dict[str, StageConfig], source: Path | None = None,
                 on_defaults: tuple[str, ...] = ()) -> None:
        self._sections = sections
        self.source = source
        self.on_defaults = tuple(on_defaults)  # sections absent (or empty) in the file

    def __getattr__(self, name: str) -> StageConfig:
        try:
            return self.__dict__["_sections"][name]
        except KeyError:
            raise AttributeError(name) from None

    def section_names(self) -> list[str]:
        return list(self.__dict__["_sections"])

    def as_dict(self) -> dict[str, Any]:
        return {k: v.model_dump(mode="json") for k, v in self._sections.items()}


def _format_validation_error(err: ValidationError, section: str, source: str) -> str:
    lines = []
    for e in err.errors():
        loc = ".".join([section, *(str(p) for p in e["loc"])])
        if e["type"] == "extra_forbidden":
            lines.append(f"unknown option '{loc}' (misspelt or removed?)")
        else:
            lines.append(f"'{loc}': {e['msg']} (got {e.get('input')!r})")
    return f"{source}: invalid parameters: " + "; ".join(lines)


# Options that moved: (section, key) -> where they are now. A params file that still has one
# is an error saying so, rather than an "unknown option".
MOVED_OPTIONS: dict[tuple[str, str], str] = {
    ("ingest", "runs_manifest"): "experiment.manifest",
    ("subjective", "questionnaires"): "experiment.questionnaires",
    ("subjective", "groups"): "design.groups",
    ("subjective", "hcrs"): "design.within",
    ("subjective", "ff_gains"): "design.within",
    ("subjective", "participants_per_group"): "participants.csv (participants per group are counted from it)",
    ("hcr", "class4_is_centreline"): "hcr.centreline",
}


def _check_moved(raw: dict[str, Any], source: str) -> None:
    moved = [f"'{section}.{key}' is now '{new}'" for (section, key), new in MOVED_OPTIONS.items()
             if isinstance(raw.get(section), dict) and key in raw[section]]
    if moved:
        raise PipelineError("moved option(s): " + "; ".join(moved), file=source,
                            hint="move each value to its new place in params.yaml (see `hsc init` for a complete file)")


def parse_params(raw: dict[str, Any] | None, source: str = "params") -> Params:
    """Validate a params mapping (as read from YAML) into :class:`Params`."""
    raw = raw or {}
    if not isinstance(raw, dict):
        raise PipelineError("the top level must be a mapping of section names", file=source)
    _check_moved(raw, source)
    models = _sections()
    unknown = sorted(set(raw) - set(models))
    if unknown:
        raise PipelineError(
            f"unknown section(s) {', '.join(unknown)}",
            file=source,
            hint=f"valid sections are: {', '.join(models)}",
        )
    sections = {}
    for name, model in models.items():
        value = raw.get(name) or {}
        try:
            sections[name] = model.model_validate(value)
        except ValidationError as err:
            raise PipelineError(_format_validation_error(err, name, source)) from None
    params = Params(sections, on_defaults=tuple(name for name in models if not raw.get(name)))
    params.raw = raw  # the sections as written (what dvc.lock records: pipeline.workflow.record)
    _check_across_sections(params, source)
    return params


def _check_across_sections(params: Params, source: str) -> None:
    """Facts that several sections state must agree (each stage reads only its own section)."""
    from pipeline.objective.specs import effective_specs

    # the pairwise comparisons name the design's factors: a typo fails at load, not after the ANOVAs
    for specs in (params.objective.pairwise, params.objective.figure_pairwise):
        if specs is not None:
            effective_specs(list(specs), params.design)
    from pipeline.subjective.config import friedman_across

    try:  # a typo'd factor fails at load, not after the objective stage
        friedman_across(params.subjective, params.design)
    except PipelineError as err:
        raise PipelineError(err.message, file=source, hint=err.hint) from None
    v_vehicle, v_road = params.sim.vehicle.V, params.road.speed_mps
    if abs(v_vehicle - v_road) > 1e-9:
        raise PipelineError(
            f"sim.vehicle.V ({v_vehicle}) and road.speed_mps ({v_road}) differ",
            file=source,
            hint="the driving speed is one fact: the segmentation, the reference trajectories and the simulation must use the same; set both",
        )


class UniqueKeyLoader(getattr(yaml, "CSafeLoader", yaml.SafeLoader)):  # the C parser where built: 5x faster
    """A YAML SafeLoader for which a mapping key written twice is an error, not a silent overwrite.

    YAML requires the keys of a mapping to be unique, but PyYAML keeps the last value: a second
    ``ingest:`` section would silently replace the lab's column mapping of the first with
    defaults. Every mapping of the document is checked before it is built;
    :class:`DuplicateKeyError` names the key's full path and both lines.
    """

    def construct_document(self, node):
        self._check_unique_keys(node, ())
        return super().construct_document(node)

    def _check_unique_keys(self, node, path: tuple[str, ...]) -> None:
        if isinstance(node, yaml.SequenceNode):
            for i, item in enumerate(node.value):
                self._check_unique_keys(item, (*path[:-1], f"{path[-1] if path else ''}[{i}]"))
            return
        if not isinstance(node, yaml.MappingNode):
            return
        first_line: dict = {}
        for key_node, value_node in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":  # `<<: *anchor` merges, it is not a key
                continue
            try:
                key = self.construct_object(key_node, deep=True) if isinstance(key_node, yaml.ScalarNode) else None
                hash(key)
            except (yaml.YAMLError, TypeError):
                key = None
            if key is None:
                continue
            line = key_node.start_mark.line + 1
            if key in first_line:
                raise DuplicateKeyError(".".join([*path, str(key)]), first_line[key], line)
            first_line[key] = line
            self._check_unique_keys(value_node, (*path, str(key)))


class DuplicateKeyError(yaml.YAMLError):
    """A key written twice in one mapping of a YAML file (see :class:`UniqueKeyLoader`)."""

    def __init__(self, key: str, first_line: int, second_line: int) -> None:
        self.key, self.first_line, self.second_line = key, first_line, second_line
        super().__init__(f"{key!r} at lines {first_line} and {second_line}")


def read_yaml(text: str, source: str | Path):
    """The document of ``text`` (None if it holds nothing); repeated keys and bad YAML are PipelineErrors."""
    loader = UniqueKeyLoader(text)
    try:
        node = loader.get_single_node()
        return None if node is None else loader.construct_document(node)
    except DuplicateKeyError as err:
        what = "section" if "." not in err.key else "option"
        lines = (f"twice on line {err.first_line}" if err.first_line == err.second_line
                 else f"twice, at lines {err.first_line} and {err.second_line}")
        raise PipelineError(f"{what} '{err.key}' is written {lines}",
                            file=source, hint="keep one of them (YAML would silently use the last and ignore the first)") from None
    except yaml.YAMLError as err:
        raise PipelineError(f"not valid YAML: {err}", file=source) from None
    finally:
        loader.dispose()


def load_params(path: str | Path | None = None) -> Params:
    """Read and validate ``params.yaml`` (defaults for absent sections or keys).

    No file at the default place means every section on its defaults; a file that is empty
    (or only comments), a repeated key or section, or an invalid value is a PipelineError.
    """
    path = Path(path) if path is not None else DEFAULT_PARAMS
    if not path.exists():
        if path == DEFAULT_PARAMS:
            return parse_params({}, "defaults")
        raise PipelineError("parameter file not found", file=path)
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as err:
        raise PipelineError(f"not a text file: {err}", file=path) from None
    raw = read_yaml(text, path)
    if raw is None:
        raise PipelineError("the parameter file is empty (or only comments)", file=path,
                            hint="write the sections you change (`hsc init` writes a complete file), "
                                 "or remove the file to run every stage on its defaults")
    params = parse_params(raw, str(path))
    params.source = path
    return params


def sections_on_defaults(params: Params) -> list[str]:
    """The sections of ``params`` that the file left out (or left empty): they run on their defaults.

    In the order of the pipeline; every section when there was no file. ``hsc run`` prints them
    (see :func:`defaults_note`), so that a section missing by mistake does not go unnoticed.
    Example: a params.yaml with only ``ingest: {workers: 2}`` -> every section but ``ingest``.
    """
    return list(params.on_defaults)


def defaults_note(params: Params) -> str | None:
    """One line naming the sections on defaults, or None when the file gives every section."""
    names = sections_on_defaults(params)
    if not names:
        return None
    where = params.source if params.source is not None else DEFAULT_PARAMS
    if len(names) == len(section_models()):
        return f"every section runs on its defaults ({where} {'has none' if params.source else 'not found'})"
    return f"section(s) not in {where}, running on defaults: {', '.join(names)}"


def stage_params(stage: str, path: str | Path | None = None) -> StageConfig:
    """Only the section of ``stage`` (what a stage function should receive)."""
    return getattr(load_params(path), stage)


def flow_yaml(value: Any) -> str:
    """``value`` as one line of flow-style YAML, mappings in the order given.

    PyYAML sorts mapping keys unless told not to (``within: {ff: ..., hcr: ...}``): the order of
    ``design.within`` is the order of the analyses' factors, so a writer that reorders it
    changes what a lab's edited file means. Nothing written here is sorted.

    Parameters
    ----------
    value : Any
        A JSON-like value (``model_dump(mode="json")``).

    Returns
    -------
    str
        The value's YAML text without the document end marker, e.g. ``{hcr: [R4L4, R3L5], ff: [0.5, 0.92]}``.
    """
    text = yaml.safe_dump(value, default_flow_style=True, sort_keys=False, width=10_000).strip()
    return text.removesuffix("...").strip()


def _overridden(name: str, values: dict[str, Any], overrides: dict[str, Any] | None) -> dict[str, Any]:
    """``values`` of section ``name`` with the keys of ``overrides[name]`` replaced (in place of order)."""
    replace = (overrides or {}).get(name) or {}
    unknown = sorted(set(replace) - set(values))
    if unknown:
        raise ValueError(f"defaults_yaml: {name} has no option(s) {', '.join(unknown)}")
    return {key: replace.get(key, value) for key, value in values.items()}


def defaults_yaml(overrides: dict[str, dict[str, Any]] | None = None) -> str:
    """params.yaml text with every option at its default, each preceded by its description.

    Sections are written in :func:`section_models` order, options in the order their model
    declares them, and every mapping value (``design.within``, nested models, ...) in the
    order it has: a reader of the file sees the order the analyses use.

    Parameters
    ----------
    overrides : dict, optional
        ``{section: {option: value}}`` written instead of the defaults, in the option's own
        place (``hsc init`` writes ``design.roles`` of its example factors and
        ``sim.enabled: false``); an option the section does not have is a ValueError. The
        result is validated by :func:`parse_params`, so an invalid override fails here.

    Returns
    -------
    str
        The text of a complete, documented params.yaml.
    """
    unknown = sorted(set(overrides or {}) - set(_sections()))
    if unknown:
        raise ValueError(f"defaults_yaml: no section(s) {', '.join(unknown)}")
    out = []
    for name, model in _sections().items():
        doc = (model.__doc__ or "").strip().splitlines()
        out.append(f"# {doc[0]}" if doc else f"# {name}")
        out.append(f"{name}:")
        values = _overridden(name, model().model_dump(mode="json"), overrides)
        if not values:
            out[-1] = f"{name}: {{}}"
        for key, field in model.model_fields.items():
            if field.description:
                out.append(f"  # {field.description}")
            out.append(f"  {key}: {flow_yaml(values[key])}")
        out.append("")
    text = "\n".join(out)
    if overrides:
        parse_params(read_yaml(text, "defaults_yaml"), "defaults_yaml")  # an override must be a valid value
    return text


def write_defaults(path: str | Path = DEFAULT_PARAMS, overrides: dict[str, dict[str, Any]] | None = None) -> Path:
    """Regenerate params.yaml from the stage config models (atomically).

    Parameters
    ----------
    path : str or Path
        The file written.
    overrides : dict, optional
        As for :func:`defaults_yaml`.

    Returns
    -------
    Path
        ``path``.
    """
    from pipeline.io import write_text

    return write_text(defaults_yaml(overrides), path)


if __name__ == "__main__":  # python -m pipeline.config --write
    import sys

    if "--write" in sys.argv:
        print(f"wrote {write_defaults()}")
    else:
        print(defaults_yaml())
