"""The synthetic thesis-scale experiment: population, day 1, classification, HCRs, day 2.

Everything produced here is SYNTHETIC (file names, ``runs.csv`` column, ``RunMeta.synthetic``).
:func:`generate_experiment` is deterministic from ``cfg.seed``: every run draws its noise and
curve-to-curve variation from its own :class:`numpy.random.SeedSequence` keyed on
(seed, participant, day, run), so the result does not depend on the worker count or order.

Steps (METHOD.md sections 1, 4, 5):

1. population: each of the day-1 drivers gets an intended class pair (largest-remainder
   allocation of ``class_mix``, shuffled), personal shapes and gains, demographics;
2. day 1: one training and two measured manual runs each, simulated in parallel; every worker
   also segments and classifies its run and samples the HCR curve profiles;
3. classification with the classify stage (dominant class per driver and direction) and the
   day-2 groups chosen by the CLASSIFIED label;
4. HCRs with the hcr stage: class averages of the classified day-1 drivers, personalised
   profiles, centreline, placed on the road (:func:`pipeline.hcr.profiles.road_reference`);
5. day 2: per driver a manual and an R4L4-0.92 training run, then the 8 conditions in an
   order from a 4x4 Latin square over the HCRs (both gains of an HCR in a row).

The generated condition is a reference trajectory the controller follows and its gain
K_LoHS: the manifest (``runs.csv``) and the run metadata name them by the design's roles
(``design.roles.reference`` and ``design.roles.gain``, in the demo ``hcr`` and ``ff``), in the
design's factor order (:func:`runs_columns`).
"""

from __future__ import annotations

import contextlib
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from pipeline.errors import PipelineError
from pipeline.synth.driver import (
    CLASS_SHAPES,
    NEIGHBOUR_CLASSES,
    CurveShape,
    DriverParams,
    SteeringParams,
)

def runs_columns(factors: list[str]) -> list[str]:
    """Columns of the generated ``runs.csv``: the manifest's, with the design's within ``factors``
    (the reference and the gain factor) between ``day`` and ``trial``."""
    return ["file", "participant", "day", *factors, "trial", "training", "synthetic", "group", "order"]


def condition_factors(design: Any) -> tuple[str, str]:
    """The (reference, gain) factors of ``design`` the generator's conditions are levels of.

    The generator's haptic condition is a reference trajectory and a feedforward gain: it needs
    both roles, and no other within factor (it could not give a run a level of it).
    """
    reference, gain = design.reference_factor, design.gain_factor
    if reference is None or gain is None:
        missing = [r for r, f in (("reference", reference), ("gain", gain)) if f is None]
        raise PipelineError(f"the synthetic demo needs design.roles.{' and design.roles.'.join(missing)}: its runs follow a "
                            "reference trajectory with a feedforward gain K_LoHS", column="design.roles",
                            hint="e.g. design.roles: {reference: hcr, gain: ff} (the factors whose levels are the "
                                 "reference trajectories and the gains)")
    other = [f for f in design.factors if f not in (reference, gain)]
    if other:
        raise PipelineError(f"the synthetic demo generates a reference trajectory and a gain per run, no level of "
                            f"{', '.join(other)}", column="design.within",
                            hint="declare only the reference and the gain factor (design.roles) for hsc synth")
    return reference, gain
PARTICIPANT_COLUMNS = ["participant", "group", "intended_right_class", "intended_left_class", "adaptation",
                       "synthetic", "age", "gender", "licence_years"]
GROUP_R3L5, GROUP_CUTTERS = "R3L5", "curve_cutters"


# -- population ------------------------------------------------------------------------------

@dataclass(frozen=True)
class SynthDriver:
    """A synthetic participant: intended classes, personal shape scaling and gains."""

    participant: str
    right_class: int
    left_class: int
    scale_right: np.ndarray  # multiplies (pre, apex, exit) of a class shape
    scale_left: np.ndarray
    onset_right_s: float
    onset_left_s: float
    pre_hold_s: float
    off_class_share: float
    steering: SteeringParams
    adaptation: float


def allocate(mix: dict[str, float], n: int) -> list[str]:
    """``n`` labels in the proportions of ``mix`` (largest-remainder rounding, in mix order)."""
    labels = list(mix)
    w = np.array([mix[k] for k in labels], dtype=float)
    if (w < 0).any() or w.sum() <= 0:
        raise PipelineError("class_mix needs non-negative shares with a positive sum", column="synth.scales.class_mix")
    exact = w / w.sum() * n
    counts = np.floor(exact).astype(int)
    order = np.argsort(-(exact - counts), kind="stable")
    counts[order[: n - counts.sum()]] += 1
    return [lab for lab, c in zip(labels, counts) for _ in range(c)]


def _pair(label: str) -> tuple[int, int]:
    from pipeline.hcr.profiles import parse_pair

    p = parse_pair(label)
    return p["right"], p["left"]


def draw_population(cfg: Any, scale: Any, rng: np.random.Generator) -> tuple[list[SynthDriver], pd.DataFrame]:
    """The day-1 drivers and their demographics table (``age, gender, licence_years``)."""
    labels = allocate(scale.class_mix, scale.n_day1)
    rng.shuffle(labels)
    base = SteeringParams()
    drivers, demo = [], []
    conc = cfg.off_class_concentration
    for i, label in enumerate(labels, start=1):
        rc, lc = _pair(label)
        spread = lambda: 1.0 + rng.uniform(-cfg.gain_spread, cfg.gain_spread)  # noqa: E731
        steering = replace(base, feedback_gain_rad_per_m=base.feedback_gain_rad_per_m * spread(),
                           preview_s=base.preview_s * spread(), noise_rad=base.noise_rad * spread())
        drivers.append(SynthDriver(
            participant=str(i), right_class=rc, left_class=lc,
            scale_right=np.exp(rng.normal(0.0, cfg.driver_offset_sd, 3)),
            scale_left=np.exp(rng.normal(0.0, cfg.driver_offset_sd, 3)),
            onset_right_s=float(rng.uniform(*cfg.onset_range_s)), onset_left_s=float(rng.uniform(*cfg.onset_range_s)),
            pre_hold_s=float(rng.uniform(*cfg.pre_hold_range_s)),
            off_class_share=float(rng.beta(cfg.off_class_mean * conc, (1 - cfg.off_class_mean) * conc)),
            steering=steering, adaptation=float(rng.beta(*cfg.adaptation_beta)),
        ))
        age = int(np.clip(np.round(rng.gamma(4.0, 2.5) + 19), 19, 70))
        demo.append(dict(participant=str(i), age=age, gender=str(rng.choice(["male", "female"], p=[0.7, 0.3])),
                         licence_years=int(np.clip(np.round(rng.uniform(0.1, 1.0) * (age - 18)), 0, age - 18))))
    return drivers, pd.DataFrame(demo)


def curve_shape(driver: SynthDriver, direction: str, cls: int, rng: np.random.Generator, cfg: Any) -> CurveShape:
    """One curve's shape: the class row scaled by the driver's factors, per-curve jitter."""
    row = CLASS_SHAPES.loc[int(cls)]
    scale = driver.scale_left if direction == "left" else driver.scale_right
    onset = driver.onset_left_s if direction == "left" else driver.onset_right_s
    knots = np.array([row.pre_m, row.apex_m, row.exit_m]) * scale + rng.normal(0.0, cfg.curve_jitter_m, 3)
    return CurveShape(pre_m=float(knots[0]), apex_m=float(knots[1]), exit_m=float(knots[2]),
                      onset_s=float(np.clip(onset + rng.normal(0.0, cfg.onset_jitter_s), *cfg.onset_range_s)),
                      pre_hold_s=driver.pre_hold_s, apex_s=float(row.apex_s), exit_s=float(row.exit_s))


def run_driver_params(driver: SynthDriver, road_curves: pd.DataFrame, rng: np.random.Generator, cfg: Any) -> DriverParams:
    """The driver of one run: a shape for every curve (some from a neighbouring class)."""
    shapes = {}
    for row in road_curves.itertuples():
        own = driver.left_class if row.direction == "left" else driver.right_class
        cls = own
        if rng.random() < driver.off_class_share:
            cls = int(rng.choice(NEIGHBOUR_CLASSES[own]))
        shapes[int(row.curve)] = curve_shape(driver, row.direction, cls, rng, cfg)
    first = next(iter(shapes.values()))
    return DriverParams(right=first, left=first, steering=driver.steering, adaptation=driver.adaptation,
                        curve_shapes=shapes)


# -- one run in a worker -----------------------------------------------------------------

_WORKER: dict[str, Any] = {}


def _road(params: Any, directions: str | None):
    """The road section's road, or one with the scale's curve ``directions``."""
    from pipeline.road.geometry import default_road, road_from_config

    if directions is None:
        return road_from_config(params.road)
    return default_road(directions, params.road.radius_m, params.road.clothoid_m, params.road.arc_m, params.road.straight_m)


def _init_worker(params_dict: dict, road_directions: str | None) -> None:
    from pipeline.config import parse_params

    # one BLAS thread per worker: the matrices are small and the workers fill the cores
    # (threadpoolctl is optional: not a dependency of the pipeline)
    with contextlib.suppress(ImportError):
        from threadpoolctl import threadpool_limits

        _WORKER["blas_limit"] = threadpool_limits(1)
    params = parse_params(params_dict)
    _WORKER.update(params=params, road=_road(params, road_directions))


def _simulate_task(task: dict) -> dict:
    """Simulate, write, and (day 1) classify one run; returns small tables only."""
    from pipeline.classify.rules import classify_run, off_road_limit_m
    from pipeline.hcr.profiles import curve_profiles, profile_grid
    from pipeline.schema import RunMeta, write_run
    from pipeline.segment.curves import segment_run
    from pipeline.synth.run_log import Controller, Loop, simulate_run

    params, road = _WORKER["params"], _WORKER["road"]
    cfg = params.synth
    rng = np.random.default_rng(np.random.SeedSequence(task["seed_key"]))
    driver: SynthDriver = task["driver"]
    run_driver = run_driver_params(driver, road.curves, rng, cfg)
    loop = Loop(params.sim, wheel=cfg.wheel, feedforward=cfg.feedforward, k_co_driver=cfg.k_co_driver, k_co_hsc=cfg.k_co_hsc)
    controller = None if task["reference"] is None else Controller(task["reference"], task["gain_level"])
    df = simulate_run(road, run_driver, loop, seed=int(rng.integers(2**31)), controller=controller)
    reference, gain = condition_factors(params.design)
    levels = {reference: task["reference_level"], gain: task["gain_level"]}
    condition = {f: levels[f] for f in params.design.factors}  # in the design's order, as ingest lays it out
    meta = RunMeta(participant=driver.participant, day=task["day"], trial=task["trial"], condition=condition,
                   training=task["training"], synthetic=True, group=task["group"],
                   extra={"generator": "hsc synth", "seed": cfg.seed, "order": task["order"]})
    name = f"synthetic_{meta.run_id}.parquet"
    write_run(df, meta, Path(task["out_dir"]) / name)
    row = dict(file=name, participant=meta.participant, day=meta.day, **condition, trial=meta.trial,
               training=meta.training, synthetic=True, group=meta.group, order=task["order"])
    result = {"run": row, "n_samples": len(df)}
    if task["day"] == 1:
        seg = segment_run(df, params.segment, road)
        curves = classify_run(df, seg, params.classify, off_road_limit_m(params.road, params.classify))
        for key in ("participant", "day", "trial", "training"):
            curves.insert(0, key, row[key])
        curves.insert(0, "run_id", meta.run_id)
        grid = profile_grid(params.hcr.grid_step_m, params.road.speed_mps, params.segment.prepositioning_s, params.segment.curve_s)
        result.update(curves=curves, profiles=curve_profiles(df, seg, grid), grid=grid)
    return result


def _run_tasks(tasks: list[dict], params_dict: dict, directions: str | None, workers: int, desc: str = "synth") -> list[dict]:
    """``_simulate_task`` of every task, in order, with a progress bar (:func:`pipeline.parallel.progress_bar`)."""
    from pipeline.parallel import progress_bar

    if workers <= 1:
        _init_worker(params_dict, directions)
        return [_simulate_task(t) for t in progress_bar(tasks, desc=desc)]
    with ProcessPoolExecutor(max_workers=workers, initializer=_init_worker, initargs=(params_dict, directions)) as pool:
        results = pool.map(_simulate_task, tasks, chunksize=max(1, len(tasks) // (8 * workers)))
        return list(progress_bar(results, desc=desc, total=len(tasks)))


# -- day 2 selection and references ------------------------------------------------------------

def select_day2(labels: pd.DataFrame, n_r3l5: int, n_cutters: int, rng: np.random.Generator) -> tuple[list[str], list[str], list[str]]:
    """Day-2 participants by their CLASSIFIED day-1 label; returns (R3L5, cutters, warnings).

    Cutters: one R1L1 if available, then R2L1, then R2L2 to fill; then any label with both
    classes in {1, 2} (warned). Within a label, the drivers are drawn at random.
    """
    warnings = []
    by_label = {lab: list(rng.permutation(part["participant"].astype(str).to_numpy()))
                for lab, part in labels.groupby("label")}
    r3l5 = by_label.get("R3L5", [])[:n_r3l5]
    if len(r3l5) < n_r3l5:
        warnings.append(f"only {len(r3l5)} drivers classified R3L5 (wanted {n_r3l5})")
    cutters = by_label.get("R1L1", [])[:1]
    for lab in ("R2L1", "R2L2"):
        cutters += by_label.get(lab, [])[: n_cutters - len(cutters)]
    if len(cutters) < n_cutters:
        extra = labels[labels["right_class"].isin([1, 2]) & labels["left_class"].isin([1, 2])
                       & ~labels["participant"].isin(cutters)]["participant"].astype(str).tolist()
        cutters += extra[: n_cutters - len(cutters)]
        warnings.append(f"curve-cutter group filled with other R1/R2 x L1/L2 drivers ({len(cutters)} of {n_cutters})")
    return r3l5, cutters, warnings


def latin_square_order(hcrs: list[str], ff_gains: list[float], index: int) -> list[tuple[str, float]]:
    """Condition order of the ``index``-th day-2 driver: row ``index mod k`` of a balanced
    (Williams) Latin square over the HCRs, both gains of an HCR in a row (gain order alternating
    with the driver)."""
    k = len(hcrs)
    # Williams design first row 0, 1, k-1, 2, k-2, ...: each HCR follows each other once (k even)
    first = [0]
    lo, hi = 1, k - 1
    while len(first) < k:
        first.append(lo); lo += 1
        if len(first) < k:
            first.append(hi); hi -= 1
    row = [(c + index) % k for c in first]
    gains = list(ff_gains) if (index // k) % 2 == 0 else list(ff_gains)[::-1]
    return [(hcrs[r], g) for r in row for g in gains]


def build_references(profiles, classes: pd.DataFrame, hcrs: list[str], participants: list[str], road, params) -> dict:
    """HCR name (or ``Personalised:<id>``) -> road reference DataFrame, from the hcr stage.

    As ``hsc hcr``: the centreline (``hcr.centreline``) stands for every class-4 direction; the
    class averages come from the generated day 1 or, with ``hcr.class_average_source: PATH``,
    from the earlier day-1 runs in PATH.
    """
    from pipeline.hcr.profiles import centreline_profiles, class_average_profile, parse_pair, personalised_profile, road_reference

    hcfg = params.hcr
    refs = {}
    centre = centreline_profiles(profiles.station_rel_m, hcfg.centreline, road, params.sim)
    class_profiles, class_drivers = profiles, classes
    if hcfg.class_average_source != "day1":
        from pipeline.hcr.references import earlier_day1_source

        class_profiles, class_drivers = earlier_day1_source(hcfg.class_average_source, profiles.station_rel_m, params.segment,
                                                            params.classify, road, params.road)

    def direction_profile(label: str, direction: str):
        cls = parse_pair(label)[direction]
        if cls == 4:
            return centre[direction]
        return class_average_profile(class_profiles, class_drivers, direction, cls)

    def reference(left, right):
        return road_reference(left, right, road, hcfg, params.sim.vehicle, params.road.speed_mps)[["station", "lateral", "psi", "steer"]]

    for name in hcrs:
        if name == "Personalised":
            for p in participants:
                refs[f"Personalised:{p}"] = reference(personalised_profile(profiles, p, "left"), personalised_profile(profiles, p, "right"))
        else:
            refs[name] = reference(direction_profile(name, "left"), direction_profile(name, "right"))
    return refs


# -- the experiment ------------------------------------------------------------------------

def generate_experiment(params: Any, out_dir: str | Path, scale: str | None = None, seed: int | None = None,
                        workers: int | None = None) -> pd.DataFrame:
    """Generate and write the labelled synthetic experiment; returns the runs manifest.

    Parameters
    ----------
    params : the validated :class:`pipeline.config.Params` (sections synth, sim, road, segment,
        classify, hcr are read).
    out_dir : folder of the output (``*.parquet``, ``runs.csv``, ``participants.csv``,
        ``intended_classes.csv``, ``day1_classes.csv``, ``README.txt``).
    scale, seed, workers : override ``synth.scale``, ``synth.seed``, ``synth.workers``.

    Returns
    -------
    The ``runs.csv`` table (:func:`runs_columns` of the design's factors), with
    ``attrs["n_samples"]`` and ``attrs["warnings"]``.

    Raises
    ------
    PipelineError
        ``params.design`` lacks the reference or the gain role (:func:`condition_factors`).
    """
    from pipeline.classify.drivers import driver_classes, driver_labels
    from pipeline.hcr.profiles import CurveProfiles
    from pipeline.io import write_csv, write_text

    cfg = params.synth
    condition_factors(params.design)  # before any simulation: the manifest could not name the conditions
    seed = cfg.seed if seed is None else int(seed)
    scale_name = cfg.scale if scale is None else scale
    if scale_name not in cfg.scales:
        raise PipelineError(f"unknown scale {scale_name!r}", column="synth.scale", hint=f"one of {sorted(cfg.scales)}")
    sc = cfg.scales[scale_name]
    workers = cfg.workers if workers is None else int(workers)
    params_dict = params.as_dict()
    params_dict["synth"]["seed"] = seed
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    road = _road(params, sc.directions)

    rng = np.random.default_rng(np.random.SeedSequence([seed, 0]))
    drivers, demo = draw_population(cfg, sc, rng)

    def task(d: SynthDriver, day: int, k: int, trial: int, training: bool, level=None, gain=None, reference=None,
             group=None, order=0) -> dict:
        # level / gain: the run's reference trajectory and K_LoHS (None on a manual run); reference: its path
        return dict(driver=d, day=day, trial=trial, training=training, reference_level=level, gain_level=gain, reference=reference,
                    group=group, order=order, out_dir=str(out_dir), seed_key=[seed, int(d.participant), day, k])

    day1 = []
    for d in drivers:
        day1 += [task(d, 1, 0, 1, True, order=0), task(d, 1, 1, 1, False, order=1), task(d, 1, 2, 2, False, order=2)]
    res1 = _run_tasks(day1, params_dict, sc.directions, workers, desc="synth day 1")

    curves = pd.concat([r["curves"] for r in res1], ignore_index=True)
    profiles = CurveProfiles(curves=curves, station_rel_m=res1[0]["grid"], lateral_m=np.vstack([r["profiles"] for r in res1]))
    classes = driver_classes(curves, params.classify.dominant_tie, factors=[])  # day-1 curves only: no condition
    labels = driver_labels(classes)
    r3l5, cutters, warnings = select_day2(labels, sc.n_day2_r3l5, sc.n_day2_cutters, np.random.default_rng(np.random.SeedSequence([seed, 1])))
    day2_ids = r3l5 + cutters
    refs = build_references(profiles, classes, sorted(set(cfg.hcrs) | {cfg.training_hcr}), day2_ids, road, params)

    by_id = {d.participant: d for d in drivers}
    group_of = {**{p: GROUP_R3L5 for p in r3l5}, **{p: GROUP_CUTTERS for p in cutters}}
    day2 = []
    for index, p in enumerate(sorted(day2_ids, key=int)):
        d, g = by_id[p], group_of[p]
        day2.append(task(d, 2, 0, 1, True, group=g, order=0))
        train_ref = refs[cfg.training_hcr if cfg.training_hcr != "Personalised" else f"Personalised:{p}"]
        day2.append(task(d, 2, 1, 1, True, cfg.training_hcr, cfg.training_ff, train_ref, g, order=1))
        for k, (hcr, ff) in enumerate(latin_square_order(cfg.hcrs, cfg.ff_gains, index), start=2):
            ref = refs[f"Personalised:{p}" if hcr == "Personalised" else hcr]
            day2.append(task(d, 2, k, 1, False, hcr, float(ff), ref, g, order=k))
    res2 = _run_tasks(day2, params_dict, sc.directions, workers, desc="synth day 2")

    runs = pd.DataFrame([r["run"] for r in res1 + res2], columns=runs_columns(params.design.factors))
    groups = pd.Series(group_of)
    participants = pd.DataFrame([dict(participant=d.participant, group=groups.get(d.participant, "none"),
                                      intended_right_class=d.right_class, intended_left_class=d.left_class,
                                      adaptation=round(d.adaptation, 4), synthetic=True) for d in drivers])
    participants = participants.merge(demo, on="participant")[PARTICIPANT_COLUMNS]
    intended = pd.DataFrame([dict(participant=d.participant, direction=direction, intended_class=c)
                             for d in drivers for direction, c in (("right", d.right_class), ("left", d.left_class))])
    write_csv(runs, out_dir / "runs.csv")
    write_csv(participants, out_dir / "participants.csv")
    write_csv(intended, out_dir / "intended_classes.csv")
    write_csv(classes.assign(synthetic=True), out_dir / "day1_classes_at_generation.csv")
    write_text(_readme(seed, scale_name, runs, warnings), out_dir / "README.txt")
    runs.attrs["n_samples"] = int(sum(r["n_samples"] for r in res1 + res2))
    runs.attrs["warnings"] = warnings
    return runs


def _readme(seed: int, scale: str, runs: pd.DataFrame, warnings: list[str]) -> str:
    lines = [
        "SYNTHETIC DATA -- NOT REAL DRIVING-SIMULATOR LOGS",
        "",
        "Generated by `hsc synth` (pipeline/synth, docs/synthetic_data.md) from a driver model with",
        "preview in the simulated closed loop of car, steering wheel and FDCA controller. No real",
        "logs of the thesis are public; these files only demonstrate and test the pipeline.",
        "",
        f"seed: {seed}   scale: {scale}   runs: {len(runs)}   participants: {runs['participant'].nunique()}",
        "files: synthetic_*.parquet (canonical channels, RunMeta.synthetic = true), runs.csv,",
        "participants.csv, intended_classes.csv (the generator's intended classes, to compare with",
        "the classifier), day1_classes_at_generation.csv (the classification used to pick day-2 groups).",
    ]
    if warnings:
        lines += ["", "warnings:"] + [f"  - {w}" for w in warnings]
    return "\n".join(lines) + "\n"
