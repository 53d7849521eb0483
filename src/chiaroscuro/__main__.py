"""`python -m chiaroscuro`: the same command line as `chiaroscuro`."""

import sys

from .cli import main

sys.exit(main())
