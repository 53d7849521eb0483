"""Accumulation-buffer multi-pass effects (TECHNIQUES.md §14): antialiasing by jittered sub-frames, depth of
field by lens samples (accFrustum), motion blur by stratified shutter times."""

from . import accumulate  # noqa: F401
