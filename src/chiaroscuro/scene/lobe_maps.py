"""Spatially varying Lafortune lobes (McAllister, "Spatial BRDFs", GPU Gems 1 ch. 18; the lecture's
implementation slide: "one texture per term, four lobe parameters [Ct, Cn, Cb, n] in one texture"): the maps a
LafortuneLobe may carry, as plain data (no wgpu; techniques/brdf/spatial.py uploads them).

Albedo map (LafortuneLobe.albedo_texture): a colour image like Material.texture — a path, a PIL image, a
uint8 array or a float array in [0, 1], all **sRGB**-encoded (decoded to linear by the GPU's sRGB format);
it multiplies the lobe's albedo ρs (which may exceed 1).  Alpha is ignored.

Parameter map (LafortuneLobe.parameter_texture): **linear** values, an H×W×4 float array of (Ct, Cn, Cb, n)
per texel (row 0 the top row of the image: v = 1), replacing the lobe's own ct, cn, cb, n in every colour
channel; kept as float32, drawn from half floats (rgba16float: 11 significant bits, a relative step of
2⁻¹¹ ≈ 4.9e-4).  From image files (8-bit ones quantise to 1/255 of the range):

    parameter_map_from_image(rgba)        one RGBA image: R, G, B -> Ct, Cn, Cb over C_RANGE, A -> n over N_RANGE
    parameter_map_from_images(c, n)       an RGB image of (Ct, Cn, Cb) and a grey (8- or 16-bit) image of n
    parameter_image(params), parameter_images(params)   the inverse, to save maps as PNG files

The defaults C_RANGE = (−1.28, 1.27) and N_RANGE = (0, 255) make an 8-bit step 0.01 in C (0 and ±1 fall on
steps: 128, 28 and 228) and 1 in n; pass other ranges to both directions.

Filtering: both maps are read with bilinear filtering and no mip levels.  For the albedo this is filtering
the BRDF (f is linear in ρs).  For (C, n) it is not (TECHNIQUES §10): between two texels the lobe is the
lobe of the interpolated parameters — still a valid Lafortune lobe, never an average of the two BRDFs —
so a boundary between two materials shows a band one texel wide of in-between lobes; without mips a map
seen smaller than its texels aliases rather than inventing blunter lobes that neither material has.
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from .height_map import grey_levels, open_image
from .material import load_texture

#: Default value ranges of parameter images (an 8-bit step of 0.01 in C, 1 in n).
C_RANGE = (-1.28, 1.27)
N_RANGE = (0.0, 255.0)
#: The lobe exponent's bounds (as LafortuneLobe's).
N_LIMITS = (0.0, 10000.0)
MAX_SIZE = 4096


def _readonly(arr: np.ndarray) -> np.ndarray:
    arr = np.array(arr, dtype=np.float32, order="C", copy=True)
    arr.flags.writeable = False
    return arr


def _loaded(value) -> bool:
    """Already a checked parameter map (read-only float32 H×W×4): shared as it is, so its GPU copy is too."""
    return (isinstance(value, np.ndarray) and value.dtype == np.float32 and value.ndim == 3 and value.shape[2] == 4
            and not value.flags.writeable and value.flags.c_contiguous)


def albedo_map(value, what: str = "a lobe's albedo_texture") -> np.ndarray:
    """H×W×4 uint8 sRGB texels (Material.texture's loader and rules)."""
    try:
        return load_texture(value)
    except InputError as exc:
        raise InputError(f"{what}: {exc}") from None


def check_parameter_map(value, what: str = "a lobe's parameter_texture") -> np.ndarray:
    """An H×W×4 array of (Ct, Cn, Cb, n), or an RGBA image read with the default ranges, as a read-only
    float32 copy; wrong shapes, NaN, infinities and exponents outside N_LIMITS are an InputError."""
    if _loaded(value):
        arr = value
    else:
        image = open_image(value, "parameter image")
        if image is not None:
            return parameter_map_from_image(image)
        try:
            arr = np.asarray(value, dtype=np.float64)
        except (TypeError, ValueError):
            raise InputError(f"{what} must be an H×W×4 array of (Ct, Cn, Cb, n) or an RGBA image, got {value!r}") from None
    if arr.ndim != 3 or arr.shape[2] != 4 or not (1 <= arr.shape[0] <= MAX_SIZE and 1 <= arr.shape[1] <= MAX_SIZE):
        raise InputError(f"{what} must be an H×W×4 array of (Ct, Cn, Cb, n) per texel (1 to {MAX_SIZE} texels a side), "
                         f"got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{what} must not contain NaN or infinite values")
    n = arr[..., 3]
    if np.any(n < N_LIMITS[0]) or np.any(n > N_LIMITS[1]):
        raise InputError(f"{what}'s exponents n (channel 4) must be from {N_LIMITS[0]:g} to {N_LIMITS[1]:g}, got values "
                         f"from {float(n.min()):g} to {float(n.max()):g}")
    return arr if _loaded(arr) else _readonly(arr)


def _range(value, what, limits=None) -> tuple:
    try:
        lo, hi = (float(x) for x in value)
    except (TypeError, ValueError):
        raise InputError(f"{what} must be two numbers (low, high), got {value!r}") from None
    if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi) or (limits and not limits[0] <= lo < hi <= limits[1]):
        bounds = f" within [{limits[0]:g}, {limits[1]:g}]" if limits else ""
        raise InputError(f"{what} must be two finite numbers low < high{bounds}, got {value!r}")
    return lo, hi


def _image(value, what):
    image = open_image(value, what)
    if image is None:
        raise InputError(f"a {what} must be a path or a PIL image, got {type(value).__name__}")
    return image


def parameter_map_from_image(image, c_range=C_RANGE, n_range=N_RANGE) -> np.ndarray:
    """(Ct, Cn, Cb, n) from one 8-bit RGBA image (path or PIL image): R, G, B map 0..255 linearly onto
    c_range, alpha onto n_range (linear values, no sRGB decoding)."""
    lo, hi = _range(c_range, "a parameter image's c_range")
    n_lo, n_hi = _range(n_range, "a parameter image's n_range", N_LIMITS)
    image = _image(image, "parameter image")
    if image.mode != "RGBA":
        raise InputError(f"a parameter image must have an alpha channel (n), got a {image.mode} image; for separate C "
                         "and n images use chiaroscuro.parameter_map_from_images(c, n)")
    levels = np.asarray(image.convert("RGBA"), dtype=np.float64) / 255.0
    params = np.concatenate([lo + (hi - lo) * levels[..., :3], n_lo + (n_hi - n_lo) * levels[..., 3:]], axis=-1)
    return check_parameter_map(params, "a parameter image")


def parameter_map_from_images(c_image, n_image, c_range=C_RANGE, n_range=N_RANGE) -> np.ndarray:
    """(Ct, Cn, Cb, n) from an RGB image of (Ct, Cn, Cb) over c_range and a grey image of n over n_range
    (8-bit grey levels /255, 16-bit ones /65535: the height maps' rule), of one size."""
    lo, hi = _range(c_range, "a parameter image's c_range")
    n_lo, n_hi = _range(n_range, "a parameter image's n_range", N_LIMITS)
    c = np.asarray(_image(c_image, "C image").convert("RGB"), dtype=np.float64) / 255.0
    n = grey_levels(_image(n_image, "n image"))
    if c.shape[:2] != n.shape:
        raise InputError(f"a parameter map's C image ({c.shape[1]}×{c.shape[0]}) and n image ({n.shape[1]}×{n.shape[0]}) "
                         "must have the same size")
    params = np.concatenate([lo + (hi - lo) * c, n_lo + (n_hi - n_lo) * n[..., None]], axis=-1)
    return check_parameter_map(params, "a parameter image pair")


def _levels(values, lo, hi, top, what) -> np.ndarray:
    """Values within [lo, hi] as integer levels 0..top (nearest)."""
    if np.any(values < lo - 1e-6 * (hi - lo)) or np.any(values > hi + 1e-6 * (hi - lo)):
        raise InputError(f"a parameter map's {what} run from {float(values.min()):g} to {float(values.max()):g}, outside "
                         f"the image's range [{lo:g}, {hi:g}]; pass a wider range")
    return np.clip(np.round((values - lo) / (hi - lo) * top), 0, top)


def parameter_image(params, c_range=C_RANGE, n_range=N_RANGE):
    """The 8-bit RGBA PIL image parameter_map_from_image reads back as `params` (to the nearest 1/255 of each range)."""
    from PIL import Image

    params = check_parameter_map(params, "a parameter map")
    lo, hi = _range(c_range, "a parameter image's c_range")
    n_lo, n_hi = _range(n_range, "a parameter image's n_range", N_LIMITS)
    rgba = np.concatenate([_levels(params[..., :3], lo, hi, 255, "C values"),
                           _levels(params[..., 3:], n_lo, n_hi, 255, "exponents")], axis=-1)
    return Image.fromarray(rgba.astype(np.uint8), "RGBA")


def parameter_images(params, c_range=C_RANGE, n_range=N_RANGE) -> tuple:
    """(8-bit RGB image of C, 16-bit grey image of n) that parameter_map_from_images reads back as `params`."""
    from PIL import Image

    params = check_parameter_map(params, "a parameter map")
    lo, hi = _range(c_range, "a parameter image's c_range")
    n_lo, n_hi = _range(n_range, "a parameter image's n_range", N_LIMITS)
    c = Image.fromarray(_levels(params[..., :3], lo, hi, 255, "C values").astype(np.uint8), "RGB")
    n = Image.fromarray(_levels(params[..., 3], n_lo, n_hi, 65535, "exponents").astype(np.uint16))
    return c, n


def constant_layer(lobe) -> tuple:
    """(Ct, Cn, Cb, n) of a lobe without a parameter map (its one value per channel)."""
    return tuple(float(getattr(lobe, name)[0]) for name in ("ct", "cn", "cb", "n"))


def check_lobe_maps(lobes, environment_weights: str) -> None:
    """The rules a Lafortune BRDF's lobe maps follow together: maps of one kind share a size; with any
    parameter map, every lobe without one is drawn from a constant layer, which holds one (Ct, Cn, Cb, n) for
    all channels, so its C and n must be the same in every channel; the lobe table tabulates uniform lobes."""
    for kind, field in (("albedo", "albedo_texture"), ("parameter", "parameter_texture")):
        sizes = {(j + 1): getattr(lobe, field).shape[:2] for j, lobe in enumerate(lobes) if getattr(lobe, field) is not None}
        if len(set(sizes.values())) > 1:
            listed = ", ".join(f"lobe {j}: {w}×{h}" for j, (h, w) in sizes.items())
            raise InputError(f"a Lafortune BRDF's {kind} maps must all have one size ({listed}); resample them to one size")
    if not any(lobe.parameter_texture is not None for lobe in lobes):
        return
    for j, lobe in enumerate(lobes):
        if lobe.parameter_texture is None and not lobe.grey:
            raise InputError(f"lobe {j + 1} of a Lafortune BRDF has per-channel C or n while another lobe has a parameter "
                             "map: parameter layers hold one (Ct, Cn, Cb, n) for all channels, so give this lobe single "
                             "values (or a parameter map of its own)")
    if environment_weights == "table":
        raise InputError("a Lafortune BRDF with parameter maps needs environment_weights='analytic': the lobe table "
                         "tabulates each lobe's uniform (C, n), not values that vary across the surface")
