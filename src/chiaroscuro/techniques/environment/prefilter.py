"""GPU prefiltering of environment maps (TECHNIQUES.md §9; issue 11's "environment lighting of lobes").

One rgba16float cube texture of size S (Environment.prefilter_size, a power of two from 32 to 2048) whose mip
level k holds P_n for n = GLOSSY_EXPONENTS[k] at S >> k texels per face:

    P_n(r) = ∫ L(w) (n + 1)/(2π) max(r·w, 0)^n dw        n = 256, 64, 16, 4, 1, 0

(n = 1: the irradiance / π, what a white Lambertian surface reflects; n = 0: the hemisphere's mean). The lobe
width ≈ 1/√n halves from level to level like the texel size, so every level has ≈ 5 texels per lobe width.

Two compute passes (prefilter.wgsl): the faces are uploaded as level 0 of a source cube whose mip chain is
box-filtered on the GPU ("shrink"), then every output texel is a deterministic filtered-importance-sampling
quadrature ("prefilter"), QUADRATURE[k] directions about r with weights, each reading the source at the mip
level of its share of the sphere (LOD_BIAS below it). The narrow lobes (n ≥ 16) use equal-weight directions
distributed exactly as the lobe (u = μ^(n+1) at midpoints, φ on a Fibonacci spiral: P_n = their mean; no
rings for a small bright sun to fall between), the wide ones a Gauss–Jacobi × even-φ product rule. The
direction table of a level is computed once in numpy (the rule, not the integral) and read as a uniform
array. One dispatch per level and face, so a progress bar (tqdm, as the bakes' in bake/) can advance while
a big cube is built; the source is held in rgba16float (radiance above 65504 is clamped there).

The result is cached per (Environment, device, size) on the Environment; Environment.prefiltered() hands
the levels out as numpy arrays.
"""

from __future__ import annotations

import time
import weakref

import numpy as np

from ...errors import InputError
from ...gpu.flags import BU, SS, TU
from ...gpu.layout import Struct, generated_include
from ...gpu.pipelines import bind_group_layout, compute_pipeline, sampler

SHADER = "techniques/environment/prefilter.wgsl"
#: Mip level k of the prefiltered cube holds the normalised Phong lobe of exponent GLOSSY_EXPONENTS[k].
GLOSSY_EXPONENTS = (256.0, 64.0, 16.0, 4.0, 1.0, 0.0)
#: The quadrature per level (prefilter.wgsl): ("spiral", directions) or ("rings", rings, directions per ring),
#: chosen so that every level stays well within 1 % of the exact integral on the tests' sky (≤ 0.41 %
#: measured, tests/environment/test_prefilter.py) and 128² stays under 1 s on lavapipe. The narrow lobes take
#: the spiral (a sharp sun shows no rings), the wide ones — few texels, many directions — the ring rule,
#: more accurate on smooth light.
QUADRATURE = (("spiral", 96), ("spiral", 128), ("spiral", 256), ("rings", 16, 48), ("rings", 16, 48), ("rings", 16, 48))
MAX_SAMPLES = 1024  # the rule's uniform array (prefilter.wgsl): 32 KiB
#: Added to each direction's mip level: 0 reads texels as large as its share of the sphere; below, sharper
#: reads (less blur of smooth light) at the risk of aliasing small bright features.
LOD_BIAS = -0.5
GOLDEN_FRACTION = 0.618033989  # 1 / the golden ratio
DEFAULT_SIZE = 128
SIZES = tuple(1 << k for k in range(5, 12))  # 32 … 2048: level 5 still has 1 texel per face
#: Work (texels × samples) above which `progress=None` shows a bar on a terminal (≈ 1 s on lavapipe).
LONG_WORK = 40e6
FORMAT = "rgba16float"  # filterable everywhere, HDR range up to 65504
FP16_MAX = 65504.0
WORKGROUP = 8

PREFILTER_PARAMS = Struct("PrefilterParams", (
    ("size", "u32", "texels along the written level's face"),
    ("face", "u32", "the face (array layer) this dispatch writes (prefilter)"),
    ("count", "u32", "quadrature directions per texel (prefilter)"),
))
PREFILTER_SAMPLE = Struct("PrefilterSample", (
    ("direction", "vec3<f32>", "unit direction in the frame of r (z along r)"),
    ("lod", "f32", "the source mip level whose texels match the direction's share of the sphere"),
    ("weight", "f32", "quadrature weight (a rule's weights sum to 1)"),
))
generated_include("techniques/environment/prefilter_params.wgsl", (PREFILTER_PARAMS, PREFILTER_SAMPLE), __name__)

#: Pass "shrink": read the finer level texel by texel, write the coarser one (all six layers per dispatch).
SHRINK_LAYOUT = ((0, SS.COMPUTE, "uniform", False), (1, SS.COMPUTE, "unfilterable-texture", "2d-array"),
                 (2, SS.COMPUTE, "storage-texture", (FORMAT, "2d-array")))
#: Pass "prefilter": trilinear reads of the source cube, writes one face of one output level.
PREFILTER_LAYOUT = ((0, SS.COMPUTE, "uniform", False), (3, SS.COMPUTE, "cube-texture", None),
                    (4, SS.COMPUTE, "sampler", None), (5, SS.COMPUTE, "storage-texture", (FORMAT, "2d-array")),
                    (6, SS.COMPUTE, "uniform", False))


def check_size(size) -> int:
    """The prefilter size (texels per face of level 0): a power of two from 32 to 2048."""
    if isinstance(size, bool) or not isinstance(size, (int, np.integer)) or int(size) not in SIZES:
        raise InputError(f"an environment's prefilter_size must be a power of two from {SIZES[0]} to {SIZES[-1]}, "
                         f"got {size!r}")
    return int(size)


def level_sizes(size: int) -> tuple:
    return tuple(size >> k for k in range(len(GLOSSY_EXPONENTS)))


def work(size: int) -> float:
    """Texel-samples of one prefilter at `size` (what the progress bar counts)."""
    return float(sum(6 * m * m * rule_size(rule) for m, rule in zip(level_sizes(size), QUADRATURE)))


def spiral_rule(exponent: float, count: int):
    """`count` equal-weight directions distributed as the lobe: u = μ^(n+1) at the midpoints of [0, 1] and
    φ on a Fibonacci spiral, every direction on its own radius (no rings for a sharp light to fall between)."""
    u = (np.arange(count) + 0.5) / count
    return u ** (1.0 / (exponent + 1.0)), 2 * np.pi * ((np.arange(count) * GOLDEN_FRACTION) % 1.0), np.full(count, 1.0 / count)


def ring_rule(exponent: float, rings: int, steps: int):
    """A product rule: Gauss–Jacobi in μ for the weight μ^n on [0, 1] (exact for polynomials in μ up to
    degree 2·rings − 1) times `steps` evenly spaced φ per ring (each ring turned by the golden fraction of a
    step): spectrally accurate for smooth environments, a linear one exactly."""
    from scipy.special import roots_jacobi

    x, w = roots_jacobi(rings, 0.0, float(exponent))
    turn = (np.arange(rings) * GOLDEN_FRACTION) % 1.0
    phi = 2 * np.pi * (np.arange(steps)[None, :] + turn[:, None]) / steps
    return np.repeat((1.0 + x) / 2.0, steps), phi.reshape(-1), np.repeat(w / w.sum() / steps, steps)


RULES = {"spiral": spiral_rule, "rings": ring_rule}


def quadrature(exponent: float, rule: tuple, source_size: int, source_levels: int) -> np.ndarray:
    """A level's rule (QUADRATURE[k]) for the lobe (n + 1)/(2π) μ^n (μ = cos θ about r) as PREFILTER_SAMPLE
    records. A direction's mip level makes the source texel (mean solid angle 4π / (6 N²) at level 0) as
    large as its share of the sphere, weight / pdf (pdf = (n + 1)/(2π) μ^n: wide in the sparse tail, so a
    small bright light there is averaged, not hit or missed), LOD_BIAS added."""
    mu, phi, weight = RULES[rule[0]](float(exponent), *rule[1:])
    sine = np.sqrt(np.maximum(0.0, 1.0 - mu * mu))
    share = weight * np.exp(-exponent * np.log(mu)) * 2 * np.pi / (exponent + 1.0)
    texel = 4 * np.pi / (6 * source_size ** 2)
    out = np.zeros(MAX_SAMPLES, PREFILTER_SAMPLE.dtype)
    out["direction"][:len(mu)] = np.stack([sine * np.cos(phi), sine * np.sin(phi), mu], -1)
    out["lod"][:len(mu)] = np.clip(0.5 * np.log2(share / texel) + LOD_BIAS, 0.0, source_levels - 1)
    out["weight"][:len(mu)] = weight
    return out


def rule_size(rule: tuple) -> int:
    return int(np.prod(rule[1:]))


def _params(gpu, **fields) -> dict:
    data = np.zeros((), PREFILTER_PARAMS.dtype)
    for name, value in fields.items():
        data[name] = value
    return gpu.uniform(data.tobytes(), label="prefilter params")


def _dispatch(encoder, pipeline, group, size: int, layers: int):
    cp = encoder.begin_compute_pass()
    cp.set_pipeline(pipeline)
    cp.set_bind_group(0, group)
    groups = -(-size // WORKGROUP)
    cp.dispatch_workgroups(groups, groups, layers)
    cp.end()


def _finish(gpu, encoder):
    """Submit `encoder` and wait until the GPU has run it: a 4-byte copy behind it, mapped (wgpu-py 0.32's
    on_submitted_work_done_sync fails in its own callback signature)."""
    marker = gpu.buffer(size=4, usage=BU.COPY_SRC | BU.COPY_DST, label="prefilter marker")
    staging = gpu.buffer(size=4, usage=BU.MAP_READ | BU.COPY_DST, label="prefilter done")
    encoder.copy_buffer_to_buffer(marker, 0, staging, 0, 4)
    gpu.queue.submit([encoder.finish()])
    gpu.read_mapped(staging)


def _cube(gpu, size: int, levels: int, label: str):
    return gpu.device.create_texture(label=label, size=(size, size, 6), format=FORMAT, mip_level_count=levels,
                                     usage=TU.TEXTURE_BINDING | TU.STORAGE_BINDING | TU.COPY_DST | TU.COPY_SRC)


def _layers(texture, level: int):
    return texture.create_view(dimension="2d-array", base_mip_level=level, mip_level_count=1, array_layer_count=6)


def source_cube(gpu, faces: np.ndarray, encoder):
    """The environment as a cube texture with its box-filtered mip chain (encoded into `encoder`)."""
    n = faces.shape[1]
    levels = n.bit_length()  # n, n/2, … 1 (odd sizes round down)
    texture = _cube(gpu, n, levels, "prefilter source")
    rgba = np.concatenate([np.minimum(faces, FP16_MAX), np.ones(faces.shape[:3] + (1,), np.float32)], -1)
    gpu.queue.write_texture({"texture": texture, "mip_level": 0}, rgba.astype(np.float16).tobytes(),
                            {"bytes_per_row": 8 * n, "rows_per_image": n}, (n, n, 6))
    pipeline = compute_pipeline(gpu, SHADER, "shrink", (SHRINK_LAYOUT,))
    layout = bind_group_layout(gpu, SHRINK_LAYOUT)
    for level in range(1, levels):
        m = max(1, n >> level)
        group = gpu.device.create_bind_group(layout=layout, entries=[
            {"binding": 0, "resource": _params(gpu, size=m)},
            {"binding": 1, "resource": _layers(texture, level - 1)},
            {"binding": 2, "resource": _layers(texture, level)}])
        _dispatch(encoder, pipeline, group, m, 6)
    return texture, levels


class PrefilteredCube:
    """One Environment's prefiltered cube on one device: `view` (a cube view of every level) for the
    environment slot, `levels()` as numpy arrays, `seconds` the GPU prefilter's wall time."""

    def __init__(self, gpu, env, size: int, progress: bool | None = None):
        from tqdm import tqdm

        self.gpu, self.size, self.exponents = gpu, size, GLOSSY_EXPONENTS
        t0 = time.perf_counter()
        encoder = gpu.device.create_command_encoder(label="prefilter")
        source, source_levels = source_cube(gpu, env.faces, encoder)
        self.texture = _cube(gpu, size, len(GLOSSY_EXPONENTS), f"prefiltered {env.name}")
        self.view = self.texture.create_view(dimension="cube")
        pipeline = compute_pipeline(gpu, SHADER, "prefilter", (PREFILTER_LAYOUT,))
        layout = bind_group_layout(gpu, PREFILTER_LAYOUT)
        source_view = source.create_view(dimension="cube")
        trilinear = sampler(gpu, mag_filter="linear", min_filter="linear", mipmap_filter="linear")
        # One submission per face step only when a bar is shown (so it advances); else one submission in all.
        show = progress if progress is not None else work(size) > LONG_WORK
        bar = tqdm(total=work(size), unit="sample", unit_scale=True, desc=f"prefiltering {env.name} ({size}²)",
                   disable=(None if show else True) if progress is None else not progress)
        try:
            for level, (n, rule) in enumerate(zip(GLOSSY_EXPONENTS, QUADRATURE)):
                m, count = size >> level, rule_size(rule)
                target = _layers(self.texture, level)
                directions = gpu.buffer(quadrature(n, rule, env.size, source_levels), BU.UNIFORM, label="prefilter rule")
                for face in range(6):
                    group = gpu.device.create_bind_group(layout=layout, entries=[
                        {"binding": 0, "resource": _params(gpu, size=m, face=face, count=count)},
                        {"binding": 3, "resource": source_view}, {"binding": 4, "resource": trilinear},
                        {"binding": 5, "resource": target},
                        {"binding": 6, "resource": {"buffer": directions, "offset": 0, "size": directions.size}}])
                    _dispatch(encoder, pipeline, group, m, 1)
                    if show:
                        _finish(gpu, encoder)
                        encoder = gpu.device.create_command_encoder(label="prefilter")
                        bar.update(m * m * count)
            _finish(gpu, encoder)
        finally:
            bar.close()
        source.destroy()
        self.seconds = time.perf_counter() - t0

    def levels(self) -> list:
        """Level k as a 6×m×m×3 float32 array (m = size >> k; faces +X −X +Y −Y +Z −Z, row 0 = t = −1)."""
        from ...gpu.readback import Readback

        readback = Readback(self.gpu)
        return [np.stack([readback.texture(self.texture, layer=f, mip_level=k)[..., :3] for f in range(6)]).astype(np.float32)
                for k in range(len(self.exponents))]


def prefiltered_cube(gpu, env, size: int | None = None, progress: bool | None = None) -> PrefilteredCube:
    """The cached PrefilteredCube of `env` on `gpu` at `size` (default env.prefilter_size); built on first use."""
    size = env.prefilter_size if size is None else check_size(size)
    cache = env._derived.setdefault("prefiltered", weakref.WeakKeyDictionary()).setdefault(gpu, {})
    cube = cache.get(size)
    if cube is None:
        cube = cache[size] = PrefilteredCube(gpu, env, size, progress)
    return cube


def bench_prefilter(size: int = DEFAULT_SIZE, repeats: int = 3) -> dict:
    """A bench figure: the GPU prefilter of a `size`² × 6 procedural sky for all six exponents (upload, mip
    chain, every level; pipelines compiled beforehand, the cache bypassed), median wall and process CPU time."""
    import statistics

    from ...gpu.device import get_gpu
    from .cubemap import Environment
    from .scenes import sky

    gpu = get_gpu()
    env = Environment.from_function(sky, size, name="bench sky", prefilter_size=size)
    PrefilteredCube(gpu, Environment.constant((1.0, 1.0, 1.0), 4), SIZES[0], progress=False)  # compile the pipelines
    wall, cpu = [], []
    for _ in range(repeats):
        c0, t0 = time.process_time(), time.perf_counter()
        PrefilteredCube(gpu, env, size, progress=False)
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    w, c = statistics.median(wall), statistics.median(cpu)
    return {"name": f"environment prefilter on the GPU ({size}²×6 sky, n = 256 … 0 into 6 mip levels, "
                    f"{work(size) / 1e6:.1f} M lookups; wall {w:.2f} s, process CPU {c:.2f} s, median of {repeats})",
            "value": w, "unit": "s"}


BENCH_FIGURES = (bench_prefilter,)
