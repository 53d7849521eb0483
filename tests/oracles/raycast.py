"""Moved to chiaroscuro.reference.raycast, where the gallery checks its cards with the same functions."""

from chiaroscuro.reference.raycast import *  # noqa: F401,F403
