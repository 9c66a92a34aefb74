"""Stage packages export their public names lazily (PEP 562).

Loading params.yaml imports every stage's ``config`` module, and ``hsc`` imports every
stage's CLI module; with eager ``__init__`` imports each command would pay for pandas, scipy
and every other stage's code (about a second per command). A package declares its exports as
``__getattr__, __all__ = lazy_exports(__name__, {module: [names]})`` instead.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable


def lazy_exports(package: str, exports: dict[str, list[str]]) -> tuple[Callable[[str], object], list[str]]:
    """``(__getattr__, __all__)`` for ``package``: each name is imported from its module on first use."""
    table = {name: module for module, names in exports.items() for name in names}

    def __getattr__(name: str) -> object:
        if name in table:
            return getattr(importlib.import_module(table[name]), name)
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    return __getattr__, sorted(table)
