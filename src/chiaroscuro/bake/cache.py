"""Bake files and the disk cache of bakes, shared by every bake (occlusion intervals, ambient occlusion).

A bake file is an .npz of plain arrays (read with allow_pickle=False: loading never unpickles) plus two
records: `cache_key`, the content key the arrays were baked for, and `integrity`, a sha256 of that key
and of every array's name, dtype, shape and bytes.  Reading checks both, so a truncated file, an array
rewritten inside the file or a file renamed to another key's name is refused instead of believed.

The cache lives under $CHIAROSCURO_CACHE (default ~/.cache/chiaroscuro), one subfolder per bake
(`intervals/`, `ambient/`), one `<key>.npz` per entry.  Folders it creates are 0700 and entries 0600
whatever the umask (other users could otherwise plant entries).  Entries are written atomically: into
a temporary file beside the target, fsync'ed, then renamed over it, so a crash leaves the old entry or
none.  The cache never makes a bake fail: a damaged entry is a CacheWarning and a bake that overwrites
it; an unwritable cache is one CacheWarning and a bake that is returned but not kept.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import warnings
import zipfile
import zlib
from pathlib import Path

import numpy as np

from ..errors import CacheWarning
from ..files import write_atomically

#: The records every bake file holds beside its payload arrays.
KEY_RECORD = "cache_key"
INTEGRITY_RECORD = "integrity"
#: How every .npz (a zip archive) starts.
ZIP_MAGIC = b"PK\x03\x04"
#: What a damaged .npz raises while it is opened or its arrays are read.
_UNREADABLE = (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile, zlib.error)


class DamagedBakeFile(ValueError):
    """A bake file that cannot be read or does not hold what its records say (the reason as a clause)."""


def cache_dir() -> Path:
    """Where bakes are kept: $CHIAROSCURO_CACHE, else ~/.cache/chiaroscuro."""
    root = os.environ.get("CHIAROSCURO_CACHE")
    return Path(root) if root else Path.home() / ".cache" / "chiaroscuro"


def entry_path(kind: str, key: str) -> Path:
    """The cache entry of one bake: <cache_dir>/<kind>/<key>.npz."""
    return cache_dir() / kind / f"{key}.npz"


# --------------------------------------------------------------------------- bake files


def _digest(key: str, arrays: dict) -> str:
    h = hashlib.sha256(key.encode())
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        h.update(json.dumps([name, a.dtype.str, a.shape]).encode())
        h.update(a.tobytes())
    return h.hexdigest()


def _text(array) -> str:
    return bytes(np.asarray(array, np.uint8)).decode()


def meta_array(meta: dict) -> np.ndarray:
    """A bake's description (JSON) as the uint8 array its file stores it in."""
    return np.frombuffer(json.dumps(meta).encode(), np.uint8)


def meta_of(arrays: dict) -> dict:
    """The description stored by `meta_array` under "meta"."""
    return json.loads(_text(arrays["meta"]))


def write_bake_file(path, key: str | None, arrays: dict, *, private: bool = False) -> Path:
    """Write `arrays` with their key and integrity record to `path` atomically (files.write_atomically:
    a failed write leaves the old file or none, and raises).  `private`: mode 0600 (cache entries),
    else 0666 less the umask (a user's file)."""
    path = Path(path)
    key = key or ""
    if KEY_RECORD in arrays or INTEGRITY_RECORD in arrays:
        raise ValueError(f"a bake's arrays may not be named {KEY_RECORD!r} or {INTEGRITY_RECORD!r}")
    records = {KEY_RECORD: np.frombuffer(key.encode(), np.uint8),
               INTEGRITY_RECORD: np.frombuffer(_digest(key, arrays).encode(), np.uint8)}

    def write(tmp):
        with open(tmp, "wb") as f:
            np.savez_compressed(f, **arrays, **records)

    write_atomically(path, write, private=private)
    return path


def read_bake_file(path, key: str | None = None) -> tuple[str, dict]:
    """(the key, the payload arrays) of a bake file, after checking its integrity record (and, given
    `key`, that it was baked for that key); DamagedBakeFile otherwise."""
    try:
        with open(path, "rb") as f:
            if f.read(4) != ZIP_MAGIC:  # np.load would try it as a pickle and say so
                raise DamagedBakeFile("it is not an .npz file")
        with np.load(path, allow_pickle=False) as data:
            arrays = {name: data[name] for name in data.files}
    except _UNREADABLE as exc:
        if isinstance(exc, DamagedBakeFile):
            raise
        raise DamagedBakeFile(f"it is not a complete .npz file ({exc})") from None
    stored_key, digest = arrays.pop(KEY_RECORD, None), arrays.pop(INTEGRITY_RECORD, None)
    if stored_key is None or digest is None:
        raise DamagedBakeFile("it has no integrity record")
    try:
        stored_key, digest = _text(stored_key), _text(digest)
    except (ValueError, TypeError):
        raise DamagedBakeFile("its integrity record is unreadable") from None
    if key is not None and stored_key != key:
        raise DamagedBakeFile("it was baked for other content")
    if _digest(stored_key, arrays) != digest:
        raise DamagedBakeFile("its content does not match its integrity record")
    return stored_key, arrays


# --------------------------------------------------------------------------- the disk cache


def load_entry(kind: str, key: str, decode, what: str):
    """The cached bake of `key`: decode(arrays) of a verified entry; None when there is none, or (with a
    CacheWarning) when it is damaged or `decode` refuses it, so the caller bakes and overwrites it."""
    path = entry_path(kind, key)
    if not path.is_file():
        return None
    try:
        return decode(read_bake_file(path, key)[1])
    except (DamagedBakeFile, KeyError, IndexError, TypeError, ValueError) as exc:
        warnings.warn(CacheWarning(f"the cached {what} bake {path} is damaged ({exc}); baking it again"), stacklevel=3)
        return None


def store_entry(kind: str, key: str, arrays: dict, what: str) -> bool:
    """Keep a bake in the cache (atomically, in a 0700 folder); an unwritable cache is one CacheWarning
    and False, never an error: the bake in hand is still good."""
    path = entry_path(kind, key)
    try:
        _private_folder(path.parent)
        write_bake_file(path, key, arrays, private=True)
    except OSError as exc:
        warnings.warn(CacheWarning(f"cannot keep the {what} bake in the cache folder {path.parent} ({exc}); it is used "
                                   "but baked again next time; set CHIAROSCURO_CACHE to a writable folder"), stacklevel=3)
        return False
    return True


def _private_folder(folder: Path):
    """Create `folder` and its missing parents as 0700.  os.mkdir's mode goes through the umask, which can
    only narrow it (and os.makedirs gives parents the umask's default), hence the chmod after each mkdir;
    the bake's own subfolder is narrowed to 0700 even when it already exists."""
    missing, parent = [], folder
    while not parent.exists() and parent != parent.parent:
        missing.append(parent)
        parent = parent.parent
    for path in reversed(missing):
        try:
            os.mkdir(path, 0o700)
        except FileExistsError:  # made meanwhile by another bake
            continue
        os.chmod(path, 0o700)
    if not missing and folder.stat().st_mode & 0o077:
        with contextlib.suppress(OSError):  # not ours to change: the write then says whether it can be used
            os.chmod(folder, 0o700)
