"""The uniform layouts shared by every pass (Light, FrameUniforms, ObjectData), declared once.

Each struct is one field list; its numpy dtype and its WGSL text (the generated include
render/shaders/uniforms.wgsl, pulled in by common.wgsl) both come from it (gpu/layout.py).
"""

from __future__ import annotations

import numpy as np

from .. import math3d
from ..gpu.layout import Array, Struct, generated_include
from ..scene.lights import LIGHT_KIND, MAX_LIGHTS, DirectionalLight, SpotLight

LIGHT = Struct("Light", (
    ("position", "vec4<f32>", "xyz; w = kind: 0 directional, 1 point, 2 spot"),
    ("direction", "vec4<f32>", "xyz = direction the light travels; w = cos(outer cone angle)"),
    ("radiance", "vec4<f32>", "rgb = color × intensity; w = cos(inner cone angle)"),
    ("attenuation", "vec4<f32>", "constant, linear, quadratic, unused"),
))
FRAME = Struct("FrameUniforms", (
    ("view_proj", "mat4x4<f32>"),
    ("view", "mat4x4<f32>"),
    ("eye", "vec4<f32>", "w = 1: the viewer's position xyz; w = 0: xyz the direction towards a viewer at infinity"),
    ("ambient", "vec4<f32>"),
    ("counts", "vec4<u32>", "x = number of lights, y = width, z = height"),
    ("lights", Array(LIGHT, MAX_LIGHTS)),
))
OBJECT = Struct("ObjectData", (
    ("model", "mat4x4<f32>"),
    ("normal_matrix", "mat4x4<f32>", "inverse-transpose of the model's 3×3 part (in the upper 3×3)"),
    ("ambient", "vec4<f32>"),
    ("diffuse", "vec4<f32>", "rgb; w = 1 when the diffuse texture is used"),
    ("specular", "vec4<f32>", "rgb; w = shininess"),
    ("emissive", "vec4<f32>", "rgb; w = 0, a CSG primitive's depth tie-break (techniques/csg/csg_clip.wgsl)"),
    ("ids", "vec4<u32>", "x = object id (Frame.aov(\"object_id\"); a CSG primitive's: its CSG object's); y = the row of\n"
                         "the slots' per-object tables (render/shading.shaded_parts: the object's index, or a CSG\n"
                         "primitive's row after them)"),
))
generated_include("render/shaders/uniforms.wgsl", (LIGHT, FRAME, OBJECT), __name__)

LIGHT_DTYPE, FRAME_DTYPE, OBJECT_DTYPE = LIGHT.dtype, FRAME.dtype, OBJECT.dtype


def column_major(m: np.ndarray) -> np.ndarray:
    """WGSL matrices are column-major: store the transpose of our row-major numpy matrix."""
    return np.asarray(m, np.float32).T


def pack_lights(lights, out: np.ndarray):
    out[:] = 0
    for i, light in enumerate(lights[:MAX_LIGHTS]):
        kind = LIGHT_KIND[type(light)]
        rec = out[i]
        if isinstance(light, DirectionalLight):
            rec["position"] = (0, 0, 0, kind)
            rec["direction"] = (*light.direction, -1.0)
            rec["attenuation"] = (1, 0, 0, 0)
        else:
            rec["position"] = (*light.position, kind)
            rec["attenuation"] = (*light.attenuation, 0)
            if isinstance(light, SpotLight):
                rec["direction"] = (*light.direction, np.cos(np.radians(light.outer_angle)))
            else:
                rec["direction"] = (0, -1, 0, -1.0)
        cos_inner = np.cos(np.radians(light.inner_angle)) if isinstance(light, SpotLight) else 1.0
        rec["radiance"] = (*light.radiance, cos_inner)


def pack_views(u, views, projections, orthographic: bool):
    """The camera fields of FrameUniforms records `u` (one, or a batch) from their cameras' view and projection
    matrices (4×4, or batch × 4×4): pack_frame's, and the accumulation buffer's sub-frames', which share the rest."""
    views = np.asarray(views)  # a plain array: a camera's frozen view costs more in numpy's hooks than in the maths
    u["view_proj"] = np.swapaxes(np.matmul(projections, views).astype(np.float32), -1, -2)  # column-major
    u["view"] = np.swapaxes(np.asarray(views, np.float32), -1, -2)
    # homogeneous: an orthographic camera's viewer is at infinity, along the view's +z (towards the viewer)
    eye = views[..., 2, :3] if orthographic else np.linalg.inv(views)[..., :3, 3]
    u["eye"] = np.concatenate([eye, np.full(eye.shape[:-1] + (1,), 0.0 if orthographic else 1.0)], axis=-1)


def pack_frame(camera, width, height, scene) -> np.ndarray:
    u = np.zeros((), FRAME_DTYPE)
    pack_views(u, camera.view, camera.projection(width, height), camera.orthographic)
    u["ambient"] = (*scene.ambient, 0.0)
    u["counts"] = (len(scene.lights), width, height, 0)
    pack_lights(scene.lights, u["lights"])
    return u


def pack_object(rec, material, transform, object_id: int, row: int):
    """One ObjectData record: `row` is its row of the slots' per-object tables (ids.y; render/shading.shaded_parts)."""
    m = material
    rec["model"] = column_major(transform)
    nm = np.eye(4)
    nm[:3, :3] = math3d.normal_matrix(transform)
    rec["normal_matrix"] = column_major(nm)
    rec["ambient"] = (*m.ambient, 0)
    rec["diffuse"] = (*m.diffuse, 1.0 if m.texture is not None else 0.0)
    rec["specular"] = (*m.specular, m.shininess)
    rec["emissive"] = (*m.emissive, 0)
    rec["ids"] = (object_id, row, 0, 0)


def pack_objects(objects) -> np.ndarray:
    arr = np.zeros(max(1, len(objects)), OBJECT_DTYPE)
    for i, o in enumerate(objects):
        pack_object(arr[i], o.material, o.transform, o.object_id, i)
    return arr
