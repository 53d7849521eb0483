"""Moved to chiaroscuro.reference.shadows, where the gallery checks its cards with the same functions."""

from chiaroscuro.reference.shadows import *  # noqa: F401,F403
