"""Moved to chiaroscuro.reference.csg, where the gallery checks its cards with the same functions."""

from chiaroscuro.reference.csg import *  # noqa: F401,F403
