"""The GPU side of meshes and scenes: vertex/index buffers, the object table,
material bind groups and the recorded draw bundles.

Static draw sequences are recorded once into render bundles and replayed
every frame; they are re-recorded only when the scene's structure changes.
Per-object data (transforms, materials) is re-uploaded only when the scene's
version changes.
"""

from __future__ import annotations

import numpy as np

from ..gpu.flags import BU, SS, TU
from ..gpu.pipelines import MESH_VERTEX, bind_group_layout, render_pipeline, sampler
from ..scene.scene import WeakScene
from . import uniforms


FRAME_LAYOUT = ((0, SS.VERTEX | SS.FRAGMENT, "uniform", False),)
#: Per object: its ObjectData record (dynamic offset into the object table), diffuse texture, sampler,
#: its mesh's vertex colours (read only by pipelines with HAS_VERTEX_COLORS, see forward_shading.wgsl),
#: the specular, shininess and emissive textures (read only where TEXTURES has their bit).
OBJECT_LAYOUT = (
    (0, SS.VERTEX | SS.FRAGMENT, "uniform", True),
    (1, SS.FRAGMENT, "texture", "float"),
    (2, SS.FRAGMENT, "sampler", "filtering"),
    (3, SS.VERTEX, "read-only-storage", False),
    (4, SS.FRAGMENT, "texture", "float"),
    (5, SS.FRAGMENT, "texture", "float"),
    (6, SS.FRAGMENT, "texture", "float"),
)
#: The material's per-term textures: (Material field, bit of forward_shading.wgsl's TEXTURES, binding,
#: texel format: colours are sRGB-encoded images, the shininess scale a linear fraction).
TEXTURE_TERMS = (
    ("texture", 1, 1, "rgba8unorm-srgb"),
    ("specular_texture", 2, 4, "rgba8unorm-srgb"),
    ("shininess_texture", 4, 5, "rgba8unorm"),
    ("emissive_texture", 8, 6, "rgba8unorm-srgb"),
)


def texture_terms(material) -> int:
    """forward_shading.wgsl's TEXTURES bits of the terms this material has a texture for."""
    return sum(bit for name, bit, _, _ in TEXTURE_TERMS if getattr(material, name, None) is not None)
#: Records sit at multiples of the minimum uniform-buffer offset alignment.
OBJECT_STRIDE = 256


class GpuMesh:
    """Interleaved vertex buffer (position, normal, uv, tangent) and index buffer of one Mesh, and its
    vertex colours (vec4 per render vertex) in a storage buffer when it has them (else None)."""

    def __init__(self, gpu, mesh):
        r = mesh.render
        n = len(r.positions)
        vertices = np.zeros((n, 12), np.float32)
        vertices[:, 0:3] = r.positions
        vertices[:, 3:6] = r.normals
        vertices[:, 6:8] = r.uvs
        vertices[:, 8:12] = r.tangents
        self.vertex_buffer = gpu.device.create_buffer_with_data(data=vertices.tobytes(), usage=BU.VERTEX | BU.STORAGE)
        indices = np.ascontiguousarray(r.indices, dtype=np.uint32).reshape(-1)
        self.index_buffer = gpu.device.create_buffer_with_data(data=indices.tobytes(), usage=BU.INDEX | BU.STORAGE)
        self.index_count = int(indices.size)
        self.color_buffer = None
        if r.colors is not None:
            self.color_buffer = gpu.device.create_buffer_with_data(data=np.ascontiguousarray(r.colors, np.float32).tobytes(),
                                                                   usage=BU.STORAGE)


def gpu_mesh(gpu, mesh) -> GpuMesh:
    """The GpuMesh of a Mesh, created once per device and kept on the mesh object."""
    store = mesh.__dict__.setdefault("_gpu_meshes", {})
    g = store.get(id(gpu))
    if g is None:
        g = store[id(gpu)] = GpuMesh(gpu, mesh)
    return g


def caster_mesh(obj):
    """The Mesh `obj` casts shadows with, in its model space: its own mesh, or for a CSG object
    (obj.csg set, obj.mesh a stand-in box) the exact Boolean solid of its tree — computed with
    manifold3d the first time a shadow technique, the interval bake or the contours ask, once per edit of the tree
    (kept on the immutable tree node, and the object's transform applies at draw time, so nothing goes
    stale); the camera's image never needs it (image-space CSG); only its contours do.  None when the solid is empty."""
    node = getattr(obj, "csg", None)
    return obj.mesh if node is None else node.exact_mesh()


def _texture_view(gpu, texels: np.ndarray, fmt: str = "rgba8unorm-srgb"):
    h, w = texels.shape[:2]
    tex = gpu.device.create_texture(
        size=(w, h, 1), format=fmt,
        usage=TU.TEXTURE_BINDING | TU.COPY_DST,
    )
    gpu.queue.write_texture({"texture": tex}, np.ascontiguousarray(texels).tobytes(), {"bytes_per_row": 4 * w, "rows_per_image": h}, (w, h, 1))
    return tex.create_view()


class SceneGpu:
    """Everything one scene needs on the GPU for one renderer (Renderer._scenes maps the scene to it weakly)."""

    scene = WeakScene()  # a strong reference here would keep the key of Renderer._scenes alive forever

    def __init__(self, gpu, scene):
        self.gpu = gpu
        self.scene = scene
        self.frame_buffer = gpu.device.create_buffer(size=uniforms.FRAME_DTYPE.itemsize, usage=BU.UNIFORM | BU.COPY_DST)
        self.object_buffer = None
        self.object_records = None  # the object table's records (uniforms.OBJECT_DTYPE) as last uploaded
        self.frame_written = None  # (camera, width, height, FrameUniforms record) last written
        #: (camera, width, height, scene version, lights) whose record the frame buffer holds now, or None once anything
        #: else was copied into it (select_sub_frame): write_frame skips packing and uploading the same record.
        self._frame_holds = None
        #: write_sub_frames' sources: every sub-frame's FrameUniforms record, and object table, in one buffer.
        self._sub_frames = self._sub_tables = None
        self.structure_version = -1
        self.version = -1
        self.bundles: dict = {}
        #: Shader, constants and group-3 bind group per combination of slot fills (render/shading.slot_spec).
        self.slot_specs: dict = {}
        self._white = None
        self._no_colors = None
        self._texture_views: dict = {}

    # -- uploads --------------------------------------------------------------
    def sync(self):
        """Bring buffers up to date with the scene; returns True when the structure changed."""
        scene = self.scene
        changed = scene.structure_version != self.structure_version
        if changed:
            self.meshes = [gpu_mesh(self.gpu, o.mesh) for o in scene.objects]
            self.stride = max(OBJECT_STRIDE, int(self.gpu.limits["min-uniform-buffer-offset-alignment"]))
            size = max(1, len(scene.objects)) * self.stride
            if self.object_buffer is None or self.object_buffer.size < size:
                self.object_buffer = self.gpu.device.create_buffer(size=size, usage=BU.UNIFORM | BU.STORAGE | BU.COPY_DST)
            self.frame_group = self.gpu.device.create_bind_group(
                layout=bind_group_layout(self.gpu, FRAME_LAYOUT),
                entries=[{"binding": 0, "resource": {"buffer": self.frame_buffer, "offset": 0, "size": self.frame_buffer.size}}],
            )
            self.object_groups = [self.object_group(o.material, m) for o, m in zip(scene.objects, self.meshes)]
            self.bundles.clear()
            self.slot_specs.clear()
            self.structure_version = scene.structure_version
        if scene.version != self.version or changed:
            records = self.object_records = uniforms.pack_objects(scene.objects)  # kept: sub-frames move copies
            table = np.zeros((len(records), self.stride), np.uint8)
            table[:, : records.dtype.itemsize] = records.view(np.uint8).reshape(len(records), -1)
            self.gpu.queue.write_buffer(self.object_buffer, 0, table.tobytes())
            self.version = scene.version
        return changed

    def write_frame(self, camera, width, height):
        """The frame uniforms of `camera` at this size, unless the buffer holds them already: the same camera
        (cameras are immutable), size, scene version (the ambient term moves it) and lights (frozen; compared
        themselves, since `scene.lights` is a plain list a user may edit in place without moving the version).
        A still view's frame skips the packing (0.3 ms a frame here)."""
        holds = (camera, width, height, self.scene.version, tuple(self.scene.lights))
        last = self._frame_holds
        if last is not None and last[0] is camera and last[1:] == holds[1:]:
            return
        record = uniforms.pack_frame(camera, width, height, self.scene)
        self.gpu.queue.write_buffer(self.frame_buffer, 0, record.tobytes())
        self.frame_written = (camera, width, height, record)
        self._frame_holds = holds

    def frame_record(self, camera, width, height) -> np.ndarray:
        """The FrameUniforms record of `camera` at this size: the one last written when it was this camera's."""
        last = self.frame_written
        if last is not None and last[0] is camera and last[1:3] == (width, height):
            return last[3]
        return uniforms.pack_frame(camera, width, height, self.scene)

    # -- sub-frames (a frame driver's: techniques/multipass) ------------------
    def write_sub_frames(self, frames: np.ndarray, tables: np.ndarray | None = None):
        """Upload a frame's sub-frames at once: `frames` FrameUniforms records, `tables` (or None) as many object
        tables (sub-frames × object_buffer rows, uint8), each in one buffer; select_sub_frame picks one."""
        self._sub_frames = self._sub_frame_source("_sub_frames", frames.tobytes())
        if tables is not None:
            self._sub_tables = self._sub_frame_source("_sub_tables", tables.tobytes())

    def _sub_frame_source(self, name, data: bytes):
        buffer = getattr(self, name, None)
        if buffer is None or buffer.size < len(data):
            buffer = self.gpu.device.create_buffer(size=len(data), usage=BU.COPY_SRC | BU.COPY_DST)
        self.gpu.queue.write_buffer(buffer, 0, data)
        return buffer

    def select_sub_frame(self, encoder, k: int, tables: bool = False):
        """Copy sub-frame k's record into the frame uniforms (and its object table into the object table when
        `tables`) in `encoder`'s order: the passes after it, recorded once, draw with sub-frame k's camera."""
        size = uniforms.FRAME_DTYPE.itemsize
        encoder.copy_buffer_to_buffer(self._sub_frames, k * size, self.frame_buffer, 0, size)
        self._frame_holds = None  # another record: the next write_frame writes
        if tables:
            size = len(self.scene.objects) * self.stride
            encoder.copy_buffer_to_buffer(self._sub_tables, k * size, self.object_buffer, 0, size)

    def _term_view(self, texels, fmt):
        """The view of one per-term texture (a white texel where the material has none: never sampled)."""
        if texels is None:
            if self._white is None:
                self._white = _texture_view(self.gpu, np.full((1, 1, 4), 255, np.uint8))
            return self._white
        key = (id(texels), fmt)
        view = self._texture_views.get(key)
        if view is None:
            view = self._texture_views[key] = (_texture_view(self.gpu, texels, fmt), texels)
        return view[0]

    def object_group(self, material, mesh: GpuMesh, records=None):
        """Group 1 (OBJECT_LAYOUT) of a draw with this material and mesh; `records`: the buffer its ObjectData
        record lies in (dynamic offset), default the scene's object table (CSG binds its primitives' table)."""
        views = {binding: self._term_view(getattr(material, name, None), fmt) for name, _, binding, fmt in TEXTURE_TERMS}
        s = sampler(self.gpu, mag_filter="linear", min_filter="linear", mipmap_filter="linear", address_mode_u="repeat", address_mode_v="repeat")
        record = {"buffer": records or self.object_buffer, "offset": 0, "size": uniforms.OBJECT_DTYPE.itemsize}
        colors = mesh.color_buffer
        if colors is None:  # never read (HAS_VERTEX_COLORS = 0); the layout still needs a buffer
            if self._no_colors is None:
                self._no_colors = self.gpu.device.create_buffer(size=16, usage=BU.STORAGE)
            colors = self._no_colors
        return self.gpu.device.create_bind_group(
            layout=bind_group_layout(self.gpu, OBJECT_LAYOUT),
            entries=[{"binding": 0, "resource": record}, {"binding": 2, "resource": s},
                     {"binding": 3, "resource": {"buffer": colors, "offset": 0, "size": colors.size}}]
            + [{"binding": b, "resource": v} for b, v in views.items()],
        )

    def caster_mesh(self, i):
        """The GpuMesh object i casts shadows with: meshes[i], or a CSG object's exact solid (see the module
        function caster_mesh; None when that solid is empty).  Drawn with object_groups[i] like meshes[i]."""
        obj = self.scene.objects[i]
        mesh = caster_mesh(obj)
        if mesh is obj.mesh:
            return self.meshes[i]
        return None if mesh is None else gpu_mesh(self.gpu, mesh)

    # -- recorded draws -------------------------------------------------------
    def _draw_rank(self, i):
        """Draw order: open, flat meshes (ground planes, walls) after solid objects, so the early
        depth test rejects the receiver fragments the objects standing on it hide."""
        mesh = self.scene.objects[i].mesh
        lo, hi = mesh.bounds
        flat = float(np.min(hi - lo)) <= 1e-9 * max(float(np.max(hi - lo)), 1e-30)
        return (flat or not mesh.is_closed, i)

    def bundle(self, key, shader, states, color_formats, depth_format, fragment_entry, objects=None, constants=(),
               extra_groups=(), object_constants=None, object_shading=None, vertex_entry="vs_main", frame_group=None):
        """A render bundle drawing every object (or the given indices) with one pipeline per PassState.

        `states(obj)` returns the PassState of an object (e.g. back-face culling
        only for closed, single-sided meshes).  Recorded once per scene structure.
        """
        full_key = (key, shader, color_formats, depth_format, fragment_entry, objects, constants, vertex_entry)
        # extra_groups: ((layout entries, bind group), ...) bound at groups 2, 3, ... for every draw;
        # object_constants(obj) -> more WGSL override constants for that object's pipeline;
        # object_shading(i) -> (shader, constants, (layout entries, bind group) or None[, (vertex, fragment entry)])
        # of object i: its own assembled shader, more constants, a bind group after the extra groups and its
        # entry points (render/shading.py).
        # `key` must then tell apart every object_shading the caller may pass. frame_group: group 0 other than
        # this scene's frame uniforms (another camera's).
        b = self.bundles.get(full_key)
        if b is not None:
            return b
        enc = self.gpu.device.create_render_bundle_encoder(color_formats=list(color_formats), depth_stencil_format=depth_format)
        enc.set_bind_group(0, frame_group or self.frame_group)
        for g, (_, group) in enumerate(extra_groups, start=2):
            enc.set_bind_group(g, group)
        layouts = (FRAME_LAYOUT, OBJECT_LAYOUT) + tuple(entries for entries, _ in extra_groups)
        current = None
        indices = range(len(self.scene.objects)) if objects is None else objects
        bound = None  # the object-shading group bound after the extra groups
        for i in sorted(indices, key=self._draw_rank):
            obj = self.scene.objects[i]
            own_shader, own_constants, own_layouts, entries = shader, (), layouts, (vertex_entry, fragment_entry)
            if object_shading is not None:
                own_shader, own_constants, own_group, *own_entries = object_shading(i)
                entries = own_entries[0] if own_entries else entries
                if own_group is not None:
                    own_layouts = layouts + (own_group[0],)
                    if own_group[1] is not bound:
                        enc.set_bind_group(len(layouts), own_group[1])
                        bound = own_group[1]
            pipeline = render_pipeline(
                self.gpu, own_shader, states(obj), tuple(color_formats), depth_format,
                own_layouts, vertex_entry=entries[0], fragment_entry=entries[1],
                constants=constants + own_constants + (object_constants(obj) if object_constants else ()),
            )
            if pipeline is not current:
                enc.set_pipeline(pipeline)
                current = pipeline
            mesh = self.meshes[i]
            enc.set_bind_group(1, self.object_groups[i], [i * self.stride])
            enc.set_vertex_buffer(0, mesh.vertex_buffer)
            enc.set_index_buffer(mesh.index_buffer, "uint32")
            enc.draw_indexed(mesh.index_count)
        b = enc.finish()
        self.bundles[full_key] = b
        return b
