"""Dynamic cube maps: a material with ``dynamic_environment=True`` (one object per scene) reflects and refracts
the scene itself, rendered every frame into a cube target from the centre of that object's bounds — six passes
"dynamic cube +x" … "dynamic cube -z" of the renderer's own forward shading (Renderer.forward_bundle: every
slot as in the camera's pass — reflections, refraction and environment light of scene.environment — except
that direct lights are unshadowed) over every other object, then the skybox of scene.environment behind them.  The lookups stay direction-only (the cube is
treated as infinitely far: nearby objects show parallax error in proportion to the object's size).

A cube face is left-handed: face f's camera looks along its axis with screen x = +s and y = −t of
cubemap.FACE_AXES, a view matrix of determinant −1, so triangles keep their winding only with front_face cw.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ...gpu.flags import BU, TU
from ...gpu.pipelines import bind_group_layout, render_pipeline
from ...gpu.state import CLEAR_DEPTH
from ...render import uniforms
from ...render.scene_gpu import FRAME_LAYOUT
from ...render.shading import DEFAULT_FILLS
from ...scene.camera import Camera

DYNAMIC_SIZE = 128
DYNAMIC_FORMAT = "rgba16float"
NEAR = 0.05
FAR = 1000.0
#: (forward, screen right = +s, screen up = −t) per face, from cubemap.FACE_AXES.
FACE_FRAMES = (
    ((1, 0, 0), (0, 0, -1), (0, 1, 0)), ((-1, 0, 0), (0, 0, 1), (0, 1, 0)),
    ((0, 1, 0), (1, 0, 0), (0, 0, -1)), ((0, -1, 0), (1, 0, 0), (0, 0, 1)),
    ((0, 0, 1), (1, 0, 0), (0, 1, 0)), ((0, 0, -1), (-1, 0, 0), (0, 1, 0)),
)
FACE_NAMES = ("+x", "-x", "+y", "-y", "+z", "-z")


def dynamic_object(scene):
    """Index of the object whose material asks for a dynamic cube map (the first), else None."""
    for i, o in enumerate(scene.objects):
        if o.material.dynamic_environment:
            return i
    return None


def face_cameras(centre) -> list:
    """The six 90° cameras of the cube faces at `centre` (left-handed views, see the module docstring)."""
    cams = []
    for forward, right, up in FACE_FRAMES:
        view = np.eye(4)
        view[0, :3], view[1, :3], view[2, :3] = right, up, -np.asarray(forward, float)
        view[:3, 3] = -view[:3, :3] @ np.asarray(centre, float)
        cams.append(Camera(view=view, fov_y=90.0, near=NEAR, far=FAR))
    return cams


def face_state(obj):
    """The object's own PassState (culling as in the camera's pass) with the mirrored winding of a cube face."""
    from ...render.renderer import object_state

    state = object_state(obj)  # "cw" already for a mirroring transform: the cube face flips it back
    return replace(state, front_face="ccw" if state.front_face == "cw" else "cw")


class DynamicCube:
    """The cube target (colour + depth) and per-face uniforms of one scene's dynamic object (a 1×1 stand-in
    cube when the scene has none)."""

    def __init__(self, gpu, env_gpu, index):
        self.index = index
        size = DYNAMIC_SIZE if index is not None else 1
        self.texture = gpu.device.create_texture(label="dynamic cube", size=(size, size, 6), format=DYNAMIC_FORMAT,
                                                 usage=TU.RENDER_ATTACHMENT | TU.TEXTURE_BINDING | TU.COPY_SRC)
        self.view = self.texture.create_view(dimension="cube")
        if index is None:
            return
        from .stage import sky_layout

        self.face_views = [self.texture.create_view(dimension="2d", base_array_layer=k, array_layer_count=1) for k in range(6)]
        depth = gpu.device.create_texture(label="dynamic cube depth", size=(size, size, 6), format=gpu.depth_stencil_format,
                                          usage=TU.RENDER_ATTACHMENT)
        self.depth_views = [depth.create_view(dimension="2d", base_array_layer=k, array_layer_count=1) for k in range(6)]
        self.frame_buffers = [gpu.device.create_buffer(size=uniforms.FRAME_DTYPE.itemsize, usage=BU.UNIFORM | BU.COPY_DST)
                              for _ in range(6)]
        self.frame_groups = [gpu.device.create_bind_group(layout=bind_group_layout(gpu, FRAME_LAYOUT),
                                                          entries=[{"binding": 0, "resource": {"buffer": b}}])
                             for b in self.frame_buffers]
        self.sky_buffers = [gpu.device.create_buffer(size=80, usage=BU.UNIFORM | BU.COPY_DST) for _ in range(6)]
        self.sky_groups = [gpu.device.create_bind_group(layout=bind_group_layout(gpu, sky_layout(env_gpu.env)), entries=[
            {"binding": 0, "resource": {"buffer": b}}, {"binding": 1, "resource": env_gpu.view},
            {"binding": 2, "resource": env_gpu.env_sampler}]) for b in self.sky_buffers]
        self.env_gpu = env_gpu

    def centre(self, scene) -> np.ndarray:
        o = scene.objects[self.index]
        lo, hi = o.mesh.bounds
        c = (np.asarray(lo) + np.asarray(hi)) / 2
        return (o.transform @ np.append(c, 1.0))[:3]

    def encode(self, ctx, scene_env):
        """Six passes: the other objects through the renderer's forward shading (every slot as in the camera's
        pass, except the environment's dynamic map — a stand-in —, no visibility masks — the masks are the
        camera's, so direct lights are unshadowed here — and no tone), then the skybox."""
        if self.index is None:
            return
        from .stage import SKY_SHADER, SKYBOX_STATE, sky_layout

        gpu, scene = ctx.gpu, ctx.scene
        sky = render_pipeline(gpu, SKY_SHADER, SKYBOX_STATE, (DYNAMIC_FORMAT,), gpu.depth_stencil_format,
                              (sky_layout(self.env_gpu.env),), vertex_layouts=(), vertex_entry="vs_sky", fragment_entry="fs_sky")
        objects = tuple(i for i in range(len(scene.objects)) if i != self.index and i not in ctx.skip_objects)
        providers = {kind: provider for kind, (provider, _) in ctx.slot_providers.items() if kind != "visibility"}
        providers["environment"] = scene_env.provider(scene_env.cube_fill)
        # The cube sees the other objects' light, untoned (a material's own tone too): the mirror that reflects
        # them is toned itself in the camera's pass, once.
        providers["tone"] = lambda index, obj: DEFAULT_FILLS["tone"]
        bg = scene.background
        centre = tuple(self.centre(scene))
        if getattr(self, "_faces_at", None) != centre:  # the face cameras and skybox uniforms move with the centre
            self._faces_at, self._cameras = centre, face_cameras(centre)
            for k, cam in enumerate(self._cameras):
                data = np.zeros(20, np.float32)
                data[:16] = np.linalg.inv(cam.view_projection(DYNAMIC_SIZE, DYNAMIC_SIZE)).T.reshape(-1)
                data[16:18] = DYNAMIC_SIZE
                gpu.queue.write_buffer(self.sky_buffers[k], 0, data.tobytes())
        for k, cam in enumerate(self._cameras):
            gpu.queue.write_buffer(self.frame_buffers[k], 0, uniforms.pack_frame(cam, DYNAMIC_SIZE, DYNAMIC_SIZE, scene).tobytes())
            rp = ctx.begin_render_pass(
                f"dynamic cube {FACE_NAMES[k]}",
                color_attachments=[{"view": self.face_views[k], "load_op": "clear", "store_op": "store",
                                    "clear_value": (bg[0], bg[1], bg[2], 1.0)}],
                depth_stencil_attachment={"view": self.depth_views[k], "depth_load_op": "clear", "depth_store_op": "store",
                                          "depth_clear_value": CLEAR_DEPTH, "stencil_load_op": "clear", "stencil_store_op": "store",
                                          "stencil_clear_value": 0})
            if objects:
                rp.execute_bundles([ctx.forward_bundle(objects, face_state, DYNAMIC_FORMAT, frame_group=self.frame_groups[k],
                                                       slot_providers=providers, masks=False)])
            rp.set_pipeline(sky)
            rp.set_bind_group(0, self.sky_groups[k])
            rp.draw(3)
            rp.end()
