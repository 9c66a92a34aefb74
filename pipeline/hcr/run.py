"""File edge of the hcr stage: day-1 runs + curve classes -> reference-trajectory files."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from pipeline.errors import PipelineError
from pipeline.hcr.hcr import (
    DIRECTIONS,
    CurveProfiles,
    Profile,
    centreline_profile,
    class_average_profile,
    curve_profiles,
    parse_pair,
    personalised_profile,
    profile_grid,
    road_reference,
)

INDEX_COLUMNS = ["hcr", "kind", "participant", "file", "status", "left_n_curves", "left_n_drivers",
                 "right_n_curves", "right_n_drivers"]


def day1_profiles(run_files: list[Path], curves: pd.DataFrame, grid: np.ndarray, segment_cfg: Any, road: Any) -> CurveProfiles:
    """Profiles of every curve of the day-1 measured runs, with their class from ``curves``."""
    from pipeline.schema import read_run, read_run_meta
    from pipeline.segment import segment_run

    rows, mats = [], []
    for path in run_files:
        meta = read_run_meta(path)
        if meta.day != 1 or meta.training:
            continue
        df, _ = read_run(path, columns=["t", "station", "lateral"] + (["curvature"] if segment_cfg.source == "curvature" else []))
        seg = segment_run(df, segment_cfg, road)
        mats.append(curve_profiles(df, seg, grid))
        rows.append(pd.DataFrame({"participant": meta.participant, "day": meta.day, "trial": meta.trial,
                                  "training": meta.training, "run_id": meta.run_id, "synthetic": meta.synthetic,
                                  "curve": seg["curve"].to_numpy(), "direction": seg["direction"].to_numpy()}))
    if not rows:
        raise PipelineError("no day-1 measured runs among the canonical runs", hint="ingest day-1 runs first")
    table = pd.concat(rows, ignore_index=True)
    cls = curves.set_index(["run_id", "curve"])["class"]
    key = pd.MultiIndex.from_arrays([table["run_id"], table["curve"]])
    table["class"] = cls.reindex(key).fillna(0).astype(int).to_numpy()  # not classified = unusable
    return CurveProfiles(table, grid, np.vstack(mats))


def build_references(profiles: CurveProfiles, driver_classes: pd.DataFrame, cfg: Any) -> tuple[dict[str, dict[str, Profile]], pd.DataFrame]:
    """Direction profiles of the centreline, the class pairs and every participant.

    Returns ``{name: {"left": Profile, "right": Profile}}`` and an index table with a status
    per HCR (``ok`` or why it could not be built).
    """
    grid = profiles.station_rel_m
    built: dict[str, dict[str, Profile]] = {"centreline": {d: centreline_profile(grid) for d in DIRECTIONS}}
    index = [dict(hcr="centreline", kind="centreline", participant="", status="ok")]
    for pair in cfg.class_pairs:
        classes = parse_pair(pair)
        try:
            built[f"class_{pair}"] = {
                d: centreline_profile(grid) if (classes[d] == 4 and cfg.class4_is_centreline)
                else class_average_profile(profiles, driver_classes, d, classes[d]) for d in DIRECTIONS}
            index.append(dict(hcr=pair, kind="class_average", participant="", status="ok"))
        except PipelineError as err:
            index.append(dict(hcr=pair, kind="class_average", participant="", status=err.message))
    for participant in sorted(profiles.curves["participant"].astype(str).unique()):
        try:
            built[f"personalised_p{participant}"] = {d: personalised_profile(profiles, participant, d) for d in DIRECTIONS}
            index.append(dict(hcr="Personalised", kind="personalised", participant=participant, status="ok"))
        except PipelineError as err:
            index.append(dict(hcr="Personalised", kind="personalised", participant=participant, status=err.message))
    table = pd.DataFrame(index)
    names = [("centreline" if k == "centreline" else f"class_{h}" if k == "class_average" else f"personalised_p{p}")
             for h, k, p in zip(table["hcr"], table["kind"], table["participant"])]
    table["file"] = [f"{n}.parquet" if n in built else "" for n in names]
    for d in DIRECTIONS:
        table[f"{d}_n_curves"] = [built[n][d].n_curves if n in built else 0 for n in names]
        table[f"{d}_n_drivers"] = [built[n][d].n_drivers if n in built else 0 for n in names]
    return built, table[INDEX_COLUMNS]


def profiles_long(built: dict[str, dict[str, Profile]]) -> pd.DataFrame:
    """All direction profiles in one long table (``name, direction, station_rel_m, lateral_m``)."""
    parts = []
    for name, by_dir in built.items():
        for d, prof in by_dir.items():
            parts.append(pd.DataFrame({"name": name, "direction": d, "station_rel_m": prof.station_rel_m,
                                       "lateral_m": prof.lateral_m, "n_curves": prof.n_curves,
                                       "n_drivers": prof.n_drivers}))
    return pd.concat(parts, ignore_index=True)


def run_hcr(curves_file: str | Path, runs_dir: str | Path, out_dir: str | Path, cfg: Any, segment_cfg: Any,
            road: Any, road_cfg: Any, vehicle: Any) -> dict[str, Any]:
    """Build and write every HCR: ``<out_dir>/<name>.parquet``, ``profiles.csv``, ``index.csv``."""
    from pipeline.io import write_csv, write_parquet

    curves_file = Path(curves_file)
    classes_file = curves_file.with_name("driver_classes.csv")
    for f in (curves_file, classes_file):
        if not f.exists():
            raise PipelineError("classification table not found", file=f, hint="run `hsc classify` first")
    curves = pd.read_csv(curves_file, dtype={"participant": str, "run_id": str})
    driver_classes = pd.read_csv(classes_file, dtype={"participant": str})
    from pipeline.schema import list_runs

    files = list_runs(runs_dir)
    grid = profile_grid(cfg.grid_step_m, road_cfg.speed_mps, segment_cfg.prepositioning_s, segment_cfg.curve_s)
    profiles = day1_profiles(files, curves, grid, segment_cfg, road)
    built, index = build_references(profiles, driver_classes, cfg)
    out_dir = Path(out_dir)
    for name, by_dir in built.items():
        ref = road_reference(by_dir["left"], by_dir["right"], road, cfg, vehicle=vehicle, speed_mps=road_cfg.speed_mps)
        write_parquet(ref, out_dir / f"{name}.parquet")
    long = profiles_long(built)
    long["synthetic"] = bool(profiles.curves["synthetic"].any())
    write_csv(long, out_dir / "profiles.csv")
    write_csv(index, out_dir / "index.csv")
    return {"index": index, "profiles": long, "n_curves_used": int(np.isfinite(profiles.lateral_m).all(axis=1).sum())}
