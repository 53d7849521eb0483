"""The subsurface demo scenes (in construction)."""

PART = {}
