"""Small questionnaire tables for the subjective tests (written to tmp files)."""

from pathlib import Path

import numpy as np
import pandas as pd

from pipeline.config import load_params

ROOT = Path(__file__).resolve().parents[2]
REAL_DATA = ROOT / "data" / "raw" / "questionnaires.csv"
#: The demo's design (params.yaml): groups R3L5, curve_cutters; hcr R4L4, R3L5, R2L1, Personalised; ff 0.5, 0.92.
DEMO_DESIGN = load_params(ROOT / "params.yaml").design
HCRS = ["R4L4", "R3L5", "R2L1", "Personalised"]
GAINS = [0.5, 0.92]
COLUMNS = ["participant", "group", "manual_class", "hcr", "ff", "cars", "confidence", *[f"q{i}" for i in range(1, 10)]]


def small_table(seed: int = 0, per_group: int = 3) -> pd.DataFrame:
    """A valid, complete table: per_group participants per group, all 8 conditions."""
    rng = np.random.default_rng(seed)
    rows = []
    participants = [("curve_cutters", "R2L1")] * per_group + [("R3L5", "R3L5")] * per_group
    for number, (group, manual) in enumerate(participants, start=1):
        for hcr in HCRS:
            for ff in GAINS:
                rows.append({
                    "participant": number, "group": group, "manual_class": manual, "hcr": hcr, "ff": ff,
                    "cars": int(rng.integers(1, 11)), "confidence": "ABC"[int(rng.integers(0, 3))],
                    **{f"q{i}": int(rng.integers(-2, 3)) for i in range(1, 10)},
                })
    return pd.DataFrame(rows, columns=COLUMNS)


def write_table(df: pd.DataFrame, path: Path) -> Path:
    df.to_csv(path, index=False)
    return path
