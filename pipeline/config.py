"""One typed, validated configuration: ``params.yaml``.

Each stage owns one section, modelled by a ``Config`` class in ``pipeline/<stage>/config.py``
(defaults and a description for every option). :func:`load_params` validates the whole file:
an unknown or misspelt key, or a value of the wrong type, is an error naming the key.
A stage receives only its own section (:func:`stage_params`), which is also the list of keys
its DVC stage declares under ``params:`` so that changing an option re-runs only the stages
that read it.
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
        "figures": FiguresConfig,
        "synth": SynthConfig,
        "report": ReportConfig,
    }


def section_models() -> dict[str, type[StageConfig]]:
    """The section name -> config model mapping (for documentation and tests)."""
    return _sections()


class Params:
    """All sections of params.yaml, validated. Access a section as an attribute."""

    def __init__(self, sections: dict[str, StageConfig], source: Path | None = None) -> None:
        self._sections = sections
        self.source = source

    def __getattr__(self, name: str) -> StageConfig:
        try:
            return self.__dict__["_sections"][name]
        except KeyError:
            raise AttributeError(name) from None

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
    params = Params(sections)
    _check_across_sections(params, source)
    return params


def _check_across_sections(params: Params, source: str) -> None:
    """Facts that several sections state must agree (each stage reads only its own section)."""
    v_vehicle, v_road = params.sim.vehicle.V, params.road.speed_mps
    if abs(v_vehicle - v_road) > 1e-9:
        raise PipelineError(
            f"sim.vehicle.V ({v_vehicle}) and road.speed_mps ({v_road}) differ",
            file=source,
            hint="the driving speed is one fact: the segmentation, the reference trajectories and the simulation must use the same; set both",
        )


def load_params(path: str | Path | None = None) -> Params:
    """Read and validate ``params.yaml`` (defaults for absent sections or keys)."""
    path = Path(path) if path is not None else DEFAULT_PARAMS
    if not path.exists():
        if path == DEFAULT_PARAMS:
            return parse_params({}, "defaults")
        raise PipelineError("parameter file not found", file=path)
    try:
        raw = yaml.safe_load(path.read_text(encoding="utf-8"))
    except yaml.YAMLError as err:
        raise PipelineError(f"not valid YAML: {err}", file=path) from None
    params = parse_params(raw, str(path))
    params.source = path
    return params


def stage_params(stage: str, path: str | Path | None = None) -> StageConfig:
    """Only the section of ``stage`` (what a stage function should receive)."""
    return getattr(load_params(path), stage)


def defaults_yaml() -> str:
    """params.yaml text with every option at its default, each preceded by its description."""
    out = []
    for name, model in _sections().items():
        doc = (model.__doc__ or "").strip().splitlines()
        out.append(f"# {doc[0]}" if doc else f"# {name}")
        out.append(f"{name}:")
        values = model().model_dump(mode="json")
        if not values:
            out[-1] = f"{name}: {{}}"
        for key, field in model.model_fields.items():
            if field.description:
                out.append(f"  # {field.description}")
            value = values[key]
            text = yaml.safe_dump(value, default_flow_style=True, width=10_000).strip()
            if text.endswith("\n..."):
                text = text[: -len("\n...")]
            text = text.removesuffix("...").strip()
            out.append(f"  {key}: {text}")
        out.append("")
    return "\n".join(out)


def write_defaults(path: str | Path = DEFAULT_PARAMS) -> Path:
    """Regenerate params.yaml from the stage config models (atomically)."""
    from pipeline.io import write_text

    return write_text(defaults_yaml(), path)


if __name__ == "__main__":  # python -m pipeline.config --write
    import sys

    if "--write" in sys.argv:
        print(f"wrote {write_defaults()}")
    else:
        print(defaults_yaml())
