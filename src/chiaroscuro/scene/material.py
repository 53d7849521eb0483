"""Blinn-Phong materials: plain data, never touching wgpu."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import InputError
from .height_map import check_height_field, open_image


def _rgb(value, what):
    """Three non-negative linear floats from (r, g, b) or a colour string: a CSS name or #rgb / #rrggbb."""
    if isinstance(value, str):
        return color_from_string(value, what)
    try:
        arr = np.asarray(value, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        arr = None
    if arr is None or arr.shape != (3,) or not np.all(np.isfinite(arr)) or np.any(arr < 0):
        raise InputError(f"{what} must be three non-negative numbers or a colour name such as 'red' or '#ff8000', got {value!r}")
    return tuple(float(x) for x in arr)


def _is_real(value) -> bool:
    """A real number: int, float or a numpy one; not a bool, a string or an array."""
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_))


def color_from_string(text: str, what: str = "a colour") -> tuple:
    """A CSS colour name ('red', 'steelblue') or hex ('#f80', '#ff8800') as linear RGB: the string names
    an sRGB colour, as on the web, so it is decoded (PIL.ImageColor reads the name)."""
    from PIL import ImageColor

    try:
        r, g, b = ImageColor.getrgb(text.strip())[:3]
    except ValueError:
        raise InputError(f"{what} {text!r} is not a colour name or #rrggbb hex; use e.g. 'red', '#ff8000' or (1.0, 0.2, 0.0)") from None
    return tuple(float(srgb_to_linear(c / 255.0)) for c in (r, g, b))


def srgb_to_linear(c):
    """The sRGB transfer function's inverse (IEC 61966-2-1), elementwise."""
    c = np.asarray(c, dtype=np.float64)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def _loaded(value, dtype, ndim) -> bool:
    """Whether `value` is already what a loader returns: a read-only C-contiguous array of that dtype and rank."""
    return (isinstance(value, np.ndarray) and value.dtype == dtype and value.ndim == ndim and not value.flags.writeable
            and value.flags.c_contiguous)


def load_texture(value) -> np.ndarray:
    """H×W×4 uint8 sRGB texels from a path, a PIL image or an array (float in [0,1] or uint8)."""
    if _loaded(value, np.uint8, 3) and value.shape[2] == 4:
        return value  # another material's texels (read-only): shared, so their GPU copy is too
    image = open_image(value, "texture")
    if image is not None:
        arr = np.asarray(image.convert("RGBA"), dtype=np.uint8).copy()
        arr.flags.writeable = False
        return arr
    arr = np.asarray(value)
    if arr.ndim == 2:
        arr = np.repeat(arr[..., None], 3, axis=2)
    if arr.ndim != 3 or arr.shape[2] not in (3, 4) or arr.shape[0] < 1 or arr.shape[1] < 1:
        raise InputError(f"a texture must be an H×W×3 or H×W×4 array, got shape {arr.shape}")
    if arr.dtype.kind not in "biuf":
        raise InputError(f"a texture must be an array of numbers, got {arr.dtype} values")
    if arr.dtype != np.uint8:
        if not np.all(np.isfinite(arr)):
            raise InputError("a texture must not contain NaN or infinite values")
        arr = (np.clip(arr, 0, 1) * 255 + 0.5).astype(np.uint8)
    if arr.shape[2] == 3:
        arr = np.concatenate([arr, np.full(arr.shape[:2] + (1,), 255, np.uint8)], axis=2)
    # A read-only copy: the GPU texture is made once per material, so later edits of the caller's
    # array must not be able to reach (or silently miss) it.
    arr = np.array(arr, dtype=np.uint8, order="C", copy=True)
    arr.flags.writeable = False
    return arr


class Brdf:
    """A material's BRDF slot choice (render/shading.py): plain data naming the slot that shades it."""

    slot_name = ""
    #: The BRDF is defined in the surface's tangent frame (its slot reads Surface.tangent/bitangent): a
    #: material with the plain vertex normal then carries the mesh's frame (VertexNormal(tangent_frame=True)).
    needs_tangent_frame = False


@dataclass(frozen=True)
class BlinnPhong(Brdf):
    """kd · max(N·L, 0) + ks · max(N·H, 0)^shininess (N·L > 0): the material's own diffuse, specular, shininess."""

    slot_name = "blinn-phong"


@dataclass(frozen=True, eq=False)
class Toon(Brdf):
    """Toon ("cartoon-style", the lecture's NPR slides) BRDF: diffuse = kd · ramp(max(N·L, 0)), the ramp a
    1-D texture read with nearest filtering; specular = ks where (N·H)^shininess > highlight, else 0.

    `ramp`: values in [0, 1] (N, or N×3 for a coloured ramp), texel k covering N·L in [k/N, (k+1)/N);
    None: `bands` flat bands, texel k = k/(bands − 1), today's q(t) = min(floor(t·B), B − 1)/(B − 1)."""

    slot_name = "toon"
    bands: int = 3
    ramp: object = None
    highlight: float = 0.5

    def __post_init__(self):
        if isinstance(self.bands, bool) or not isinstance(self.bands, (int, np.integer)) or not 2 <= self.bands <= 256:
            raise InputError(f"a toon BRDF's bands must be a whole number from 2 to 256, got {self.bands!r}")
        if not (_is_real(self.highlight) and np.isfinite(self.highlight) and 0.0 <= self.highlight <= 1.0):
            raise InputError(f"a toon BRDF's highlight threshold must be in [0, 1], got {self.highlight!r}")
        if self.ramp is None:
            ramp = np.arange(self.bands, dtype=np.float64) / (self.bands - 1)
        else:
            try:
                ramp = np.asarray(self.ramp, dtype=np.float64)
            except (TypeError, ValueError):
                ramp = np.zeros((0,))
            if ramp.ndim == 1:
                pass
            elif not (ramp.ndim == 2 and ramp.shape[1] == 3):
                ramp = np.zeros((0,))
            if not (1 <= len(ramp) <= 4096 and np.all(np.isfinite(ramp)) and np.all((ramp >= 0) & (ramp <= 1))):
                raise InputError(f"a toon ramp must be 1 to 4096 values in [0, 1] (or N×3 colours), got {self.ramp!r}")
        rgb = np.repeat(ramp[:, None], 3, axis=1) if ramp.ndim == 1 else ramp
        rgb = np.array(rgb, dtype=np.float32, order="C")
        rgb.flags.writeable = False
        object.__setattr__(self, "ramp", rgb)
        object.__setattr__(self, "bands", int(self.bands))
        object.__setattr__(self, "highlight", float(self.highlight))

    def at(self, n_dot_l):
        """numpy twin of the ramp lookup: the ramp's RGB at max(N·L, 0) (nearest texel)."""
        t = np.maximum(np.asarray(n_dot_l, np.float64), 0.0)
        k = np.minimum(np.floor(t * len(self.ramp)), len(self.ramp) - 1).astype(int)
        return self.ramp[k]


class Tone:
    """A material's tone slot choice (render/shading.py): plain data naming the slot that turns the shaded
    colour into what is drawn (None: drawn as it is)."""

    slot_name = ""


class Subsurface:
    """A material's subsurface slot choice (render/shading.py; techniques/subsurface): plain data naming the
    slot that adds light scattered inside the solid (None: an opaque surface).  Depth-map absorption
    (cs.Absorption) and texture-space diffusion (cs.TextureSpaceDiffusion) are such choices."""

    slot_name = ""

    def check_mesh(self, mesh, name: str):
        """Refuse a mesh the choice cannot shade (one sentence, InputError); the default accepts every mesh."""


def load_height_field(value, what: str = "a height map") -> np.ndarray:
    """An H×W float32 height field in [0, 1] (scene/height_map.check_height_field), read-only: the GPU copy is
    made once per array, so later edits of the caller's array must not reach (or silently miss) it."""
    if _loaded(value, np.float32, 2):
        return value  # another choice's heights (read-only): shared, so their GPU copy is too
    image = open_image(value, "height map")  # a file is named as a height map, whichever map reads it
    arr = np.array(check_height_field(value if image is None else image, what), dtype=np.float32, order="C", copy=True)
    arr.flags.writeable = False
    return arr


def _positive(value, what, upper=None):
    if not (_is_real(value) and np.isfinite(value) and value > 0 and (upper is None or value <= upper)):
        bound = f" and at most {upper}" if upper is not None else ""
        raise InputError(f"{what} must be a positive number{bound}, got {value!r}")
    return float(value)


def _whole(value, what, low, high):
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not low <= value <= high:
        raise InputError(f"{what} must be a whole number from {low} to {high}, got {value!r}")
    return int(value)


class SurfaceDetail:
    """A material's surface slot choice (render/shading.py; techniques/surface): plain data naming the slot
    that finds the shading normal (and uv, position) at each fragment."""

    slot_name = ""
    #: Whether the choice needs the mesh's uvs (every surface-detail map does).
    needs_uvs = True

    #: How far (in the mesh's units) below the mesh the surface the slot draws (and writes the depth of) may
    #: lie: scene bounds include it, so light views and fitted cameras do not clip it.
    reach = 0.0

    def depth_tolerance(self, mesh) -> float:
        """How far (in the mesh's units) the surface the slot traces may lie from the exact one: a shadow map's
        light pass pushes a traced surface this far away from the light, so that the camera's trace of the
        same point is not shadowed by the light's.  0 for surfaces that stay on the mesh."""
        return 0.0


NORMALISE_CHOICES = ("normalize", "cube")


@dataclass(frozen=True)
class VertexNormal(SurfaceDetail):
    """The interpolated vertex normal (the default).  `tangent_frame=True` also carries the mesh's tangent
    frame (T = +u, B = +v, from its uvs) to the BRDF, for BRDFs defined in it (anisotropic Lafortune lobes,
    spatial BRDFs); a material whose BRDF needs it gets it (Material.brdf.needs_tangent_frame)."""

    tangent_frame: bool = False
    #: How the interpolated normal is made unit: "normalize" (arithmetic), or "cube": a lookup in the
    #: normalisation cube map (techniques/function_tables; the lecture's cube map as a function table).
    normalise: str = "normalize"

    def __post_init__(self):
        if not isinstance(self.tangent_frame, (bool, np.bool_)):
            raise InputError(f"VertexNormal's tangent_frame must be True or False, got {self.tangent_frame!r}")
        if self.normalise not in NORMALISE_CHOICES:
            raise InputError(f"VertexNormal's normalise must be one of {', '.join(map(repr, NORMALISE_CHOICES))}, "
                             f"got {self.normalise!r}")
        if self.tangent_frame and self.normalise == "cube":
            raise InputError("VertexNormal(normalise='cube') carries no tangent frame: use tangent_frame=True with "
                             "normalise='normalize', or the cube without the frame (isotropic BRDFs)")

    @property
    def slot_name(self):
        if self.normalise == "cube":
            return "vertex-normal-cube"
        return "vertex-frame" if self.tangent_frame else "vertex-normal"

    @property
    def needs_uvs(self):
        return bool(self.tangent_frame)


@dataclass(frozen=True)
class NormalMapped(SurfaceDetail):
    """The material's own normal map (Material.normal_map, .normal_scale, .normal_map_space) decoded into the
    shading normal: chosen by Material itself when it has a normal map and no other surface choice."""

    slot_name = "normal-map"


@dataclass(frozen=True, eq=False)
class BumpMap(SurfaceDetail):
    """Bump mapping (Blinn 1978; the lecture's "bump-map" slides): the normal tilted by the height field's
    gradient, N' = normalize(N − scale·(∂h/∂u·T/|∂P/∂u| + ∂h/∂v·B/|∂P/∂v|)), central differences.

    `height`: H×W in [0, 1] (array, path or image); `scale`: the height of h = 1 in the mesh's own units (the
    object's transform scales it with the mesh).  With an
    environment map the reflected and refracted directions use the tilted normal (bump + environment)."""

    height: object
    scale: float = 0.02
    slot_name = "bump-map"

    def __post_init__(self):
        object.__setattr__(self, "height", load_height_field(self.height, "a bump map's height"))
        object.__setattr__(self, "scale", _positive(self.scale, "a bump map's scale"))


@dataclass(frozen=True, eq=False)
class Parallax(SurfaceDetail):
    """Parallax mapping (Kaneko et al. 2001) with offset limiting (Welsh 2004), or parallax occlusion mapping
    (Tatarchuk 2006): the surface carved `depth` (the mesh's own units, scaled with its transform) into the
    mesh, h = 1 on the mesh, h = 0 `depth` below; the uv where the view ray meets it is found per fragment;
    silhouettes and the depth buffer stay the mesh's (techniques/surface/parallax.wgsl).

    `occlusion` False: offset limiting, uv' = uv − (1 − h(uv))·depth·V.xy (no division by V.z), one lookup.
    True: a linear search in n = lerp(max_steps, min_steps, |V.z|) steps, refined by intersecting the last two
    samples' segment; `self_shadow`: a second march towards each light, a hard shadow (0 or 1) where the
    height field rises above it.  The shading normal is the material's normal map at the found uv when it has
    one, else the height field's."""

    height: object
    depth: float = 0.05
    occlusion: bool = True
    min_steps: int = 8
    max_steps: int = 32
    self_shadow: bool = False
    slot_name = "parallax"

    def __post_init__(self):
        object.__setattr__(self, "height", load_height_field(self.height, "a parallax map's height"))
        object.__setattr__(self, "depth", _positive(self.depth, "a parallax map's depth"))
        for name in ("occlusion", "self_shadow"):
            if not isinstance(getattr(self, name), bool):
                raise InputError(f"a parallax map's {name} must be True or False, got {getattr(self, name)!r}")
        object.__setattr__(self, "min_steps", _whole(self.min_steps, "a parallax map's min_steps", 1, 256))
        object.__setattr__(self, "max_steps", _whole(self.max_steps, "a parallax map's max_steps", self.min_steps, 256))


@dataclass(frozen=True, eq=False)
class DistanceMapped(SurfaceDetail):
    """Per-pixel displacement with a distance map (Donnelly, GPU Gems 2 ch. 8; the lecture's displacement
    mapping and distance volume slides): the surface carved `depth` (in the mesh's own units) into the mesh as Parallax,
    found by sphere tracing a 3-D distance texture (bake/distance_map.py: exact Euclidean distances to the
    carved solid, one texel = 1 in u and v) for `iterations` steps in tangent space.  Fragments whose ray
    leaves the volume miss (the fragment is discarded: the mesh is the hull and must enclose the shape); the
    traced depth is written, so the depth pre-pass, shadows and the AOVs see the carved surface.  `slices`:
    the distance texture's depth resolution."""

    height: object
    depth: float = 0.05
    iterations: int = 16
    slices: int = 16
    slot_name = "distance-map"

    def depth_tolerance(self, mesh) -> float:
        """One height-map texel: the march's error bound from two viewpoints (the slot's tests measure p99 0.7)."""
        return float(mesh.uv_scale[0] / self.height.shape[1])

    def __post_init__(self):
        object.__setattr__(self, "height", load_height_field(self.height, "a distance map's height"))
        object.__setattr__(self, "depth", _positive(self.depth, "a distance map's depth"))
        object.__setattr__(self, "iterations", _whole(self.iterations, "a distance map's iterations", 1, 256))
        object.__setattr__(self, "slices", _whole(self.slices, "a distance map's slices", 2, 64))  # the bake's MAX_SLICES

    @property
    def reach(self) -> float:
        return self.depth


NORMAL_MAP_SPACES = ("tangent", "object")

#: Material.fresnel's models (True means "schlick"): Schlick's approximation, or the exact unpolarised
#: dielectric reflectance ½(r_s² + r_p²) with total internal reflection from inside.
FRESNEL_MODELS = ("schlick", "exact")

#: How a surface choice is named in messages.
_SURFACE_NAMES = {NormalMapped: "normal map", BumpMap: "bump map", Parallax: "parallax map", DistanceMapped: "distance map"}


def check_surface(mesh, material, name: str):
    """Refuse a surface choice the mesh cannot carry: maps need the mesh's uvs; a distance map's carved
    surface must fit inside a closed mesh (the hull it is traced in)."""
    choice = material.surface
    what = _SURFACE_NAMES.get(type(choice), "surface detail")
    if getattr(material.brdf, "needs_uvs", False) and not mesh.has_uvs:
        raise InputError(f"object {name!r}: its material's BRDF reads maps at the mesh's texture coordinates, and its "
                         "mesh has none (give the mesh uvs, or drop the lobe maps)")
    if isinstance(choice, VertexNormal) and choice.needs_uvs and not mesh.has_uvs:
        if material.brdf.needs_tangent_frame:
            raise InputError(f"object {name!r}: its material's BRDF is anisotropic and needs the mesh's tangent frame, "
                             "which comes from texture coordinates, and its mesh has none (give the mesh uvs, or make the "
                             "lobes isotropic: Ct = Cb)")
        raise InputError(f"object {name!r}: its material's VertexNormal(tangent_frame=True) needs the mesh's tangent "
                         "frame, which comes from texture coordinates, and its mesh has none (give the mesh uvs, or drop "
                         "tangent_frame)")
    if choice.needs_uvs and not mesh.has_uvs:
        raise InputError(f"object {name!r}: its material's {what} needs texture coordinates, and its mesh has none "
                         "(give the mesh uvs, or drop the map)")
    if material.subsurface is not None:
        material.subsurface.check_mesh(mesh, name)
    if isinstance(choice, DistanceMapped) and mesh.is_closed:
        thickness = float(np.min(np.ptp(mesh.vertices, axis=0)))
        if choice.depth >= thickness:
            raise InputError(f"object {name!r}: the distance map's depth {choice.depth:g} is bigger than its mesh "
                             f"({thickness:g} thick): the mesh is the hull the surface is carved into and must enclose it")


#: The Material fields holding a texture (diffuse and the per-term ones): the renderer draws an object
#: with or without each, so a material swap that changes one is structural (scene.SceneObject.material).
TEXTURE_FIELDS = ("texture", "specular_texture", "shininess_texture", "emissive_texture")


@dataclass(frozen=True, eq=False)
class Material:
    """color = emissive + ambient·scene.ambient + Σ lights radiance·att·(diffuse·tex·max(N·L,0) + specular·max(N·H,0)^shininess).

    Colours are linear (r, g, b) triples, or strings naming an sRGB colour: CSS names ('red',
    'steelblue') and hex ('#ff8000', '#f80'), decoded to linear."""

    diffuse: tuple | None = None  # None: the BRDF's own (a Lafortune preset's fitted ρd), else (0.8, 0.8, 0.8)
    ambient: tuple | None = None  # defaults to the diffuse colour
    specular: tuple = (0.0, 0.0, 0.0)
    shininess: float = 32.0
    emissive: tuple = (0.0, 0.0, 0.0)
    texture: object = None  # diffuse texture (sRGB): path, PIL image or array; multiplies `diffuse`
    two_sided: bool = False  # draw back faces too (open meshes, planes seen from below)
    # Environment map (techniques/environment, scene.environment): colour = (1 − r − t)·(the above +
    # environment_lighting·(diffuse·irradiance(N) + specular·prefiltered_shininess(R))) + r·env(R) + t·env(T).
    reflectivity: float = 0.0  # r: mirror reflection env(reflect(I, N))
    transmission: float = 0.0  # t: refraction env(refract(I, N, 1/ior)) (total internal reflection: env(R))
    ior: object = 1.5  # index of refraction, or three (r, g, b) for chromatic dispersion
    environment_lighting: float = 0.0  # weight of the irradiance / prefiltered glossy environment light
    dynamic_environment: bool = False  # reflect/refract a cube map of the scene rendered each frame from its centre
    # Fresnel F(θ) per channel: the mirror weight becomes (r + t)·F(θ), refraction t·(1 − F) and the local terms
    # 1 − r·F − t (Material's environment formula then conserves energy at every angle).  False: none;
    # "schlick" (or True): F0 + (1 − F0)(1 − cos θ)^5, F0 = ((ior − 1)/(ior + 1))²; "exact": the unpolarised
    # dielectric ½(r_s² + r_p²) from Snell's law, air → ior on front faces, ior → air on back faces (F = 1 under
    # total internal reflection).  Stored as False, "schlick" or "exact".
    fresnel: object = False
    # The BRDF slot: BlinnPhong() (default) or Toon(...); a frame-wide style (Recipe(shading="toon")) overrides it.
    brdf: object = None
    # The tone slot: None (the shaded colour as it is) or a Tone choice (techniques/npr: Hatching(...)).
    tone: object = None
    # Per-term textures (spatially varying parameters), each multiplying its term; images, paths or arrays.
    specular_texture: object = None  # sRGB colour × specular
    shininess_texture: object = None  # linear, red channel × shininess
    emissive_texture: object = None  # sRGB colour × emissive
    # Normal map (linear, n = 2·rgb − 1): in the mesh's tangent space (glTF/OpenGL: +x = +u, +y = +v, +z = N;
    # DirectX maps flip green) or in object space; normal_scale scales the tangent-space x and y (glTF's
    # normalTexture.scale).  Needs the mesh's uvs (tangent space) — and is read at the parallax/distance-map uv.
    normal_map: object = None
    normal_scale: float = 1.0
    normal_map_space: str = "tangent"
    # The surface slot: None (the vertex normal, or the normal map when there is one), BumpMap(...),
    # Parallax(...) or DistanceMapped(...) (techniques/surface).
    surface: object = None
    # The subsurface slot: None (opaque) or a Subsurface choice (techniques/subsurface: Absorption(...),
    # TextureSpaceDiffusion(...)), light scattered inside the solid joining the surface's own lighting.
    subsurface: object = None

    def __post_init__(self):
        for name in ("reflectivity", "transmission", "environment_lighting"):
            value = getattr(self, name)
            if not (_is_real(value) and np.isfinite(value) and 0.0 <= value):
                raise InputError(f"a material's {name} must be a non-negative number, got {value!r}")
        if not isinstance(self.dynamic_environment, bool):
            raise InputError(f"a material's dynamic_environment must be True or False, got {self.dynamic_environment!r}")
        if self.reflectivity + self.transmission > 1.0:
            raise InputError(f"a material's reflectivity + transmission must be at most 1, got {self.reflectivity + self.transmission!r}")
        iors = np.ravel(np.asarray(self.ior, dtype=object)) if not isinstance(self.ior, (int, float)) else [self.ior]
        if len(iors) not in (1, 3) or not all(isinstance(v, (int, float)) and np.isfinite(v) and v > 0 for v in iors):
            raise InputError(f"a material's ior must be a positive number or three (r, g, b), got {self.ior!r}")
        object.__setattr__(self, "ior", float(iors[0]) if len(iors) == 1 else tuple(float(v) for v in iors))
        if self.diffuse is None:
            own = getattr(self.brdf, "diffuse", None) if isinstance(self.brdf, Brdf) else None
            object.__setattr__(self, "diffuse", own if own is not None else (0.8, 0.8, 0.8))
        object.__setattr__(self, "diffuse", _rgb(self.diffuse, "a material's diffuse colour"))
        object.__setattr__(self, "ambient", _rgb(self.diffuse if self.ambient is None else self.ambient, "a material's ambient colour"))
        object.__setattr__(self, "specular", _rgb(self.specular, "a material's specular colour"))
        object.__setattr__(self, "emissive", _rgb(self.emissive, "a material's emissive colour"))
        if not (_is_real(self.shininess) and np.isfinite(self.shininess) and self.shininess >= 0):
            raise InputError(f"a material's shininess must be a non-negative number, got {self.shininess!r}")
        if not isinstance(self.two_sided, (bool, np.bool_)):
            raise InputError(f"a material's two_sided must be True or False, got {self.two_sided!r}")
        for name in TEXTURE_FIELDS:
            if getattr(self, name) is not None:
                try:
                    object.__setattr__(self, name, load_texture(getattr(self, name)))
                except InputError as exc:
                    raise InputError(f"a material's {name}: {exc}") from None
        if isinstance(self.fresnel, (bool, np.bool_)):
            object.__setattr__(self, "fresnel", "schlick" if self.fresnel else False)
        elif not (isinstance(self.fresnel, str) and self.fresnel in FRESNEL_MODELS):
            raise InputError(f"a material's fresnel must be True or False, 'schlick' or 'exact', got {self.fresnel!r}")
        if self.normal_map is not None:
            try:
                object.__setattr__(self, "normal_map", load_texture(self.normal_map))
            except InputError as exc:
                raise InputError(f"a material's normal_map: {exc}") from None
        if not (_is_real(self.normal_scale) and np.isfinite(self.normal_scale)):
            raise InputError(f"a material's normal_scale must be a number, got {self.normal_scale!r}")
        object.__setattr__(self, "normal_scale", float(self.normal_scale))
        if self.normal_map_space not in NORMAL_MAP_SPACES:
            raise InputError(f"a material's normal_map_space must be 'tangent' or 'object', got {self.normal_map_space!r}")
        if self.surface is None:
            object.__setattr__(self, "surface", NormalMapped() if self.normal_map is not None else VertexNormal())
        elif not isinstance(self.surface, SurfaceDetail):
            raise InputError("a material's surface must be chiaroscuro.VertexNormal(...), BumpMap(...), Parallax(...) or DistanceMapped(...), "
                             f"got {self.surface!r}")
        elif isinstance(self.surface, BumpMap) and self.normal_map is not None:
            raise InputError("a material has both a normal map and a bump map: choose one (both set the shading normal)")
        elif isinstance(self.surface, VertexNormal) and self.normal_map is not None:
            raise InputError("a material has both a normal map and surface=VertexNormal(...): choose one (both set the "
                             "shading normal; leave surface unset to use the normal map)")
        if self.brdf is None:
            object.__setattr__(self, "brdf", BlinnPhong())
        elif not isinstance(self.brdf, Brdf):
            raise InputError("a material's brdf must be chiaroscuro.BlinnPhong(), Toon(...) or Lafortune(...), "
                             f"got {self.brdf!r}")
        if self.brdf.needs_tangent_frame and isinstance(self.surface, VertexNormal) and self.surface.normalise == "cube":
            raise InputError("a material's BRDF is anisotropic and needs the mesh's tangent frame, which "
                             "VertexNormal(normalise='cube') does not carry: drop normalise='cube' or make the lobes isotropic")
        if self.brdf.needs_tangent_frame and isinstance(self.surface, VertexNormal) and not self.surface.tangent_frame:
            object.__setattr__(self, "surface", VertexNormal(tangent_frame=True))
        if self.tone is not None and not isinstance(self.tone, Tone):
            raise InputError(f"a material's tone must be None or a tone choice such as chiaroscuro.Hatching(...), got {self.tone!r}")
        if self.subsurface is not None and not isinstance(self.subsurface, Subsurface):
            raise InputError("a material's subsurface must be None or a subsurface choice such as chiaroscuro.Absorption(...) "
                             f"or TextureSpaceDiffusion(...), got {self.subsurface!r}")
