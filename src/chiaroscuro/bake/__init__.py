"""Offline precomputation: baked textures the run-time techniques look up."""

from .intervals import IntervalBake, SunPath, bake_intervals, load_intervals, use_intervals  # noqa: F401
