"""Environment mapping on WebGPU (TECHNIQUES.md §0.4; the lecture's environment-map chapter).

A scene with ``scene.environment = cs.Environment(...)`` gets two more things in its frame:
  * stage "environment" (order VISIBILITY + 5) fills the environment slot of the forward fragment
    (render/shading.py) with environment.wgsl for every object whose material uses the environment: mirror
    reflection env(reflect(I, N)), single-interface refraction env(refract(I, N, η)) with per-channel iors for
    dispersion, optionally Fresnel-weighted, and environment lighting: the BRDF slot's brdf_environment
    reads the cos^n-prefiltered cube (prefilter.py; n = 1 the irradiance / π, along the ambient slot's bent
    normal, × its accessibility); every other slot (BRDF, ambient, shadows) composes with it;
  * pass "skybox" (OVERLAY − 5): the environment behind everything, where the depth is still 1.

Cube textures (the environment; the prefiltered cube, Environment.prefilter_size with 6 mips, built on the
GPU) are made once per Environment and device and cached on it (its identity); the per-object table (reflectivity, transmission, …) once per scene version.
Lookups use textureSampleLevel(…, 0): no mip filtering of the environment itself (it aliases when minified).
"""

from __future__ import annotations

import weakref

import numpy as np

from ...errors import InputError
from ...gpu.flags import BU, SS, TU
from ...gpu.layout import Struct, generated_include
from ...gpu.pipelines import bind_group_layout, render_pipeline, sampler
from ...gpu.state import Cull, Depth, PassState
from ...render.context import OVERLAY, VISIBILITY, Stage
from ...render.display import display_constants
from ...render.shading import Slot, SlotFill, shaded_parts
from .cubemap import Environment
from .dynamic import DynamicCube, dynamic_object
from .prefilter import prefiltered_cube

SHADER = "techniques/environment/environment.wgsl"
SKY_SHADER = "techniques/environment/skybox.wgsl"

#: Pass "skybox": every pixel once, kept only where nothing was drawn (depth still the cleared far plane's), no
#: depth write.
SKYBOX_STATE = PassState(depth=Depth("nearer-or-equal", write=False), cull=Cull.NONE)

#: environment.wgsl's per-object record (the generated include env_object.wgsl) and its numpy layout.
ENV_OBJECT = Struct("EnvObject", (
    ("mix", "vec4<f32>", "x = reflectivity, y = transmission, z = environment lighting, w unused"),
    ("ior", "vec4<f32>", "rgb = index of refraction per channel; w = 1 when they differ (dispersion)"),
    ("flags", "vec4<f32>", "x = 1: mirror/refraction lookups in the dynamic cube map (dynamic.py); "
                           "y: Fresnel (FRESNEL_FLAGS: 0 none, 1 Schlick, 2 exact dielectric)"),
))
generated_include("techniques/environment/env_object.wgsl", (ENV_OBJECT,), __name__)
ENV_OBJECT_DTYPE = ENV_OBJECT.dtype

#: EnvObject.flags.y per Material.fresnel (environment.wgsl's fresnel() picks the formula by it).
FRESNEL_FLAGS = {False: 0.0, "schlick": 1.0, "exact": 2.0}


def _env_entry(binding, fmt: str):
    """rgba32float cube maps are not filterable without a device feature: unfilterable, nearest sampler."""
    if fmt == "rgba32float":
        return (binding, SS.FRAGMENT, "unfilterable-texture", "cube"), (binding + 1, SS.FRAGMENT, "sampler", "non-filtering")
    return (binding, SS.FRAGMENT, "cube-texture", None), (binding + 1, SS.FRAGMENT, "sampler", None)


def _env_slot(fmt: str) -> Slot:
    tex, smp = _env_entry(25, fmt)
    return Slot("environment", "environment", SHADER, layout=(
        (24, SS.FRAGMENT, "read-only-storage", False), tex, smp,
        (28, SS.FRAGMENT, "cube-texture", None),
        (29, SS.FRAGMENT, "sampler", None), (30, SS.FRAGMENT, "cube-texture", None)))


#: The environment slot per cube-map texture format (bindings 24–26, 28–30 of group 3): rgba32float maps are bound
#: unfilterable with a nearest sampler (_env_entry).
ENV_SLOTS = {fmt: _env_slot(fmt) for fmt in ("rgba16float", "rgba32float")}


def env_slot(env) -> Slot:
    """The environment slot for this environment's texture format."""
    return ENV_SLOTS[env.format]


def sky_layout(env) -> tuple:
    tex, smp = _env_entry(1, env.format)
    return ((0, SS.FRAGMENT, "uniform", False), tex, smp)


def _cube_texture(gpu, levels, fmt, label):
    """A cube texture from a list of mip levels (each 6×n×n×3 float)."""
    n = levels[0].shape[1]
    tex = gpu.device.create_texture(label=label, size=(n, n, 6), format=fmt, mip_level_count=len(levels),
                                    usage=TU.TEXTURE_BINDING | TU.COPY_DST | TU.COPY_SRC)
    dtype, bpp = (np.float16, 8) if fmt == "rgba16float" else (np.float32, 16)
    for level, faces in enumerate(levels):
        m = faces.shape[1]
        rgba = np.concatenate([faces, np.ones(faces.shape[:3] + (1,), faces.dtype)], -1).astype(dtype)
        gpu.queue.write_texture({"texture": tex, "mip_level": level}, np.ascontiguousarray(rgba).tobytes(),
                                {"bytes_per_row": bpp * m, "rows_per_image": m}, (m, m, 6))
    return tex, tex.create_view(dimension="cube")


class EnvGpu:
    """One Environment's cube textures and samplers on one device (cached on the Environment)."""

    def __init__(self, gpu, env: Environment):
        self.env = env
        self.texture, self.view = _cube_texture(gpu, [env.faces], env.format, f"environment {env.name}")
        self.prefiltered = prefiltered_cube(gpu, env)
        nearest = env.format == "rgba32float"
        self.env_sampler = sampler(gpu, mag_filter="nearest" if nearest else "linear",
                                   min_filter="nearest" if nearest else "linear")
        self.map_sampler = sampler(gpu, mag_filter="linear", min_filter="linear", mipmap_filter="linear")
        self.sky_buffer = gpu.device.create_buffer(size=80, usage=BU.UNIFORM | BU.COPY_DST)
        self.sky_group = gpu.device.create_bind_group(layout=bind_group_layout(gpu, sky_layout(env)), entries=[
            {"binding": 0, "resource": {"buffer": self.sky_buffer}},
            {"binding": 1, "resource": self.view}, {"binding": 2, "resource": self.env_sampler}])


def env_gpu(gpu, env) -> EnvGpu:
    cache = env._derived.setdefault("gpu", weakref.WeakKeyDictionary())
    g = cache.get(gpu)
    if g is None:
        g = cache[gpu] = EnvGpu(gpu, env)
    return g


def object_table(scene) -> np.ndarray:
    """The per-object EnvObject records of environment.wgsl, one per row of render/shading.shaded_parts
    (object.ids.y: the scene's objects, then the CSG primitives)."""
    parts = shaded_parts(scene)
    table = np.zeros(max(1, len(parts)), ENV_OBJECT_DTYPE)
    for i, o in enumerate(parts):
        m = o.material
        ior = m.ior if isinstance(m.ior, tuple) else (m.ior,) * 3
        table[i]["mix"] = (m.reflectivity, m.transmission, m.environment_lighting, 0.0)
        table[i]["ior"] = (*ior, 1.0 if len(set(ior)) > 1 else 0.0)
        table[i]["flags"] = (1.0 if m.dynamic_environment else 0.0, FRESNEL_FLAGS[m.fresnel], 0.0, 0.0)
    return table


def uses_environment(material) -> bool:
    """Whether the environment slot has anything to add for this material."""
    return material.reflectivity > 0 or material.transmission > 0 or material.environment_lighting > 0


class SceneEnv:
    """The per-object table and the environment slot's fills of one scene under one environment."""

    def __init__(self, gpu, scene, g: EnvGpu, dynamic_index):
        self.env_gpu, self.count, self.version = g, max(1, len(shaded_parts(scene))), None
        self.dynamic = DynamicCube(gpu, g, dynamic_index)
        self.buffer = gpu.device.create_buffer(size=self.count * ENV_OBJECT_DTYPE.itemsize, usage=BU.STORAGE | BU.COPY_DST)
        self.slot = env_slot(g.env)
        shared = ((24, {"buffer": self.buffer, "offset": 0, "size": self.buffer.size}), (25, g.view), (26, g.env_sampler),
                  (28, g.prefiltered.view), (29, g.map_sampler))
        self.fill = SlotFill(self.slot, (), shared + ((30, self.dynamic.view),), key=(self.buffer, self.dynamic.view))
        # The dynamic cube's own passes shade the other objects with this slot too, against a stand-in for
        # binding 30 (a pass cannot sample the cube it renders; only the excluded object looks it up).
        self.cube_fill = self.fill
        if self.dynamic.index is not None:
            stand_in = DynamicCube(gpu, g, None).view
            self.cube_fill = SlotFill(self.slot, (), shared + ((30, stand_in),), key=(self.buffer, stand_in))

    def sync(self, gpu, scene):
        if self.version != scene.version:
            gpu.queue.write_buffer(self.buffer, 0, object_table(scene).tobytes())
            self.version = scene.version

    def provider(self, fill):
        """The environment slot's provider: `fill` for the objects whose material uses the environment."""
        return lambda index, obj: fill if uses_environment(obj.material) else None


#: SceneGpu -> {(environment id, object count): SceneEnv}, gone with the SceneGpu.
_SCENE_ENVS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def scene_env(ctx) -> SceneEnv:
    env = ctx.scene.environment
    g = env_gpu(ctx.gpu, env)
    cache = _SCENE_ENVS.setdefault(ctx.scene_gpu, {})
    key = (id(env), max(1, len(shaded_parts(ctx.scene))), dynamic_object(ctx.scene))
    se = cache.get(key)
    if se is None or se.env_gpu is not g:
        cache.clear()
        se = cache[key] = SceneEnv(ctx.gpu, ctx.scene, g, key[2])
    se.sync(ctx.gpu, ctx.scene)
    return se


def encode_environment(ctx):
    """Stage "environment": the dynamic cube's passes, then every object's environment slot (no pass)."""
    se = scene_env(ctx)
    se.dynamic.encode(ctx, se)
    ctx.note_inline_step("environment lookups")
    ctx.fill_slot("environment", se.provider(se.fill), "environment mapping")


def encode_skybox(ctx):
    """Pass "skybox": the environment where nothing was drawn (SKYBOX_STATE)."""
    env = ctx.scene.environment
    g = env_gpu(ctx.gpu, env)
    inv = np.linalg.inv(ctx.camera.view_projection(ctx.width, ctx.height))
    data = np.zeros(20, np.float32)
    data[:16] = inv.T.reshape(-1)  # column-major
    data[16:18] = (ctx.width, ctx.height)
    ctx.gpu.queue.write_buffer(g.sky_buffer, 0, data.tobytes())
    pipeline = render_pipeline(ctx.gpu, SKY_SHADER, SKYBOX_STATE, (ctx.targets.color_format,), ctx.gpu.depth_stencil_format,
                               (sky_layout(env),), vertex_layouts=(), vertex_entry="vs_sky", fragment_entry="fs_sky",
                               constants=display_constants(ctx.recipe, ctx.targets.color_format))
    rp = ctx.begin_render_pass("skybox")
    rp.set_pipeline(pipeline)
    rp.set_bind_group(0, g.sky_group)
    rp.draw(3)
    rp.end()


def environment_stages(recipe, scene) -> list:
    env = getattr(scene, "environment", None)
    if env is None and dynamic_object(scene) is not None:
        raise InputError("a material with dynamic_environment=True needs scene.environment (the sky its cube map sees beyond the scene)")
    if env is None or not recipe.environment:
        return []
    if not isinstance(env, Environment):
        raise InputError(f"scene.environment must be a chiaroscuro Environment or None, got {type(env).__name__}")
    stages = [Stage("skybox", OVERLAY - 5, encode_skybox, direct=True)]
    if recipe.shading != "unlit":
        stages.append(Stage("environment", VISIBILITY + 5, encode_environment, direct=True))
    return stages


#: This module's CLI names in the environment record (techniques/environment/__init__.py).
CLI_NAMES = {
    "environment": ("environment map (scene.environment): cube-map skybox, mirror reflection, refraction "
                    "with dispersion, diffuse + glossy light from a GPU cos^n-prefiltered cube", {"environment": True}),
    "no-environment": ("ignore scene.environment: flat background, Blinn-Phong only", {"environment": False}),
}
