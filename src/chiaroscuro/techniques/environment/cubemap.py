"""Environment cube maps (TECHNIQUES.md §0.4, environment chapter of the lecture).

Faces in WebGPU's order +X, −X, +Y, −Y, +Z, −Z; texel (row y, column x) of face f at face coordinates
s = 2(x + ½)/N − 1, t = 2(y + ½)/N − 1 looks along (unnormalised) FACE_AXES[f](s, t) — the cube-map
convention of OpenGL / Vulkan / WebGPU, which the direction-encoding test checks on the GPU.
dω of a texel ≈ (4/N²) / (1 + s² + t²)^{3/2}.

The environment's light on surfaces comes from its cos^n-prefiltered cube (prefilter.py, on the GPU, cached
per device and size on the Environment; Environment.prefiltered() reads its levels back as numpy arrays).
"""

from __future__ import annotations

import numpy as np

from ...errors import InputError
from ...scene.material import _rgb, srgb_to_linear
from ...render.cube_tables import FACE_AXES, face_directions  # noqa: F401  (the cube convention, the core's)
from .prefilter import DEFAULT_SIZE, check_size, prefiltered_cube

def texel_solid_angles(n: int) -> np.ndarray:
    """6×n×n solid angles of the texels (sum 4π up to the midpoint rule's error)."""
    c = (np.arange(n) + 0.5) / n * 2 - 1
    s, t = np.meshgrid(c, c)
    w = (4.0 / n ** 2) / (1 + s * s + t * t) ** 1.5
    return np.broadcast_to(w, (6, n, n)).copy()


def direction_to_face(d: np.ndarray):
    """Unit directions (...×3) -> (face index, s, t) of the cube-map convention."""
    d = np.asarray(d, np.float64)
    ax = np.argmax(np.abs(d), axis=-1)
    x, y, z = d[..., 0], d[..., 1], d[..., 2]
    m = np.take_along_axis(np.abs(d), ax[..., None], -1)[..., 0]
    pos = np.take_along_axis(d, ax[..., None], -1)[..., 0] > 0
    face = ax * 2 + (~pos)
    s = np.select([face == 0, face == 1, face == 2, face == 3, face == 4, face == 5], [-z, z, x, x, x, -x])
    t = np.select([face == 0, face == 1, face == 2, face == 3, face == 4, face == 5], [-y, -y, z, -z, -y, -y])
    return face, s / m, t / m


class Environment:
    """A linear-radiance cube map: ``scene.environment = cs.Environment(...)``.

    Build it from ``faces`` (6×N×N×3 array, WebGPU face order +X −X +Y −Y +Z −Z), with
    Environment.from_images (six images), .from_equirect (a 2:1 latitude–longitude image, +Y up, u = 0 at −Z
    turning towards +X), .from_function (fn(directions ...×3) -> radiance ...×3) or .direction_encoding(N)
    (every texel holds its own unit direction: the test oracle). `format` is the cube texture's
    (rgba16float, filterable everywhere, or rgba32float, then sampled without filtering). `prefilter_size`:
    texels per face of the cos^n-prefiltered cube the environment lights surfaces with (prefilter.py), a
    power of two from 32 to 2048."""

    FORMATS = ("rgba16float", "rgba32float")

    def __init__(self, faces, format: str = "rgba16float", name: str = "environment", prefilter_size: int = DEFAULT_SIZE):
        try:
            faces = np.asarray(faces, dtype=np.float32)
        except (TypeError, ValueError):
            raise InputError(f"environment faces must be an array 6×N×N×3 of numbers, got {type(faces).__name__}") from None
        if faces.ndim != 4 or faces.shape[0] != 6 or faces.shape[1] != faces.shape[2] or faces.shape[3] not in (3, 4):
            raise InputError(f"environment faces must be an array 6×N×N×3, got shape {faces.shape}")
        if faces.shape[1] < 1 or not np.all(np.isfinite(faces)):
            raise InputError("environment faces must be finite numbers with N >= 1")
        if format not in self.FORMATS:
            raise InputError(f"environment format must be one of {', '.join(self.FORMATS)}, got {format!r}")
        self._prefilter_size = check_size(prefilter_size)
        self.faces = np.ascontiguousarray(faces[..., :3])
        self.faces.setflags(write=False)
        self.size = faces.shape[1]
        self.format = format
        self.name = name
        self._derived: dict = {}

    @property
    def prefilter_size(self) -> int:
        """The size of the cube the environment lights surfaces with (read-only: its GPU copies are cached on
        this object; make a new Environment for another size)."""
        return self._prefilter_size

    @classmethod
    def from_function(cls, fn, size: int = 64, **kwargs) -> "Environment":
        """A procedural sky: fn(unit directions 6×N×N×3) -> linear radiance (same shape, or broadcastable)."""
        if not callable(fn):
            raise InputError(f"Environment.from_function needs a callable fn(directions) -> radiance, got {type(fn).__name__}")
        size = _size(size)
        d = face_directions(size)
        values = fn(d)
        try:
            values = np.broadcast_to(np.asarray(values, np.float32), d.shape)
        except (TypeError, ValueError):
            shape = np.shape(values) if not isinstance(values, str) else "a string"
            raise InputError(f"Environment.from_function: fn(directions {d.shape}) must return radiance of that shape "
                             f"(or one that broadcasts to it), got {shape}") from None
        return cls(values, **kwargs)

    @classmethod
    def direction_encoding(cls, size: int = 64, **kwargs) -> "Environment":
        """Every texel stores its own unit direction (TECHNIQUES.md §0.4): reads back the lookup vector."""
        return cls(face_directions(_size(size)), **{"name": "direction encoding", **kwargs})

    @classmethod
    def constant(cls, radiance=(1.0, 1.0, 1.0), size: int = 8, **kwargs) -> "Environment":
        rgb = np.asarray(_rgb(radiance, "a constant environment's radiance"), np.float32)
        return cls.from_function(lambda d: rgb, size, **{"name": "constant", **kwargs})

    @classmethod
    def from_equirect(cls, image, size: int | None = None, **kwargs) -> "Environment":
        """A latitude–longitude image (H×W×3 linear floats, W = 2H; or a path/PIL image, sRGB-decoded)."""
        img = _load_linear(image)
        if img.ndim != 3 or img.shape[1] != 2 * img.shape[0]:
            raise InputError(f"an equirectangular environment must be 2:1 (W = 2H), got {img.shape[1]}×{img.shape[0]}")
        size = _size(size or max(8, img.shape[0] // 2))
        d = face_directions(size)
        u = (np.arctan2(d[..., 0], -d[..., 2]) / (2 * np.pi)) % 1.0
        v = np.arccos(np.clip(d[..., 1], -1, 1)) / np.pi
        h, w = img.shape[:2]
        x = np.clip((u * w).astype(int), 0, w - 1)
        y = np.clip((v * h).astype(int), 0, h - 1)
        return cls(img[y, x, :3], **kwargs)

    @classmethod
    def from_images(cls, images, **kwargs) -> "Environment":
        """Six square images in the order +X −X +Y −Y +Z −Z (arrays of linear floats, or paths/PIL images)."""
        if isinstance(images, (str, bytes)) or not hasattr(images, "__iter__"):
            raise InputError(f"Environment.from_images needs a list of six images (+X −X +Y −Y +Z −Z), got {images!r}")
        images = list(images)
        if len(images) != 6:
            raise InputError(f"Environment.from_images needs six images (+X −X +Y −Y +Z −Z), got {len(images)}")
        faces = [_load_linear(im) for im in images]
        if len({f.shape for f in faces}) != 1:
            raise InputError(f"the six environment images must share one square size, got {[f.shape[:2] for f in faces]}")
        return cls(np.stack([f[..., :3] for f in faces]), **kwargs)

    def prefiltered(self, gpu=None, size: int | None = None, progress: bool | None = None) -> list:
        """The prefiltered cube's levels as numpy arrays: level k (6×m×m×3 float32, m = size >> k) holds P_n,
        n = prefilter.GLOSSY_EXPONENTS[k], at the texel centres (face_directions(m)). Built on the GPU (the
        shared device by default) at `size` (default self.prefilter_size) and cached; `progress`: a tqdm bar
        (None: on a terminal, for big sizes)."""
        from ...gpu.device import get_gpu

        return prefiltered_cube(gpu or get_gpu(), self, size, progress).levels()

    def lookup(self, directions) -> np.ndarray:
        """Nearest-texel radiance along unit directions (numpy, for tests and tools)."""
        f, s, t = direction_to_face(directions)
        n = self.size
        x = np.clip(((s + 1) / 2 * n).astype(int), 0, n - 1)
        y = np.clip(((t + 1) / 2 * n).astype(int), 0, n - 1)
        return self.faces[f, y, x]

    def __repr__(self):
        return f"Environment({self.name!r}, {self.size}×{self.size}, {self.format})"


def _size(size) -> int:
    if not isinstance(size, (int, np.integer)) or size < 1 or size > 4096:
        raise InputError(f"an environment face size must be an integer from 1 to 4096, got {size!r}")
    return int(size)


def _load_linear(image) -> np.ndarray:
    if isinstance(image, np.ndarray) and image.dtype.kind == "f":
        return image.astype(np.float32)
    from ...scene.material import load_texture

    return srgb_to_linear(np.asarray(load_texture(image), np.float32)[..., :3] / 255.0).astype(np.float32)
