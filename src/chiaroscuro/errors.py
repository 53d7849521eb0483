"""Errors raised by chiaroscuro.

Every error a user can cause is a ChiaroscuroError carrying one sentence the
user can act on; the CLI prints that sentence and exits with status 2.
"""


class ChiaroscuroError(Exception):
    """Base class of every error chiaroscuro raises on purpose."""


class InputError(ChiaroscuroError, ValueError):
    """Bad input from the user: a file, a mesh, a size, a name."""


class DeviceError(ChiaroscuroError, RuntimeError):
    """No usable WebGPU adapter, or the device refused a request."""


class OutputError(ChiaroscuroError, OSError):
    """An output file or folder that cannot be written (an OSError too, so `except OSError` still catches it)."""


class ChiaroscuroWarning(UserWarning):
    """Base class of every warning chiaroscuro issues: something went wrong that it worked around."""


class CacheWarning(ChiaroscuroWarning):
    """A bake cache entry was damaged (and is baked again) or could not be written (the bake is not kept)."""
