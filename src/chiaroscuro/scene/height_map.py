"""Height maps: H×W fields of heights in [0, 1], from an array, an image file or a PIL image.

Row j of the array is row j of the image as stored (j = 0 the first, top row), column i its column; a
mesh's uv has v = 0 at the bottom of the image (OpenGL), so texel (j, i) is centred at
u = (i + 0.5)/W, v = 1 − (j + 0.5)/H.  Images are read as grey levels: 8-bit ones divided by 255,
16-bit ones (PNG "I;16", PIL "I") by 65535, float ones ("F") as they are.

It lives in scene/ (plain data) so that materials, bakes and techniques can all check their height maps
with the same sentences.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import InputError

MIN_SIZE = 2
MAX_SIZE = 4096
#: PIL modes holding 16-bit grey levels (PNG's 16-bit grey opens as one of these, depending on Pillow).
SIXTEEN_BIT_MODES = ("I;16", "I;16B", "I;16L", "I;16N", "I")


def open_image(value, what: str):
    """A PIL image from a path or a PIL image (None for anything else: the caller treats it as an array);
    a missing or unreadable file is an InputError naming it."""
    from PIL import Image

    if isinstance(value, (str, Path)):
        path = Path(value)
        if not path.is_file():
            raise InputError(f"no such {what} file: {path}")
        try:
            return Image.open(path)
        except Exception as exc:
            raise InputError(f"could not read {what} {path}: {exc}") from None
    return value if isinstance(value, Image.Image) else None


def grey_levels(image) -> np.ndarray:
    """An image's grey levels in [0, 1] as float64 (see the module docstring for each bit depth)."""
    if image.mode in SIXTEEN_BIT_MODES:
        return np.asarray(image, dtype=np.float64) / 65535.0
    if image.mode == "F":
        return np.asarray(image, dtype=np.float64)
    return np.asarray(image.convert("L"), dtype=np.float64) / 255.0


def check_height_field(height, what: str = "a height map") -> np.ndarray:
    """`height` (an H×W or H×W×1 array, an image path or a PIL image) as a C-contiguous H×W float32 array
    with values in [0, 1]; anything else is an InputError with one sentence that starts with `what`."""
    image = open_image(height, what.removeprefix("a ").removeprefix("the "))
    if image is not None:
        height = grey_levels(image)
    try:
        array = np.asarray(height)
    except (TypeError, ValueError):  # ragged nested lists
        raise InputError(f"{what} must be a 2-D array (H×W) of numbers, got {type(height).__name__}") from None
    if array.ndim == 3 and array.shape[2] == 1:
        array = array[..., 0]
    if array.ndim != 2:
        raise InputError(f"{what} must be a 2-D array (H×W), got shape {array.shape}")
    if array.dtype.kind not in "biuf":
        raise InputError(f"{what} must be an array of numbers, got {array.dtype} values")
    rows, columns = array.shape
    if min(rows, columns) < MIN_SIZE or max(rows, columns) > MAX_SIZE:
        raise InputError(f"{what} must be from {MIN_SIZE}×{MIN_SIZE} to {MAX_SIZE}×{MAX_SIZE} texels, got {rows}×{columns}")
    array = array.astype(np.float64)
    if not np.isfinite(array).all():
        raise InputError(f"{what} contains NaN or infinite values")
    lo, hi = float(array.min()), float(array.max())
    if lo < 0.0 or hi > 1.0:
        raise InputError(f"{what}'s values must lie in [0, 1] (got {lo:g} … {hi:g})")
    return np.ascontiguousarray(array, dtype=np.float32)
