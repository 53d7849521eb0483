"""Output files written atomically: into a temporary file beside the target, then renamed over it, so an
interrupted or failed write leaves neither a partial file nor the temporary one behind."""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path


def write_atomically(path, write, *, private: bool = False) -> None:
    """Call write(temporary_path) and rename the result to `path` (its folder created if missing).  The
    file gets the mode a plain open() would give it, 0666 less the umask, not mkstemp's private 0600;
    `private` keeps 0600 (cache entries).  The data reaches the disk before the rename (fsync), and the
    rename after it, so even a power cut leaves the old file or the new one, never a torn one."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=".chiaroscuro-", suffix=path.suffix or ".tmp", dir=path.parent)
    os.close(fd)
    try:
        write(tmp)
        _fsync(tmp)
        if not private:
            os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    with contextlib.suppress(OSError):  # not every file system syncs folders; the data is safe already
        _fsync(path.parent)


def _fsync(path):
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _umask() -> int:
    mask = os.umask(0)  # the only way to read the umask is to set it; put it straight back
    os.umask(mask)
    return mask
