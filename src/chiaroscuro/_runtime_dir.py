"""A default XDG_RUNTIME_DIR, set before wgpu loads: without one the Vulkan loader prints
"XDG_RUNTIME_DIR is invalid or not set" on every adapter request.

Only when the variable is unset or empty; the default is a private (0700) folder of this user in the
system's temporary folder, made fresh by mkdtemp if the usual one is not ours or not private.
"""

from __future__ import annotations

import os
import stat
import tempfile


def _private_dir() -> str:
    uid = os.getuid() if hasattr(os, "getuid") else 0
    path = os.path.join(tempfile.gettempdir(), f"chiaroscuro-runtime-{uid}")
    try:
        os.makedirs(path, mode=0o700, exist_ok=True)
        st = os.lstat(path)
        if stat.S_ISDIR(st.st_mode) and st.st_uid == uid and stat.S_IMODE(st.st_mode) == 0o700:
            return path
    except OSError:
        pass
    return tempfile.mkdtemp(prefix="chiaroscuro-runtime-")  # someone else's or a loose one: use our own


def ensure_runtime_dir() -> None:
    if not os.environ.get("XDG_RUNTIME_DIR"):
        os.environ["XDG_RUNTIME_DIR"] = _private_dir()


ensure_runtime_dir()
