"""Moved to chiaroscuro.reference.shading, where the gallery checks its cards with the same functions."""

from chiaroscuro.reference.shading import *  # noqa: F401,F403
