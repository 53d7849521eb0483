"""Ambient-occlusion tests bake into their own empty disk cache (bake/ambient.py caches on disk)."""

import pytest


@pytest.fixture(autouse=True)
def ambient_cache(tmp_path_factory, monkeypatch):
    folder = tmp_path_factory.mktemp("cache")
    monkeypatch.setenv("CHIAROSCURO_CACHE", str(folder))
    return folder
