"""`chiaroscuro.csg`: image-space CSG trees (re-exported from techniques/csg)."""

from .techniques.csg import *  # noqa: F401,F403
from .techniques.csg import __all__  # noqa: F401
