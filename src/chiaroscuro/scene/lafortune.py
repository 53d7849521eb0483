"""Lafortune lobes (Lafortune, Foo, Torrance & Greenberg, SIGGRAPH 1997; the lecture's "example of more complex
BRDF" slides) as a material's BRDF slot choice: plain data, drawn by techniques/brdf.

    f(wi, wo) = ρd/π + Σ_j ρs,j · max(0, Ct,j·wi.t·wo.t + Cn,j·wi.n·wo.n + Cb,j·wi.b·wo.b)^n_j

both directions pointing away from the surface, in the tangent frame [t, n, b] (t = +u, n the shading
normal, b = +v).  The lecture writes the diffuse term ρd (a BRDF value); here ρd is the material's diffuse
reflectance (its albedo), so the BRDF value is ρd/π as in pbrt's fits.  ρd is the Material's diffuse colour
(× its texture): Material(diffuse=None) takes a preset's fitted ρd.  Negative bases are clamped to 0 before
the power, as the model requires.  C and n may differ per colour channel (the published fits do).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from dataclasses import fields as fields_of

import numpy as np

from ..errors import InputError
from . import lobe_maps
from .material import Brdf, _is_real, _rgb

#: How a Lafortune material's environment lighting weights each lobe (techniques/brdf): "auto" (the default) —
#: the table where it can hold the lobes (uniform lobes, weights below half-float's largest), else analytic;
#: "analytic" — the
#: lobe's cos^n integral over the whole sphere, 2π/(n + 2)·max(û.n, 0)·|C⊙wo|^n (exact for lobes above the
#: horizon); "table" — a cube map tabulating each lobe's exact hemispherical integral per outgoing direction
#: (the lecture's cube map as a function table).
ENVIRONMENT_WEIGHTS = ("auto", "analytic", "table")
MAX_LOBES = 3
#: The largest value max|C|^n·ρs of one lobe (its base is at most max|C|: Σ|wi_k·wo_k| ≤ 1): beyond it the
#: shader's fp32 sum over lobes and lights could overflow into inf and NaN pixels.
LARGEST_LOBE = 1e30


def _peak(coefficients, n) -> float:
    """max over channels of max(|Ct|, |Cn|, |Cb|)^n (coefficients: channels × 3, n per channel)."""
    with np.errstate(over="ignore"):
        return float(np.max(np.abs(np.asarray(coefficients, np.float64)).max(axis=-1) ** np.asarray(n, np.float64)))


def _per_channel(value, what) -> np.ndarray:
    """A number, or three (r, g, b), as three float64s (not a bool or a string that numpy would read as one)."""
    if isinstance(value, np.ndarray):
        numbers = value.dtype.kind in "iuf"
    else:
        numbers = all(_is_real(x) for x in (value if isinstance(value, (tuple, list)) else (value,)))
    try:
        arr = np.array(value, dtype=np.float64) if numbers else np.zeros((0,))  # a copy: a lobe never shares the caller's array
    except (TypeError, ValueError):
        arr = np.zeros((0,))
    if arr.ndim == 0:
        arr = np.repeat(arr[None], 3)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise InputError(f"a Lafortune lobe's {what} must be a number or three (r, g, b), got {value!r}")
    return arr


@dataclass(frozen=True, eq=False)
class LafortuneLobe:
    """One lobe ρs · max(0, Ct·wi.t·wo.t + Cn·wi.n·wo.n + Cb·wi.b·wo.b)^n.  Each of ct, cn, cb, n is a number
    or three (r, g, b); albedo is ρs (r, g, b).  Ct = Cb: isotropic; Ct = Cb = −1, Cn = 1: a Phong lobe about
    the mirror direction; |Cn| < |Ct|: an off-specular maximum nearer the tangent plane; Ct, Cb > 0:
    back-reflection; sign(Ct) ≠ sign(Cb): anisotropic.

    Spatially varying (scene/lobe_maps.py): `albedo_texture`, an sRGB colour image multiplying ρs per texel;
    `parameter_texture`, an H×W×4 array (or RGBA image) of linear (Ct, Cn, Cb, n) per texel replacing ct, cn,
    cb, n in every channel."""

    ct: object = -1.0
    cn: object = 1.0
    cb: object = -1.0
    n: object = 10.0
    albedo: tuple = (1.0, 1.0, 1.0)
    albedo_texture: object = None
    parameter_texture: object = None

    def __post_init__(self):
        for name in ("ct", "cn", "cb", "n"):
            arr = _per_channel(getattr(self, name), name)
            arr.flags.writeable = False
            object.__setattr__(self, name, arr)
        if np.any(self.n < 0) or np.any(self.n > 10000):
            raise InputError(f"a Lafortune lobe's exponent n must be from 0 to 10000, got {self.n.tolist()!r}")
        object.__setattr__(self, "albedo", _rgb(self.albedo, "a Lafortune lobe's albedo"))
        peak = _peak(self.coefficients(), self.n) * max(max(self.albedo), 1e-30)
        if not peak <= LARGEST_LOBE:
            raise InputError(f"a Lafortune lobe's value reaches max|C|^n·ρs = {peak:.3g}, too large for the GPU's float "
                             f"(more than {LARGEST_LOBE:.0e}): lower n or the C coefficients")
        if self.albedo_texture is not None:
            object.__setattr__(self, "albedo_texture", lobe_maps.albedo_map(self.albedo_texture))
        if self.parameter_texture is not None:
            object.__setattr__(self, "parameter_texture", lobe_maps.check_parameter_map(self.parameter_texture))
            texels = self.parameter_texture.reshape(-1, 4)
            peak = _peak(texels[:, :3], texels[:, 3]) * max(max(self.albedo), 1e-30)
            if not peak <= LARGEST_LOBE:
                raise InputError(f"a Lafortune lobe's parameter map reaches max|C|^n·ρs = {peak:.3g}, too large for the "
                                 f"GPU's float (more than {LARGEST_LOBE:.0e}): lower its n or C")

    @cached_property  # it scans a parameter map, and every frame's fill asks
    def isotropic(self) -> bool:
        """Ct = Cb (everywhere on its parameter map, when it has one)."""
        if self.parameter_texture is not None:
            return bool(np.all(self.parameter_texture[..., 0] == self.parameter_texture[..., 2]))
        return bool(np.all(self.ct == self.cb))

    @property
    def grey(self) -> bool:
        """The same C and n in every channel (one lobe direction and width, not three)."""
        return all(bool(np.all(a == a[0])) for a in (self.ct, self.cn, self.cb, self.n))

    def coefficients(self) -> np.ndarray:
        """3×3: row c = (Ct, Cn, Cb) of channel c."""
        return np.stack([self.ct, self.cn, self.cb], axis=1)


@dataclass(frozen=True, eq=False)
class Lafortune(Brdf):
    """Lafortune BRDF: the material's diffuse ρd/π plus 1–3 LafortuneLobe(...).  `diffuse`: ρd to use when the
    Material gives none (a preset's fit); `environment_weights`: ENVIRONMENT_WEIGHTS.  Named presets:
    Lafortune.preset(name), names in LAFORTUNE_PRESETS."""

    slot_name = "lafortune"
    lobes: tuple = ()
    diffuse: object = None
    environment_weights: str = "auto"
    name: str = "lafortune"

    def __post_init__(self):
        lobes = (self.lobes,) if isinstance(self.lobes, LafortuneLobe) else self.lobes
        try:
            lobes = tuple(lobes)
        except TypeError:
            lobes = ()
        if not 1 <= len(lobes) <= MAX_LOBES or not all(isinstance(lobe, LafortuneLobe) for lobe in lobes):
            raise InputError(f"a Lafortune BRDF needs 1 to {MAX_LOBES} chiaroscuro.LafortuneLobe(...), got {self.lobes!r}")
        object.__setattr__(self, "lobes", lobes)
        if self.diffuse is not None:
            object.__setattr__(self, "diffuse", _rgb(self.diffuse, "a Lafortune BRDF's diffuse ρd"))
        if self.environment_weights not in ENVIRONMENT_WEIGHTS:
            raise InputError(f"a Lafortune BRDF's environment_weights must be one of {', '.join(ENVIRONMENT_WEIGHTS)}, "
                             f"got {self.environment_weights!r}")
        if not isinstance(self.name, str):
            raise InputError(f"a Lafortune BRDF's name must be a string, got {self.name!r}")
        lobe_maps.check_lobe_maps(lobes, self.environment_weights)

    @property
    def needs_uvs(self) -> bool:
        """The lobes read maps at the mesh's uvs."""
        return any(lobe.albedo_texture is not None or lobe.parameter_texture is not None for lobe in self.lobes)

    @cached_property
    def needs_tangent_frame(self) -> bool:
        return not all(lobe.isotropic for lobe in self.lobes)

    def evaluate(self, diffuse, wi, wo) -> np.ndarray:
        """numpy twin of the slot's f(wi, wo) (...×3 local directions (t, n, b), diffuse ρd (r, g, b)) ->
        ...×3.  Documentation and tools; the tests' oracle has its own (reference/brdf.py).  The lobes' uniform
        values only: lobe maps are evaluated per uv by reference/spatial_brdf.py."""
        wi, wo = np.asarray(wi, np.float64), np.asarray(wo, np.float64)
        out = np.broadcast_to(np.asarray(diffuse, np.float64) / np.pi, np.broadcast_shapes(wi.shape, wo.shape)).copy()
        for lobe in self.lobes:
            base = (wi * wo) @ lobe.coefficients().T
            out += np.asarray(lobe.albedo) * np.where(base > 0, np.maximum(base, 1e-300) ** lobe.n, 0.0)
        return out

    @classmethod
    def preset(cls, name: str, **changes) -> "Lafortune":
        """A named preset (LAFORTUNE_PRESETS): a published fit of a measured material, or one of the lecture's
        lobe-orientation cases; `changes` replace its fields (e.g. environment_weights="table")."""
        if not isinstance(name, str) or name not in LAFORTUNE_PRESETS:
            raise InputError(f"unknown Lafortune preset {name!r}; the presets are {', '.join(LAFORTUNE_PRESETS)}")
        unknown = sorted(set(changes) - {f.name for f in fields_of(cls)})
        if unknown:
            raise InputError(f"Lafortune.preset({name!r}) cannot change {', '.join(unknown)}: a Lafortune BRDF's fields are "
                             f"{', '.join(f.name for f in fields_of(cls))}")
        diffuse, lobes, _ = LAFORTUNE_PRESETS[name]
        fields = dict(lobes=tuple(LafortuneLobe(*lobe) for lobe in lobes), diffuse=diffuse, name=name)
        fields.update(changes)
        return cls(**fields)


def _fit(rd, *lobes):
    """A published isotropic fit: lobes as (Cxy, Cz, n) per channel -> (Ct, Cn, Cb, n)."""
    return tuple(rd), tuple((cxy, cz, cxy, n) for cxy, cz, n in lobes)


_FITS = {
    # Fits of Cornell gonioreflectometer data as distributed with pbrt-v1 (materials/bluepaint.cpp, clay.cpp,
    # felt.cpp, primer.cpp, brushedmetal.cpp); TECHNIQUES.md §10 lists them with their provenance.
    "blue-paint": _fit((0.3094, 0.39667, 0.70837),
                       ((0.870567, 0.857255, 0.670982), (0.803624, 0.774290, 0.586674), (21.820103, 18.597755, 7.472717)),
                       ((-0.451218, -0.406681, -0.477976), (0.023123, 0.017625, 0.227295), (2.774499, 2.581499, 3.677653)),
                       ((-1.031545, -1.029426, -1.026588), (0.706734, 0.696530, 0.687715), (66.899060, 63.767912, 57.489181))),
    "clay": _fit((0.383626, 0.260749, 0.274207),
                 ((-1.089701, -1.102701, -1.107603), (-1.354682, -2.714801, -1.569866), (17.968505, 11.024489, 21.270282)),
                 ((-0.733381, -0.793320, -0.848206), (0.676108, 0.679314, 0.726031), (8.219745, 9.055139, 11.261951)),
                 ((-1.010548, -1.012378, -1.011263), (0.910783, 0.885239, 0.892451), (152.912795, 141.937171, 201.046802))),
    "felt": _fit((0.025865,) * 3, (-0.304075, -0.065992, 3.047892), (-0.749561, -1.167929, 6.931827),
                 (1.004921, -0.205529, 94.117332)),
    "primer": _fit((0.118230, 0.121218, 0.133209),
                   ((-0.399286, -1.033473, -1.058104), (0.167504, 0.009545, -0.068002), (2.466633, 7.637253, 8.117645)),
                   ((-1.041861, -1.100108, -1.087779), (0.014375, -0.198147, -0.053605), (7.993722, 29.446268, 41.988990)),
                   ((-1.098605, -0.379883, -0.449038), (-0.145110, 0.159127, 0.173224), (31.899719, 2.372852, 2.636161))),
    "brushed-metal": _fit((0.0, 0.0, 0.0),
                          ((-1.11854, -1.11845, -1.11999), (1.01272, 1.01469, 1.01942), (15.8708, 15.6489, 15.4571)),
                          ((-1.05334, -1.06409, -1.08378), (0.69541, 0.662178, 0.626672), (111.267, 88.9222, 65.2179)),
                          ((-1.01684, -1.01635, -1.01529), (1.00132, 1.00112, 1.00108), (180.181, 184.152, 195.773))),
}

#: name -> (ρd, lobes as (Ct, Cn, Cb, n[, albedo]), what it is).  The measured fits first, then the lecture's
#: lobe-orientation cases (one lobe each, over a grey diffuse).
LAFORTUNE_PRESETS = {
    "blue-paint": _FITS["blue-paint"] + ("light blue house paint (measured, Lafortune et al. 1997 fit)",),
    "clay": _FITS["clay"] + ("clay (measured)",),
    "felt": _FITS["felt"] + ("felt (measured; retro-reflective third lobe)",),
    "primer": _FITS["primer"] + ("primer (measured)",),
    "brushed-metal": _FITS["brushed-metal"] + ("brushed metal (measured; the fit is isotropic)",),
    "phong-lobe": ((0.2, 0.2, 0.2), ((-1.0, 1.0, -1.0, 40.0, (0.5, 0.5, 0.5)),),
                   "Ct = Cb = −1, Cn = 1: the usual Phong lobe about the mirror direction"),
    "isotropic": ((0.2, 0.2, 0.2), ((-0.8, 1.0, -0.8, 25.0, (0.6, 0.6, 0.6)),),
                  "Ct = Cb: isotropic, the surface's orientation about its normal does not matter"),
    "off-specular": ((0.2, 0.2, 0.2), ((-1.0, 0.6, -1.0, 30.0, (2.0, 2.0, 2.0)),),
                     "|Cn| < |Ct|: the specular maximum off the mirror direction, nearer the tangent plane"),
    "back-reflection": ((0.2, 0.2, 0.2), ((1.0, 1.0, 1.0, 20.0, (0.5, 0.5, 0.5)),),
                        "Ct, Cb > 0: light reflected back towards where it comes from (retro-reflection)"),
    "anisotropic": ((0.05, 0.05, 0.05), ((-1.0, 1.0, 0.3, 60.0, (0.8, 0.8, 0.8)),),
                    "sign(Ct) ≠ sign(Cb): anisotropic reflection, as of brushed or grooved metal"),
}
