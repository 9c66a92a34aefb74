"""Makes the shared test-log helper (tests/ingest/drive_helper.py) importable as hsc_test_drive."""

import importlib.util
import sys
from pathlib import Path

_NAME = "hsc_test_drive"
if _NAME not in sys.modules:
    _spec = importlib.util.spec_from_file_location(_NAME, Path(__file__).resolve().parents[1] / "ingest" / "drive_helper.py")
    _module = importlib.util.module_from_spec(_spec)
    sys.modules[_NAME] = _module
    _spec.loader.exec_module(_module)
