"""One subpackage per chapter of the lecture.  Importing this package
registers every technique's stage provider with the renderer."""

from . import shadows  # noqa: F401
from . import csg  # noqa: F401
from . import multipass  # noqa: F401
from . import environment  # noqa: F401
from . import npr  # noqa: F401
from . import ambient  # noqa: F401
