"""File edge of the hcr stage: day-1 runs + curve classes -> reference-trajectory files.

The references are the levels of the design's reference factor (``design.roles.reference``,
in the demo ``hcr``): the index and the optimality table name each reference by that
factor's level, in a column named by the factor. Without a reference role the stage builds
nothing and says why (:data:`NOTES_NAME`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from pipeline.errors import PipelineError
from pipeline.experiment import level_text
from pipeline.hcr.profiles import (
    DIRECTIONS,
    CurveProfiles,
    Profile,
    centreline_profiles,
    class_average_profile,
    curve_profiles,
    parse_pair,
    personalised_profile,
    profile_grid,
    road_reference,
)

def index_columns(reference: str) -> list[str]:
    """Columns of the stage's ``index.csv``: the reference factor's level (column named by the
    factor, e.g. ``hcr``), then what was built and from how many curves."""
    return [reference, "kind", "participant", "file", "status", "left_n_curves", "left_n_drivers",
            "right_n_curves", "right_n_drivers"]


#: The level the personalised references stand for (one per driver), as the design names it.
PERSONALISED = "Personalised"
#: The reference of zero offset (also every class-4 direction of a class pair).
CENTRELINE = "centreline"
#: Notes in the output folder: why the references were not built (absent when they were).
NOTES_NAME = "notes.txt"

#: Bump when the profile of the same run and parameters changes, so earlier rows are redone.
PROFILES_VERSION = 2
#: Columns of one curve's row in the profile cache, before its lateral values (one column per grid point).
PROFILE_META = ["participant", "day", "haptic", "trial", "training", "run_id", "synthetic", "curve", "direction"]


def personalised_level(levels) -> object | None:
    """The level of the reference factor that stands for the personalised references: the one
    named ``Personalised`` (:func:`pipeline.experiment.same_level`), or None."""
    from pipeline.experiment import same_level

    return next((level for level in levels or [] if same_level(level, PERSONALISED)), None)


def derived_class_pairs(levels) -> list[str]:
    """The reference levels that are class pairs ``R<right>L<left>`` (classes 1..7), in order:
    the class-average references to build when ``hcr.class_pairs`` is null.

    Examples
    --------
    >>> derived_class_pairs(["R4L4", "R3L5", "R2L1", "Personalised"])
    ['R4L4', 'R3L5', 'R2L1']
    >>> derived_class_pairs(["inner", "centre", "outer"])
    []
    """
    import re

    from pipeline.classify.drivers import CLASS_PAIR_PATTERN

    return [str(level) for level in levels or [] if re.fullmatch(CLASS_PAIR_PATTERN, str(level))]


def class_pairs_of(cfg: Any, levels) -> list[str]:
    """The class pairs whose class-average reference is built: ``cfg.class_pairs`` when given,
    else :func:`derived_class_pairs` of the reference factor's ``levels``."""
    pairs = getattr(cfg, "class_pairs", None)
    return list(pairs) if pairs is not None else derived_class_pairs(levels)


def _grid_columns(n_grid: int) -> list[str]:
    return [f"lateral_{k:04d}" for k in range(n_grid)]


def _profile_rows(path: Path, shared: tuple) -> dict:
    """One row per curve of one day-1 run: :data:`PROFILE_META`, then its lateral profile
    (run rows, :func:`pipeline.cache.stack_rows`)."""
    from pipeline.schema import read_run_arrays
    from pipeline.segment import segment_columns, segment_run

    grid, segment_cfg, road = shared
    channels, meta = read_run_arrays(path, columns=["t", "station", "lateral"]
                                     + (["curvature"] if segment_cfg.source == "curvature" else []))
    seg = segment_columns(channels, segment_cfg, road)
    if seg is None:
        seg = segment_run(channels, segment_cfg, road)
    profiles = curve_profiles(channels, seg, grid)
    columns = {"curve": np.asarray(seg["curve"]), "direction": np.asarray(seg["direction"], dtype=object)}
    columns.update(zip(_grid_columns(grid.size), profiles.T))
    row = {"participant": meta.participant, "day": meta.day, "haptic": meta.haptic, "trial": meta.trial,
           "training": meta.training, "run_id": meta.run_id, "synthetic": meta.synthetic}
    return {"meta": row, "columns": columns}


def day1_profile_rows(run_files: list[Path], grid: np.ndarray, segment_cfg: Any, road: Any,
                      previous: pd.DataFrame | None = None) -> pd.DataFrame:
    """Every curve of the day-1 measured runs with its lateral profile on ``grid`` (one row per
    curve, a ``run_key`` column last). Rows of ``previous`` (an earlier result) whose run's
    content key (ingest key, grid, segmentation parameters, road) is unchanged are reused."""
    from pipeline.cache import map_runs_reusing, run_keys, stack_rows
    from pipeline.schema import read_run_meta

    day1 = []
    for path in run_files:
        meta = read_run_meta(path)
        if not meta.haptic and not meta.training:
            day1.append(path)
    if not day1:
        raise PipelineError("no day-1 measured runs among the canonical runs", hint="ingest day-1 runs first")
    keys = run_keys(day1, np.asarray(grid, dtype=float).tolist(), segment_cfg.model_dump(mode="json"),
                    road.curves.to_json(), PROFILES_VERSION)
    (parts,), _ = map_runs_reusing(_profile_rows, day1, keys, previous, desc="hcr profiles",
                                   shared=(np.asarray(grid, dtype=float), segment_cfg, road))
    return stack_rows(parts)


def day1_profiles(run_files: list[Path], curves: pd.DataFrame, grid: np.ndarray, segment_cfg: Any, road: Any,
                  previous: pd.DataFrame | None = None) -> tuple[CurveProfiles, pd.DataFrame]:
    """Profiles of every curve of the day-1 measured runs, with their class from ``curves``.

    Returns the profiles and the rows of :func:`day1_profile_rows` (to pass as ``previous``
    next time).
    """
    from pipeline.cache import RUN_KEY

    rows = day1_profile_rows(run_files, grid, segment_cfg, road, previous)
    table = rows[PROFILE_META + [RUN_KEY]].copy()
    cls = curves.set_index(["run_id", "curve"])["class"]
    key = pd.MultiIndex.from_arrays([table["run_id"], table["curve"]])
    table["class"] = cls.reindex(key).fillna(0).astype(int).to_numpy()  # not classified = unusable
    lateral = rows[_grid_columns(np.asarray(grid).size)].to_numpy(dtype=float)
    return CurveProfiles(table, grid, lateral), rows


def build_references(profiles: CurveProfiles, driver_classes: pd.DataFrame, cfg: Any, road: Any = None, sim_cfg: Any = None,
                     class_source: tuple[CurveProfiles, pd.DataFrame] | None = None, reference: str = "reference",
                     levels: list | None = None) -> tuple[dict[str, dict[str, Profile]], pd.DataFrame]:
    """Direction profiles of the centreline, the class pairs and every participant.

    The centreline follows ``cfg.centreline`` (``driver_model`` needs ``road`` and the
    ``sim_cfg`` section) and stands for every class-4 direction of a class pair. The class
    pairs are ``cfg.class_pairs``, or when null the ``levels`` of the reference factor that are
    class pairs (:func:`class_pairs_of`). The class averages come from ``class_source``
    (profiles and driver classes of earlier day-1 runs, ``hcr.class_average_source: PATH``)
    when given, else from ``profiles`` / ``driver_classes``; the personalised HCRs always from
    ``profiles``.

    Returns ``{name: {"left": Profile, "right": Profile}}`` and an index table
    (:func:`index_columns`, its first column named ``reference``: the reference factor; the
    level each file stands for, ``centreline`` for the centreline, the factor's personalised
    level or ``Personalised`` for the drivers' own) with a status per HCR (``ok`` or why it
    could not be built).
    """
    grid = profiles.station_rel_m
    centre = centreline_profiles(grid, cfg.centreline, road, sim_cfg)
    built: dict[str, dict[str, Profile]] = {"centreline": centre}
    index = [{reference: CENTRELINE, "kind": "centreline", "participant": "", "status": "ok"}]
    class_profiles, class_drivers = class_source if class_source is not None else (profiles, driver_classes)
    for pair in class_pairs_of(cfg, levels):
        classes = parse_pair(pair)
        try:
            built[f"class_{pair}"] = {
                d: centre[d] if classes[d] == 4 else class_average_profile(class_profiles, class_drivers, d, classes[d])
                for d in DIRECTIONS}
            index.append({reference: pair, "kind": "class_average", "participant": "", "status": "ok"})
        except PipelineError as err:
            index.append({reference: pair, "kind": "class_average", "participant": "", "status": err.message})
    personal = personalised_level(levels)
    personal = PERSONALISED if personal is None else level_text(personal)
    for participant in sorted(profiles.curves["participant"].astype(str).unique()):
        try:
            built[f"personalised_p{participant}"] = {d: personalised_profile(profiles, participant, d) for d in DIRECTIONS}
            index.append({reference: personal, "kind": "personalised", "participant": participant, "status": "ok"})
        except PipelineError as err:
            index.append({reference: personal, "kind": "personalised", "participant": participant, "status": err.message})
    table = pd.DataFrame(index)
    names = [("centreline" if k == "centreline" else f"class_{h}" if k == "class_average" else f"personalised_p{p}")
             for h, k, p in zip(table[reference], table["kind"], table["participant"])]
    table["file"] = [f"{n}.parquet" if n in built else "" for n in names]
    for d in DIRECTIONS:
        table[f"{d}_n_curves"] = [built[n][d].n_curves if n in built else 0 for n in names]
        table[f"{d}_n_drivers"] = [built[n][d].n_drivers if n in built else 0 for n in names]
    return built, table[index_columns(reference)]


def profiles_long(built: dict[str, dict[str, Profile]]) -> pd.DataFrame:
    """All direction profiles in one long table (``name, direction, station_rel_m, lateral_m``)."""
    parts = []
    for name, by_dir in built.items():
        for d, prof in by_dir.items():
            parts.append(pd.DataFrame({"name": name, "direction": d, "station_rel_m": prof.station_rel_m,
                                       "lateral_m": prof.lateral_m, "n_curves": prof.n_curves,
                                       "n_drivers": prof.n_drivers}))
    return pd.concat(parts, ignore_index=True)


def earlier_day1_source(folder: str | Path, grid: np.ndarray, segment_cfg: Any, classify_cfg: Any, road: Any,
                        road_cfg: Any) -> tuple[CurveProfiles, pd.DataFrame]:
    """Profiles and driver classes of the day-1 runs in ``folder`` (``hcr.class_average_source: PATH``).

    ``folder`` holds canonical runs (``hsc ingest`` output, its ``index.csv`` or every
    ``*.parquet``) of an earlier experiment; they are segmented and classified here with the
    ``segment`` and ``classify`` sections, as the current day 1 is.
    """
    from pipeline.classify.drivers import driver_classes
    from pipeline.classify.tables import classify_runs
    from pipeline.schema import list_runs

    folder = Path(folder)
    if not folder.is_dir():
        raise PipelineError("folder of earlier day-1 runs not found", file=folder, column="hcr.class_average_source",
                            hint="give a folder of canonical runs (hsc ingest --out-dir), or day1")
    files = list_runs(folder)
    curves = classify_runs(files, classify_cfg, segment_cfg, road, road_cfg)
    profiles, _ = day1_profiles(files, curves, grid, segment_cfg, road)
    return profiles, driver_classes(curves, classify_cfg.dominant_tie)


def run_hcr(curves_file: str | Path, runs_dir: str | Path, out_dir: str | Path, cfg: Any, segment_cfg: Any,
            road: Any, road_cfg: Any, vehicle: Any, profiles_cache: str | Path | None = None,
            reuse: bool = True, classify_cfg: Any = None, sim_cfg: Any = None,
            optimality_out: str | Path | None = None, tlc_cap_s: float = 20.0,
            design: Any = None) -> dict[str, Any]:
    """Build and write every HCR: ``<out_dir>/<name>.parquet``, ``profiles.csv``, ``index.csv``.

    The references are those of the design's reference factor (``design.roles.reference``;
    ``design`` = ``params.design``, default :class:`pipeline.experiment.DesignConfig`): its
    class-pair levels (or ``hcr.class_pairs``), its personalised level, and the centreline.
    Without a reference role nothing is built: the stage's earlier outputs are removed and
    ``<out_dir>/notes.txt`` (:data:`NOTES_NAME`) says why in one line, which is also returned
    under ``notes`` (with an empty ``index``, ``profiles`` and ``optimality``); with one, a
    stale notes file is removed.

    ``profiles_cache`` (pickled rows, :func:`pipeline.cache.write_rows`; default ``day1_profiles.pkl`` of the stage's cache folder,
    :func:`pipeline.cache.stage_cache` ``("hcr")``): the day-1 curve profiles of every run with
    its content key; read (with ``reuse``) to reuse the profiles of unchanged runs, and rewritten.
    ``classify_cfg`` (the classify section; default its defaults) classifies the earlier
    day-1 runs of ``hcr.class_average_source: PATH``; ``sim_cfg`` (the sim section; default
    its defaults with ``vehicle``) drives the ``hcr.centreline: driver_model`` centreline.
    ``optimality_out``: where to write the minimum TLC and maximum lateral acceleration of
    every reference (:func:`optimality_table`; TLC capped at ``tlc_cap_s``, metrics.tlc_cap_s).
    """
    from pipeline.cache import OutputRecord, content_key, read_previous, stage_cache, value_key, write_rows
    from pipeline.classify.tables import read_curves, write_notes
    from pipeline.experiment import DesignConfig
    from pipeline.io import write_csv
    from pipeline.schema import list_runs

    design = design if design is not None else DesignConfig()
    out_dir = Path(out_dir)
    reference = design.reference_factor
    if reference is None:
        note = ("no reference trajectories (class-average, personalised, centreline), their optimality table "
                "and figure: design.roles.reference is null, so no within factor is the reference trajectory")
        _remove_outputs(out_dir, optimality_out)
        out_dir.mkdir(parents=True, exist_ok=True)
        write_notes([note], out_dir / NOTES_NAME)
        return {"index": pd.DataFrame(columns=index_columns("reference")), "profiles": pd.DataFrame(),
                "optimality": pd.DataFrame(), "notes": [note]}
    levels = list(design.within[reference])
    curves_file = Path(curves_file)
    classes_file = curves_file.with_name("driver_classes.csv")
    for f in (curves_file, classes_file):
        if not f.exists():
            raise PipelineError("classification table not found", file=f, hint="run `hsc classify` first")
    curves = read_curves(curves_file, design)
    driver_classes = pd.read_csv(classes_file, dtype={"participant": str})
    files = list_runs(runs_dir)
    grid = profile_grid(cfg.grid_step_m, road_cfg.speed_mps, segment_cfg.prepositioning_s, segment_cfg.curve_s)
    if profiles_cache is None:
        profiles_cache = stage_cache("hcr") / "day1_profiles.pkl"
    previous = read_previous(profiles_cache) if reuse else None
    profiles, rows = day1_profiles(files, curves, grid, segment_cfg, road, previous)
    write_rows(rows, profiles_cache)
    if sim_cfg is None:
        from pipeline.sim.config import Config as SimConfig

        sim_cfg = SimConfig(vehicle=vehicle)
    class_source = None
    if cfg.class_average_source != "day1":
        if classify_cfg is None:
            from pipeline.classify.config import Config as ClassifyConfig

            classify_cfg = ClassifyConfig()
        class_source = earlier_day1_source(cfg.class_average_source, grid, segment_cfg, classify_cfg, road, road_cfg)
    built, index = build_references(profiles, driver_classes, cfg, road, sim_cfg, class_source,
                                    reference=reference, levels=levels)
    # a reference is remade only when its profiles (or the road, parameters, code) changed:
    # adding a driver changes the class averages and adds one personalised reference
    record = OutputRecord(out_dir / ".references.json", force=not reuse)
    common = value_key("hcr reference", road, cfg, vehicle, road_cfg.speed_mps)  # the profiles carry the rest
    keys = {}
    todo = []
    for name, by_dir in built.items():
        target = out_dir / f"{name}.parquet"
        key = keys[name] = content_key(common, value_key(by_dir["left"], by_dir["right"]))
        if record.current(name, key, [target]):
            record.keep(name, key, [target])
        else:
            todo.append((name, key, target))
    from pipeline.parallel import map_runs

    # every reference of a cold run is ~10 ms of derivatives plus its file: in parallel, the
    # derivatives' scipy.signal (~1 s to import) imported once here rather than in each worker
    if len(todo) >= 8 and cfg.derivative_window_m > 0:
        import scipy.signal  # noqa: F401
    written = map_runs(_write_reference, [(built[name], target) for name, _, target in todo], desc="references",
                       progress=False, workers=1 if len(todo) < 8 else 0,
                       shared=(road, cfg, vehicle, road_cfg.speed_mps))
    for (name, key, _), target in zip(todo, written):
        record.made(name, key, [target])
    record.close()
    optimality = optimality_table(built, index, out_dir, road, road_cfg, cap_s=tlc_cap_s, reference=reference,
                                  levels=levels, reference_keys=keys if reuse else None)
    long = profiles_long(built)
    long["synthetic"] = bool(profiles.curves["synthetic"].any())
    write_csv(long, out_dir / "profiles.csv")
    write_csv(index, out_dir / "index.csv")
    write_notes([], out_dir / NOTES_NAME)
    if optimality_out is not None:
        write_csv(optimality.assign(synthetic=long["synthetic"].iloc[0]), optimality_out)
    return {"index": index, "profiles": long, "optimality": optimality, "notes": []}


def _remove_outputs(out_dir: Path, optimality_out: str | Path | None) -> None:
    """Remove what an earlier run of the stage wrote (its references, tables, record and the
    optimality table), so that no stale reference outlives the role that made it."""
    if optimality_out is not None:
        Path(optimality_out).unlink(missing_ok=True)
    if not out_dir.is_dir():
        return
    listed = []
    try:
        listed = [f for f in pd.read_csv(out_dir / "index.csv", dtype=str)["file"].dropna() if f]
    except (OSError, ValueError, KeyError):
        pass
    # only the stage's own files: the references its index lists and its fixed names
    for name in {*listed, "profiles.csv", "index.csv", ".references.json"}:
        (out_dir / Path(name).name).unlink(missing_ok=True)


def _write_reference(job: tuple, shared: tuple) -> Path:
    by_dir, target = job
    road, cfg, vehicle, speed_mps = shared
    from pipeline.io import write_parquet

    return write_parquet(road_reference(by_dir["left"], by_dir["right"], road, cfg, vehicle=vehicle, speed_mps=speed_mps), target)


def optimality_table(built: dict[str, dict[str, Profile]], index: pd.DataFrame, out_dir: Path, road: Any, road_cfg: Any,
                     cap_s: float = 20.0, reference: str = "reference", levels: list | None = None,
                     reference_keys: dict[str, str] | None = None) -> pd.DataFrame:
    """Minimum TLC and maximum lateral acceleration per built reference and direction (hcr_optimality.csv).

    One row per reference file of ``out_dir`` and direction (:mod:`pipeline.hcr.optimality`,
    :func:`~pipeline.hcr.optimality.optimality_columns`): the reference factor's level as the
    index names it (column ``reference``, the factor's name: the class pair, ``Personalised``
    or ``centreline``), ``participant`` (personalised ones), ``reference_file`` (the file's
    stem), ``direction``, ``min_tlc_s``, ``max_lat_acc_mps2``. The personalised references are
    left out when ``levels`` (the reference factor's levels; None = not known) has no
    personalised level (:func:`personalised_level`): the design drives none.
    ``reference_keys`` (reference name -> content key of its file): the values of a reference
    whose key is unchanged are taken from the stage's cache folder (``optimality.json``)
    instead of reading its file again; adding a driver changes a few references of ~90.
    """
    import json

    from pipeline.cache import content_key, stage_cache
    from pipeline.hcr.optimality import optimality_columns, reference_optimality
    from pipeline.io import write_json

    kept_file = stage_cache("hcr") / "optimality.json"
    kept: dict = {}
    if reference_keys is not None:
        try:
            kept = json.loads(kept_file.read_text())
            kept = kept if isinstance(kept, dict) else {}
        except (OSError, ValueError):
            kept = {}
    used: dict = {}
    rows = []
    listed = index[index["file"].astype(str) != ""]
    if levels is not None and personalised_level(levels) is None:
        listed = listed[listed["kind"] != "personalised"]
    # the level column under a fixed name: a factor name need not be a valid tuple field
    for r in listed.rename(columns={reference: "level"}).itertuples():
        name = Path(r.file).stem
        extents = {d: (float(p.station_rel_m[0]), float(p.station_rel_m[-1])) for d, p in built[name].items()}
        key = None
        if reference_keys is not None and name in reference_keys:
            key = content_key("optimality", reference_keys[name], extents, road_cfg.speed_mps, road_cfg.lane_width_m,
                              road_cfg.car_width_m, cap_s)
        values = kept.get(key) if key is not None else None
        if not isinstance(values, dict):
            ref = pd.read_parquet(out_dir / r.file, columns=["station", "lateral", "path_curvature"])
            values = reference_optimality(ref, road, extents, road_cfg.speed_mps, road_cfg.lane_width_m, road_cfg.car_width_m, cap_s)
            values = {d: [float(tlc), float(acc)] for d, (tlc, acc) in values.items()}
        if key is not None:
            used[key] = values
        for direction, (tlc, acc) in values.items():
            rows.append({reference: getattr(r, "level"), "participant": r.participant, "reference_file": name,
                         "direction": direction, "min_tlc_s": tlc, "max_lat_acc_mps2": acc})
    if reference_keys is not None and used != kept:
        try:
            kept_file.parent.mkdir(parents=True, exist_ok=True)
            write_json(used, kept_file)
        except OSError:  # only a cache
            pass
    return pd.DataFrame(rows, columns=optimality_columns(reference))
