"""The demo's params.yaml shrunk to a tiny synthetic experiment (a two-curve road), for workflow tests."""

from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[2]


def tiny_params(n_day1: int, n_day2_per_group: int, **sections) -> dict:
    """The demo params with synth scale ``tiny``: ``n_day1`` drivers, ``n_day2_per_group`` per group; ``sections`` update sections."""
    params = yaml.safe_load((ROOT / "params.yaml").read_text())
    params["synth"]["scales"]["tiny"] = {"class_mix": {"R2L1": 0.5, "R3L5": 0.5}, "directions": "LR", "n_day1": n_day1,
                                         "n_day2_cutters": n_day2_per_group, "n_day2_r3l5": n_day2_per_group}
    params["synth"]["scale"] = "tiny"
    params["road"]["directions"] = "LR"
    for section, values in sections.items():
        params[section].update(values)
    return params
