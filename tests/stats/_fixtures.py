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
    "thesis_4x2": (["hcr", "ff"], "group"),  # the thesis's level names, numeric ff levels
}

# designs with emmeans fixtures (<design>_pairs.csv, <design>_emmeans.csv)
POSTHOC_DESIGNS = ["mixed_4x2", "mixed_2x3x2", "within_4x2", "between3_within3", "thesis_4x2"]
LEVEL_COLUMNS = {"spec": str, "by": str, "level": str, "level_a": str, "level_b": str}


def emmeans_pairs(name: str) -> pd.DataFrame:
    return pd.read_csv(FIXTURES / f"{name}_pairs.csv", dtype=LEVEL_COLUMNS, keep_default_na=False, na_values=["NA"])


def emmeans_means(name: str) -> pd.DataFrame:
    return pd.read_csv(FIXTURES / f"{name}_emmeans.csv", dtype=LEVEL_COLUMNS, keep_default_na=False, na_values=["NA"])


def design_data(name: str) -> pd.DataFrame:
    return pd.read_csv(FIXTURES / f"{name}_data.csv")


def afex_table(name: str) -> pd.DataFrame:
    return pd.read_csv(FIXTURES / f"{name}_afex.csv")
