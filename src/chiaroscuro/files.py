"""Output files written atomically: into a temporary file beside the target, then renamed over it, so an
interrupted or failed write leaves neither a partial file nor the temporary one behind.  A path that cannot
be written is an OutputError with one sentence, found before any work where it can be (check_output_file)."""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path

from .errors import ChiaroscuroError, InputError, OutputError


def check_output_file(path, what: str = "output file") -> Path:
    """`path` as a Path, or one sentence when it can never become a file: an empty name, an existing folder,
    or a folder to create under a regular file (/etc/passwd/x.png)."""
    if str(path) == "":
        raise InputError(f"the {what} must be a file name, got an empty string")
    path = Path(path)
    if path.is_dir():
        raise OutputError(f"cannot write the {what} {path}: it is an existing folder; give a file name inside it")
    _check_folder_can_exist(path.parent, what, path)
    return path


def check_output_folder(path, what: str = "output folder") -> Path:
    """`path` as a Path, or one sentence when it can never be a folder: an empty name, an existing file, or
    a place under a regular file."""
    if str(path) == "":
        raise InputError(f"the {what} must be a folder name, got an empty string")
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise OutputError(f"the {what} {path} is a file, not a folder")
    _check_folder_can_exist(path, what, path)
    return path


def _check_folder_can_exist(folder: Path, what: str, target: Path) -> None:
    for place in (folder, *folder.parents):  # the nearest existing one decides
        if place.exists():
            if not place.is_dir():
                raise OutputError(f"cannot write the {what} {target}: {place} is a file, not a folder")
            return


def write_atomically(path, write, *, private: bool = False) -> None:
    """Call write(temporary_path) and rename the result to `path` (its folder created if missing).  The
    file gets the mode a plain open() would give it, 0666 less the umask, not mkstemp's private 0600;
    `private` keeps 0600 (cache entries).  The data reaches the disk before the rename (fsync), and the
    rename after it, so even a power cut leaves the old file or the new one, never a torn one.
    An OSError (unwritable folder, disk full, a folder in the way) becomes an OutputError naming `path`."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=".chiaroscuro-", suffix=path.suffix or ".tmp", dir=path.parent)
    except OSError as exc:
        raise _output_error(path, exc) from None
    os.close(fd)
    try:
        write(tmp)
        _fsync(tmp)
        if not private:
            os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException as exc:
        Path(tmp).unlink(missing_ok=True)
        if isinstance(exc, OSError) and not isinstance(exc, ChiaroscuroError):
            raise _output_error(path, exc) from None
        raise
    with contextlib.suppress(OSError):  # not every file system syncs folders; the data is safe already
        _fsync(path.parent)


def _fsync(path):
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _output_error(path: Path, exc: OSError) -> OutputError:
    if path.is_dir():
        return OutputError(f"cannot write {path}: it is an existing folder; give a file name inside it")
    reason = (exc.strerror or str(exc)).lower()
    return OutputError(f"cannot write {path}: {reason}")


def _umask() -> int:
    mask = os.umask(0)  # the only way to read the umask is to set it; put it straight back
    os.umask(mask)
    return mask
