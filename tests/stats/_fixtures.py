"""Reference designs written by tests/fixtures/anova/make_fixtures.R (R afex::aov_ez, type 3)."""

from pathlib import Path

import pandas as pd

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures" / "anova"

# design -> (within factors, between factor)
DESIGNS = {
    "mixed_4x2": (["hcr", "ff"], "group"),
    "mixed_2x3x2": (["a", "b", "c"], "group"),
    "within_4x2": (["hcr", "ff"], None),
    "between3_within3": (["phase"], "group"),
    "mixed_2x2x2x2": (["a", "b", "c", "d"], "group"),
    "within_4": (["hcr"], None),
}


def design_data(name: str) -> pd.DataFrame:
    return pd.read_csv(FIXTURES / f"{name}_data.csv")


def afex_table(name: str) -> pd.DataFrame:
    return pd.read_csv(FIXTURES / f"{name}_afex.csv")
