"""Peer runner: pyrender (OpenGL 3.3 core through PyOpenGL), headless via EGL.

Rendering: one ``pyrender.Mesh`` (single primitive: positions, the peer
scene's normals, indices) per object with a ``MetallicRoughnessMaterial``
(metallic 0; pyrender has no Phong shader -- its only lit shader is a
glTF-style metallic/roughness BRDF), one ``DirectionalLight`` posed at
(5, 10, 5) looking at the origin, scene ambient light; no shadows
(``SHADOWS_*`` flags not set).

``--shadows``: the flags get ``RenderFlags.SHADOWS_DIRECTIONAL``. pyrender
then renders, every frame, a 2048 x 2048 depth map (``SHADOW_TEX_SZ`` in
``pyrender.constants``; float depth texture) with an orthographic camera of
half-size ``scene.scale`` (the scene's bounding-box diagonal, 14.28 here, so
the map spans ~28.6 units) placed at ``centroid - direction * scale``, and the
forward shader takes a 3 x 3 PCF of 2 x 2 bilinear compares (36 depth
fetches) with a normal-dependent bias. The shadow pass is not multisampled,
so the MSAA patch does not touch it.

Compatibility patches applied here (pyrender 0.1.45 is unmaintained):

* ``np.infty`` was removed in numpy 2 -> ``np.infty = np.inf``.
* MSAA OFF: pyrender always renders into a 4x multisample FBO and blits it;
  ``glRenderbufferStorageMultisample`` is wrapped in pyrender's namespace to
  request 0 samples (a plain single-sample renderbuffer; the blit becomes a
  1:1 copy).
* Readback: ``OffscreenRenderer.render`` always reads back *and linearises*
  the depth buffer as well (no flag skips it). The timed number ("median")
  uses a patched ``_read_main_framebuffer`` that reads only RGBA colour, so
  every peer pays for the same colour readback; the stock colour+depth path
  is timed too and reported as ``stock_with_depth_median_ms``.

``PYOPENGL_PLATFORM=egl`` must be set before PyOpenGL is imported (done below);
``EGL_PLATFORM=surfaceless`` is set too (harmless for pyrender's device
display, needed by Mesa when no X display exists).
"""

from __future__ import annotations

import math
import os
import sys

os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
os.environ.setdefault("EGL_PLATFORM", "surfaceless")

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from _common import parse_args, run_peer, time_frames  # noqa: E402
from glmath import camera_pose  # noqa: E402


def _patch_numpy():
    import numpy as np

    # numpy 2 removed these aliases; pyrender 0.1.45 uses np.infty in Mesh.bounds
    for name in ("infty", "Inf"):
        if not hasattr(np, name):
            setattr(np, name, np.inf)


def _patch_pyrender_no_msaa(pyrender_renderer_module):
    orig = pyrender_renderer_module.glRenderbufferStorageMultisample

    def single_sample(target, samples, internalformat, width, height):
        return orig(target, 0, internalformat, width, height)

    pyrender_renderer_module.glRenderbufferStorageMultisample = single_sample


def _color_only_reader(R):
    """Replacement for Renderer._read_main_framebuffer: blit + RGBA readback only."""
    import numpy as np

    def _read_main_framebuffer(self, scene, flags):
        width, height = self._main_fb_dims[0], self._main_fb_dims[1]
        R.glBindFramebuffer(R.GL_READ_FRAMEBUFFER, self._main_fb_ms)
        R.glBindFramebuffer(R.GL_DRAW_FRAMEBUFFER, self._main_fb)
        R.glBlitFramebuffer(0, 0, width, height, 0, 0, width, height,
                            R.GL_COLOR_BUFFER_BIT, R.GL_NEAREST)
        R.glBindFramebuffer(R.GL_READ_FRAMEBUFFER, self._main_fb)
        buf = R.glReadPixels(0, 0, width, height, R.GL_RGBA, R.GL_UNSIGNED_BYTE)
        color = np.frombuffer(buf, dtype=np.uint8).reshape((height, width, 4))
        return np.flip(color, axis=0), None

    return _read_main_framebuffer


def setup(scene_desc, args):
    _patch_numpy()
    import numpy as np
    import pyrender
    import pyrender.renderer as R

    _patch_pyrender_no_msaa(R)

    w, h = scene_desc["width"], scene_desc["height"]
    bg = tuple(scene_desc["background"]) + (1.0,)
    scene = pyrender.Scene(bg_color=bg, ambient_light=tuple(scene_desc["ambient"]))
    for obj in scene_desc["objects"]:
        mat = pyrender.MetallicRoughnessMaterial(
            # pyrender treats baseColorFactor as linear and writes sRGB; convert
            # so the picture matches the other peers (cosmetic only)
            baseColorFactor=tuple(float(c) ** 2.2 for c in obj["color"]) + (1.0,),
            metallicFactor=0.0,
            roughnessFactor=float(np.clip(1.0 - obj["shininess"] / 128.0, 0.2, 0.9)),
        )
        prim = pyrender.Primitive(
            positions=obj["vertices"].astype(np.float32),
            normals=obj["normals"].astype(np.float32),
            indices=obj["faces"].astype(np.uint32),
            material=mat,
        )
        scene.add(pyrender.Mesh(primitives=[prim], is_visible=True), name=obj["name"])

    light = scene_desc["light"]
    dl = pyrender.DirectionalLight(color=np.asarray(light["color"]), intensity=3.0 * light["intensity"])
    scene.add(dl, pose=camera_pose(light["position"], light["target"], (0.0, 1.0, 0.0)))

    cam = scene_desc["camera"]
    camera = pyrender.PerspectiveCamera(yfov=math.radians(cam["fov_y"]), aspectRatio=w / h,
                                        znear=cam["near"], zfar=cam["far"])
    scene.add(camera, pose=camera_pose(cam["eye"], cam["target"], cam["up"]))

    r = pyrender.OffscreenRenderer(viewport_width=w, viewport_height=h)
    flags = pyrender.RenderFlags.RGBA  # no SHADOWS_*, no MSAA (patched), RGBA colour
    shadow_info = {}
    if args.shadows:
        from pyrender.constants import SHADOW_TEX_SZ

        flags |= pyrender.RenderFlags.SHADOWS_DIRECTIONAL
        shadow_info = {"shadow_settings": (f"RenderFlags.SHADOWS_DIRECTIONAL: {SHADOW_TEX_SZ}x{SHADOW_TEX_SZ} "
                                           f"depth map, ortho half-size scene.scale={scene.scale:.2f}, "
                                           f"3x3 PCF of bilinear compares")}

    Renderer = R.Renderer
    stock_reader = Renderer._read_main_framebuffer
    color_reader = _color_only_reader(R)

    # Time the stock path (colour + depth readback and linearisation) first.
    Renderer._read_main_framebuffer = stock_reader
    stock_times, _, _ = time_frames(lambda: r.render(scene, flags=flags)[0], args.frames, args.warmup)
    Renderer._read_main_framebuffer = color_reader

    def render_and_read():
        color, _ = r.render(scene, flags=flags)
        return color  # (H, W, 4) uint8

    gl_info = {}
    try:
        from OpenGL import GL

        gl_info = {"gl_renderer": GL.glGetString(GL.GL_RENDERER).decode(),
                   "gl_version": GL.glGetString(GL.GL_VERSION).decode()}
    except Exception as exc:  # pragma: no cover
        gl_info = {"gl_renderer": f"? ({exc})"}
    import OpenGL

    return render_and_read, {
        "version": pyrender.__version__,
        "pyopengl_version": OpenGL.__version__,
        "shading": "metallic-roughness BRDF (pyrender has no Phong), metallic=0",
        "aa": "none (MSAA FBO patched to 0 samples)",
        "readback": "patched: RGBA colour only (stock render() also reads + linearises depth)",
        "stock_with_depth_median_ms": float(np.median(stock_times)),
        **gl_info,
        **shadow_info,
    }


if __name__ == "__main__":
    run_peer("pyrender", setup, parse_args())
