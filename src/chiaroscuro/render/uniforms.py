"""numpy twins of the WGSL structs in render/shaders/common.wgsl."""

from __future__ import annotations

import numpy as np

from .. import math3d
from ..scene.lights import LIGHT_KIND, MAX_LIGHTS, DirectionalLight, SpotLight

LIGHT_DTYPE = np.dtype([("position", "<f4", 4), ("direction", "<f4", 4), ("radiance", "<f4", 4), ("attenuation", "<f4", 4)])
FRAME_DTYPE = np.dtype([
    ("view_proj", "<f4", (4, 4)), ("view", "<f4", (4, 4)), ("eye", "<f4", 4), ("ambient", "<f4", 4),
    ("counts", "<u4", 4), ("lights", LIGHT_DTYPE, MAX_LIGHTS),
])
OBJECT_DTYPE = np.dtype([
    ("model", "<f4", (4, 4)), ("normal_matrix", "<f4", (4, 4)), ("ambient", "<f4", 4), ("diffuse", "<f4", 4),
    ("specular", "<f4", 4), ("emissive", "<f4", 4), ("ids", "<u4", 4),
])
assert FRAME_DTYPE.itemsize == 1200 and OBJECT_DTYPE.itemsize == 208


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


def pack_frame(camera, width, height, scene) -> np.ndarray:
    u = np.zeros((), FRAME_DTYPE)
    u["view_proj"] = column_major(camera.view_projection(width, height))
    u["view"] = column_major(camera.view)
    u["eye"] = (*camera.eye, 1.0)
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
