"""Shared pytest setup."""

import os
import tempfile

import pytest

# The Vulkan loader prints "XDG_RUNTIME_DIR is invalid or not set" when the
# adapter is requested without it; set it before any test can create a device.
os.environ.setdefault("XDG_RUNTIME_DIR", "/tmp")
# Bakes made by the tests are cached in a folder of the test run's own, never in the user's ~/.cache.
os.environ.setdefault("CHIAROSCURO_CACHE", tempfile.mkdtemp(prefix="chiaroscuro-test-cache-"))


@pytest.fixture(scope="session", autouse=True)
def _xdg_runtime_dir():
    """Silence the loader's XDG_RUNTIME_DIR warning; skips nothing."""
    os.environ.setdefault("XDG_RUNTIME_DIR", "/tmp")
    yield
