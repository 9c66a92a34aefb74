"""Every test gets its own cache folder (pipeline.cache.stage_cache): kept per-run results of
one test (or of the project's own data/cache) never feed another."""

import pytest


@pytest.fixture(autouse=True)
def _own_cache_folder(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("HSC_CACHE_DIR", str(tmp_path_factory.mktemp("hsc_cache")))
