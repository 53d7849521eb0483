"""A raw Blinn-Phong pipeline written in the bench itself: the floor a lit frame is measured against.

Positions + normals, one directional light, per-pixel Blinn-Phong straight into an rgba8unorm-srgb target,
a depth test, back faces culled, one draw per object, the colour read back into numpy through one reused
staging buffer.  It shares no code with the renderer: only the wgpu device (and wgpu's flag names) come from
chiaroscuro.gpu; its WGSL, matrices, buffers, pipeline and readback are its own.  What it reads of a Scene is
plain data: each mesh's render arrays, transforms, materials' colours, the light and the camera's view.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..gpu.flags import BU, SS, TU, MapMode

SHADER = Path(__file__).with_name("raw_blinn_phong.wgsl")
COLOR_FORMAT = "rgba8unorm-srgb"
DEPTH_FORMAT = "depth32float"
#: This pipeline's own depth convention, the textbook one (0 at the near plane, 1 at the far, test "less"), so
#: it clears to 1 — not the renderer's reversed-Z gpu.state.CLEAR_DEPTH, which it does not share on purpose.
CLEAR_DEPTH = 1.0
#: Per-object uniforms sit at multiples of this (WebGPU's minimum uniform-buffer offset alignment).
OBJECT_STRIDE = 256
#: FrameUniforms: view_proj (16 floats), eye, to_light, light, ambient (4 each).
FRAME_FLOATS = 32
#: ObjectUniforms: model, normal matrix (16 floats each), diffuse, ambient, specular + shininess (4 each).
OBJECT_FLOATS = 44


@dataclass(frozen=True)
class RawObject:
    """One draw: object-space positions and unit normals (N×3), triangles (M×3), model matrix, material."""

    positions: np.ndarray
    normals: np.ndarray
    faces: np.ndarray
    model: np.ndarray
    diffuse: tuple
    ambient: tuple
    specular: tuple
    shininess: float


@dataclass(frozen=True)
class RawView:
    """World -> view matrix (looking down −z), vertical fov in degrees, near and far (None: infinite)."""

    view: np.ndarray
    fov_y: float
    near: float
    far: float | None


def perspective(fov_y: float, aspect: float, near: float, far: float | None) -> np.ndarray:
    """WebGPU clip space (depth 0 at the near plane, 1 at the far plane or at infinity)."""
    f = 1.0 / math.tan(math.radians(fov_y) / 2.0)
    if far is None or math.isinf(far):
        a, b = -1.0, -near
    else:
        a, b = far / (near - far), near * far / (near - far)
    return np.array([[f / aspect, 0, 0, 0], [0, f, 0, 0], [0, 0, a, b], [0, 0, -1, 0]], dtype=np.float64)


def scene_objects(scene) -> tuple:
    """(objects, to_light, light colour × intensity, ambient, background) of a Scene lit by one directional
    light: the raw pipeline's inputs, read off the scene's plain data."""
    lights = list(scene.lights)
    if len(lights) != 1 or not hasattr(lights[0], "direction"):
        raise ValueError("the raw Blinn-Phong pipeline draws scenes lit by exactly one directional light")
    light = lights[0]
    objects = []
    for obj in scene.objects:
        arrays, m = obj.mesh.render, obj.material
        diffuse = tuple(m.diffuse) if m.diffuse is not None else (0.8, 0.8, 0.8)
        objects.append(RawObject(arrays.positions, arrays.normals, arrays.indices, np.asarray(obj.transform),
                                 diffuse, tuple(m.ambient) if m.ambient is not None else diffuse,
                                 tuple(m.specular), float(m.shininess)))
    to_light = -np.asarray(light.direction, dtype=np.float64)
    radiance = np.asarray(light.color, dtype=np.float64) * float(light.intensity)
    return objects, to_light / np.linalg.norm(to_light), radiance, np.asarray(scene.ambient), np.asarray(scene.background)


class RawBlinnPhong:
    """The pipeline at one size on `device`; `set_scene(...)` uploads the draws, `frame()` renders and reads
    back an H×W×4 uint8 sRGB image."""

    def __init__(self, device, width: int, height: int):
        self.device, self.width, self.height = device, int(width), int(height)
        extent = (self.width, self.height, 1)
        self.color = device.create_texture(size=extent, format=COLOR_FORMAT, usage=TU.RENDER_ATTACHMENT | TU.COPY_SRC)
        self.depth = device.create_texture(size=extent, format=DEPTH_FORMAT, usage=TU.RENDER_ATTACHMENT)
        self.color_view, self.depth_view = self.color.create_view(), self.depth.create_view()
        self.row_bytes = (self.width * 4 + 255) // 256 * 256  # copy rows are padded to 256 bytes
        self.staging = device.create_buffer(size=self.row_bytes * self.height, usage=BU.COPY_DST | BU.MAP_READ)
        uniform = {"type": "uniform"}
        self.frame_layout = device.create_bind_group_layout(entries=[
            {"binding": 0, "visibility": SS.VERTEX | SS.FRAGMENT, "buffer": uniform}])
        self.object_layout = device.create_bind_group_layout(entries=[
            {"binding": 0, "visibility": SS.VERTEX | SS.FRAGMENT, "buffer": uniform}])
        module = device.create_shader_module(code=SHADER.read_text(encoding="utf-8"))
        self.pipeline = device.create_render_pipeline(
            layout=device.create_pipeline_layout(bind_group_layouts=[self.frame_layout, self.object_layout]),
            vertex={"module": module, "entry_point": "vs_main", "buffers": [{
                "array_stride": 24, "step_mode": "vertex", "attributes": [
                    {"format": "float32x3", "offset": 0, "shader_location": 0},
                    {"format": "float32x3", "offset": 12, "shader_location": 1}]}]},
            # Opaque closed meshes and a ground seen from above: back faces culled, the nearest surface wins.
            primitive={"topology": "triangle-list", "front_face": "ccw", "cull_mode": "back"},
            depth_stencil={"format": DEPTH_FORMAT, "depth_write_enabled": True, "depth_compare": "less"},
            multisample={"count": 1},
            fragment={"module": module, "entry_point": "fs_main", "targets": [{"format": COLOR_FORMAT}]},
        )
        self.frame_uniforms = device.create_buffer(size=FRAME_FLOATS * 4, usage=BU.UNIFORM | BU.COPY_DST)
        self.frame_group = device.create_bind_group(layout=self.frame_layout, entries=[
            {"binding": 0, "resource": {"buffer": self.frame_uniforms, "offset": 0, "size": FRAME_FLOATS * 4}}])
        self.draws = []
        self.background = (0.0, 0.0, 0.0, 1.0)

    def set_scene(self, objects, view: RawView, to_light, light, ambient, background=(0.0, 0.0, 0.0)) -> None:
        """Upload the draws (`objects`: RawObject) and the frame's uniforms."""
        d = self.device
        view_proj = perspective(view.fov_y, self.width / self.height, view.near, view.far) @ np.asarray(view.view)
        eye = np.linalg.inv(np.asarray(view.view, dtype=np.float64))[:3, 3]
        frame = np.zeros(FRAME_FLOATS, np.float32)
        frame[:16] = view_proj.T.ravel()  # WGSL matrices are column-major
        frame[16:19], frame[20:23], frame[24:27], frame[28:31] = eye, to_light, light, ambient
        d.queue.write_buffer(self.frame_uniforms, 0, frame.tobytes())
        records = np.zeros((len(objects), OBJECT_STRIDE // 4), np.float32)
        for k, o in enumerate(objects):
            model = np.asarray(o.model, dtype=np.float64)
            normal_matrix = np.eye(4)
            normal_matrix[:3, :3] = np.linalg.inv(model[:3, :3]).T
            records[k, :16], records[k, 16:32] = model.T.ravel(), normal_matrix.T.ravel()
            records[k, 32:35], records[k, 36:39], records[k, 40:43] = o.diffuse, o.ambient, o.specular
            records[k, 43] = o.shininess
        self.object_uniforms = d.create_buffer_with_data(data=records.tobytes(), usage=BU.UNIFORM)
        self.draws = []
        for k, o in enumerate(objects):
            vertices = np.concatenate([np.asarray(o.positions, np.float32), np.asarray(o.normals, np.float32)], axis=1)
            group = d.create_bind_group(layout=self.object_layout, entries=[{"binding": 0, "resource": {
                "buffer": self.object_uniforms, "offset": k * OBJECT_STRIDE, "size": OBJECT_FLOATS * 4}}])
            self.draws.append((d.create_buffer_with_data(data=np.ascontiguousarray(vertices).tobytes(), usage=BU.VERTEX),
                               d.create_buffer_with_data(data=np.ascontiguousarray(o.faces, np.uint32).tobytes(), usage=BU.INDEX),
                               int(np.asarray(o.faces).size), group))
        self.background = tuple(float(c) for c in background) + (1.0,)

    def frame(self) -> np.ndarray:
        """Render the uploaded draws and read the 8-bit sRGB colour back (H×W×4 uint8)."""
        d = self.device
        encoder = d.create_command_encoder()
        rp = encoder.begin_render_pass(
            color_attachments=[{"view": self.color_view, "load_op": "clear", "store_op": "store",
                                "clear_value": self.background}],
            depth_stencil_attachment={"view": self.depth_view, "depth_load_op": "clear", "depth_store_op": "discard",
                                      "depth_clear_value": CLEAR_DEPTH})
        rp.set_pipeline(self.pipeline)
        rp.set_bind_group(0, self.frame_group)
        for vertices, indices, count, group in self.draws:
            rp.set_bind_group(1, group)
            rp.set_vertex_buffer(0, vertices)
            rp.set_index_buffer(indices, "uint32")
            rp.draw_indexed(count)
        rp.end()
        encoder.copy_texture_to_buffer(
            {"texture": self.color, "mip_level": 0, "origin": (0, 0, 0)},
            {"buffer": self.staging, "offset": 0, "bytes_per_row": self.row_bytes, "rows_per_image": self.height},
            (self.width, self.height, 1))
        d.queue.submit([encoder.finish()])
        self.staging.map_sync(MapMode.READ)
        try:
            data = np.frombuffer(self.staging.read_mapped(), np.uint8).reshape(self.height, self.row_bytes)
            return data[:, : self.width * 4].reshape(self.height, self.width, 4).copy()
        finally:
            self.staging.unmap()


def raw_renderer(device, width: int, height: int, scene, camera) -> RawBlinnPhong:
    """The raw pipeline at `width`×`height` with `scene` (one directional light) seen by `camera` uploaded."""
    objects, to_light, light, ambient, background = scene_objects(scene)
    raw = RawBlinnPhong(device, width, height)
    raw.set_scene(objects, RawView(np.asarray(camera.view), camera.fov_y, camera.near, camera.far),
                  to_light, light, ambient, background)
    return raw
