"""The classification tables keyed by a lab's own factors and roles (issue 23), checked against
independent pandas computations on generated curve tables."""

from collections import Counter

import numpy as np
import pandas as pd
import pytest

from pipeline.classify.tables import summarise
from pipeline.experiment import DesignConfig

CLASS_PAIRS = {"R2L1": {"right": 2, "left": 1}, "R3L5": {"right": 3, "left": 5}}


def _design(within: dict, reference: str | None, gain: str | None) -> DesignConfig:
    return DesignConfig(groups=["A", "B"], within=within, roles={"reference": reference, "gain": gain}, training=[])


def _curve_table(within: dict, seed: int = 3, n_participants: int = 5) -> tuple[pd.DataFrame, dict]:
    """Manual-session curves of a known class per participant and direction (every curve the
    same class: no tie), and random haptic-session classes (0 = unclassified) under every
    condition of ``within``; returns the table (run-row layout: factors between day and trial)
    and the manual class per (participant, direction)."""
    rng = np.random.default_rng(seed)
    factors = list(within)
    manual = {}
    rows = []

    def add(p, day, condition, direction, classes, trial=1):
        for k, c in enumerate(classes):
            rows.append({"participant": p, "day": day, **condition, "trial": trial, "curve": k + 1, "direction": direction,
                         "entry_side": "outer", "transitions": 0, "class": int(c), "reason": "ok",
                         "run_id": f"{p}_{day}_{'-'.join(map(str, condition.values()))}", "training": False,
                         "group": "A" if int(p) % 2 else "B", "synthetic": True, "station_start": 0.0, "t_start": 0.0})

    for i in range(1, n_participants + 1):
        p = str(i)
        for direction in ("right", "left"):
            manual[(p, direction)] = int(rng.choice([1, 2, 3, 5]))
            add(p, 1, {f: None for f in factors}, direction, [manual[(p, direction)]] * 3)
        conditions = pd.MultiIndex.from_product(list(within.values()), names=factors)
        for levels in conditions:
            condition = dict(zip(factors, levels))
            for direction in ("right", "left"):
                add(p, 2, condition, direction, rng.choice([0, 1, 2, 3, 5], size=4, p=[0.1, 0.3, 0.3, 0.2, 0.1]))
    return pd.DataFrame(rows), manual


def _expected_table_xv(curves: pd.DataFrame, manual: dict, factors: list[str]) -> pd.DataFrame:
    """Table XV by plain pandas: haptic classified curves, in the driver's manual class or not."""
    hap = curves[(curves["day"] == 2) & (curves["class"] != 0)].copy()
    hap["manual_class"] = [manual[(p, d)] for p, d in zip(hap["participant"], hap["direction"])]
    labels = {p: f"R{manual[(p, 'right')]}L{manual[(p, 'left')]}" for p, _ in manual}
    hap["label"] = hap["participant"].map(labels)
    hap["in"] = hap["class"] == hap["manual_class"]
    per = hap.groupby(["label", "direction", *factors]).agg(
        n_drivers=("participant", "nunique"), n_curves=("in", "size"), n_in_class=("in", "sum")).reset_index()
    pooled = hap.groupby(["label", "direction"]).agg(
        n_drivers=("participant", "nunique"), n_curves=("in", "size"), n_in_class=("in", "sum")).reset_index()
    return per, pooled


def _lower_mode(classes) -> int:
    """Most frequent class (0 ignored), the lower class on a tie (every run here is trial 1)."""
    counts = Counter(int(c) for c in classes if c != 0)
    if not counts:
        return 0
    top = max(counts.values())
    return min(c for c, n in counts.items() if n == top)


def _expected_shares(curves, manual, reference, keys):
    """Reclassification shares by plain Python: per driver and cell of ``keys`` (the factors kept),
    the dominant class vs the reference level's class pair; per direction and both."""
    labels = {p: f"R{manual[(p, 'right')]}L{manual[(p, 'left')]}" for p, _ in manual}
    hap = curves[(curves["day"] == 2) & curves[reference].isin(list(CLASS_PAIRS))]
    dom = {}
    for (p, *cell, d), part in hap.groupby(["participant", *keys, "direction"]):
        c = _lower_mode(part["class"])
        if c:
            dom[(p, tuple(cell), d)] = c
    out = {}
    for (p, cell, d), c in dom.items():
        level = cell[keys.index(reference)]
        out.setdefault((labels[p], cell, d), []).append(c == CLASS_PAIRS[level][d])
    for p, cell in {(p, cell) for p, cell, _ in dom}:
        if (p, cell, "right") in dom and (p, cell, "left") in dom:
            level = cell[keys.index(reference)]
            hit = all(dom[(p, cell, d)] == CLASS_PAIRS[level][d] for d in ("right", "left"))
            out.setdefault((labels[p], cell, "both"), []).append(hit)
    return {k: (len(v), int(sum(v))) for k, v in out.items()}


@pytest.mark.parametrize("within", [
    {"authority": [0.5, 0.92], "trajectory": ["R2L1", "R3L5", "Personalised"]},  # gain written first
    {"trajectory": ["R2L1", "R3L5"], "authority": [0.5, 0.92], "visibility": ["on", "off"]},  # three factors
])
def test_tables_keyed_by_the_labs_factors_equal_pandas(within):
    design = _design(within, "trajectory", "authority")
    factors = list(within)
    curves, manual = _curve_table(within)
    notes: list[str] = []
    tables = summarise(curves, design=design, notes=notes)
    assert notes == []
    # Table XV: per condition and pooled over every factor
    xv = tables["table_xv"]
    assert list(xv.columns) == ["label", "direction", *factors, "n_drivers", "n_curves", "n_in_class", "share"]
    per, pooled = _expected_table_xv(curves, manual, factors)
    got = xv[xv["trajectory"] != "all"].copy()
    got["authority"] = got["authority"].astype(float)
    merged = per.merge(got, on=["label", "direction", *factors], suffixes=("", "_got"), validate="one_to_one")
    assert len(merged) == len(per) == len(got)
    for c in ("n_drivers", "n_curves", "n_in_class"):
        assert (merged[c] == merged[f"{c}_got"]).all(), c
    np.testing.assert_allclose(merged["share"], merged["n_in_class"] / merged["n_curves"])
    got_pooled = xv[xv["trajectory"] == "all"]
    assert (got_pooled[factors] == "all").all().all()
    merged = pooled.merge(got_pooled, on=["label", "direction"], suffixes=("", "_got"), validate="one_to_one")
    assert len(merged) == len(pooled)
    assert (merged["n_curves"] == merged["n_curves_got"]).all() and (merged["n_in_class"] == merged["n_in_class_got"]).all()
    # reclassification shares: the target column named by the reference factor; per condition and pooled over the gain
    shares = tables["reclassification_shares"]
    others = [f for f in factors if f != "trajectory"]
    assert list(shares.columns) == ["label", "target_trajectory", *others, "direction", "target_class", "n_drivers",
                                    "n_reclassified", "share"]
    assert set(shares["target_trajectory"]) <= set(CLASS_PAIRS)  # Personalised is no class pair
    per_cell = _expected_shares(curves, manual, "trajectory", factors)
    pooled_keys = [f for f in factors if f != "authority"]
    pooled_cell = _expected_shares(curves, manual, "trajectory", pooled_keys)
    expected = {}
    for (label, cell, d), v in per_cell.items():
        values = dict(zip(factors, cell))
        expected[(label, values["trajectory"], *[str(values[f]) for f in others], d)] = v
    for (label, cell, d), v in pooled_cell.items():
        values = {**dict(zip(pooled_keys, cell)), "authority": "all"}
        expected[(label, values["trajectory"], *[str(values[f]) for f in others], d)] = v
    got = {(r["label"], r["target_trajectory"], *[str(r[f]) for f in others], r["direction"]): (r["n_drivers"], r["n_reclassified"])
           for _, r in shares.iterrows()}
    assert got == expected
    # pooled rows last per target, numeric gain in order
    first = shares[(shares["label"] == shares["label"].iloc[0]) & (shares["target_trajectory"] == shares["target_trajectory"].iloc[0])]
    gains = [g for g in first["authority"] if g != "all"]
    assert gains == sorted(gains, key=float) and first["authority"].iloc[-1] == "all"
    # reclassification per group, direction and condition, columns named by the factors
    rec = tables["reclassification"]
    assert list(rec.columns) == ["group", "direction", *factors, "n_drivers", "n_kept", "share_kept", "mean_day2_consistency"]
    by = tables["reclassification_drivers"]
    assert list(by.columns)[3:3 + len(factors)] == factors
    # consistency sessions: the condition's levels joined by '-' in the design's order
    sessions = set(tables["consistency_by_group"]["session"]) - {"day1"}
    levels = pd.MultiIndex.from_product(list(within.values()))
    assert sessions == {"-".join(str(v) for v in lv) for lv in levels}


def test_without_a_reference_role_the_shares_are_left_out_with_a_note():
    within = {"trajectory": ["R2L1", "R3L5"], "authority": [0.5, 0.92]}
    curves, manual = _curve_table(within)
    notes: list[str] = []
    tables = summarise(curves, design=_design(within, None, "authority"), notes=notes)
    assert tables["reclassification_shares"].empty
    assert len(notes) == 1 and "design.roles.reference is null" in notes[0]
    # what needs no role is there: Table XV equals the pandas count
    per, _ = _expected_table_xv(curves, manual, list(within))
    assert int(tables["table_xv"].loc[tables["table_xv"]["trajectory"] != "all", "n_curves"].sum()) == int(per["n_curves"].sum())


def test_without_a_gain_role_the_shares_are_not_pooled():
    within = {"trajectory": ["R2L1", "R3L5"], "authority": [0.5, 0.92]}
    curves, _ = _curve_table(within)
    notes: list[str] = []
    shares = summarise(curves, design=_design(within, "trajectory", None), notes=notes)["reclassification_shares"]
    assert len(shares) and "all" not in set(shares["authority"].astype(str))
    assert notes == ["reclassification shares not pooled over a gain: design.roles.gain is null"]


def test_reclassification_figure_of_a_three_factor_design_has_a_panel_per_group_and_condition():
    pytest.importorskip("matplotlib")
    from pipeline.classify.figures import reclassification_figure

    within = {"trajectory": ["R2L1", "R3L5"], "authority": [0.5, 0.92], "visibility": ["on", "off"]}
    design = _design(within, "trajectory", "authority")
    curves, _ = _curve_table(within)
    by = summarise(curves, design=design)["reclassification_drivers"]
    fig = reclassification_figure(by[by["trajectory"] == "R2L1"], "R2L1", cfg=None, design=design)
    titles = [ax.get_title() for ax in fig.axes if ax.get_title()]
    assert len(titles) == 2 * 2 * 2 * 2  # 2 directions x 2 groups x (2 gains x 2 visibilities)
    assert any("visibility=off" in t for t in titles)
