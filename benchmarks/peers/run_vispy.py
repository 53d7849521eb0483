"""Peer runner: vispy (OpenGL), headless via EGL (or OSMesa with PEERS_VISPY_APP=osmesa).

Rendering: one ``scene.visuals.Mesh`` per object with the peer scene's vertex
normals, ``shading='smooth'`` (vispy's ShadingFilter = per-fragment Phong with
ambient + diffuse + specular), one directional light given in scene
coordinates. No anti-aliasing: ``SceneCanvas.render()`` draws into a freshly
created single-sample FBO and reads it back with glReadPixels, returning an
(H, W, 4) uint8 array -- that call is the timed "render + readback".

The camera is an exact look-at/perspective camera (a tiny BaseCamera subclass)
so the view matches the other peers pixel for pixel (vispy's TurntableCamera
derives near/far from its distance and would not).
"""

from __future__ import annotations

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from _common import parse_args, run_peer  # noqa: E402
from glmath import look_at, perspective  # noqa: E402


def setup(scene_desc, args):
    # Mesa's EGL picks the X11 platform by default and fails without a display;
    # "surfaceless" gives a pure offscreen EGL context (llvmpipe on this box).
    os.environ.setdefault("EGL_PLATFORM", "surfaceless")
    import numpy as np
    import vispy

    # One backend per process: after a failed vispy.use() vispy's GL state is
    # unusable, so run.py retries the whole subprocess with
    # PEERS_VISPY_APP=osmesa when EGL fails.
    backend = (os.environ.get("PEERS_VISPY_APP") or "egl").strip()
    if backend == "osmesa" and "OSMESA_LIBRARY" not in os.environ:
        # Debian's libosmesa6 ships only libOSMesa.so.8 (the unversioned .so is
        # in libosmesa6-dev), which vispy does not find by itself.
        import glob

        libs = sorted(glob.glob("/usr/lib/*/libOSMesa.so.*")) + sorted(glob.glob("/usr/lib/libOSMesa.so.*"))
        if libs:
            os.environ["OSMESA_LIBRARY"] = libs[-1]
    vispy.use(app=backend)

    from vispy import scene
    from vispy.geometry import MeshData
    from vispy.scene.cameras import BaseCamera

    cam = scene_desc["camera"]
    w, h = scene_desc["width"], scene_desc["height"]
    V = look_at(cam["eye"], cam["target"], cam["up"])
    P = perspective(cam["fov_y"], w / h, cam["near"], cam["far"])

    class LookAtCamera(BaseCamera):
        """Fixed camera: scene -> clip = P @ V (vispy uses row vectors, hence .T)."""

        def __init__(self):
            super().__init__(interactive=False)

        def _update_transform(self, event=None):
            if self._viewbox is None:
                return
            vw, vh = self._viewbox.size
            if vw == 0 or vh == 0:
                return
            self._projection.matrix = (P @ V).T.astype(np.float64)
            self._viewbox_tr.set_mapping([[-1, 1], [1, -1]], [[0, 0], self._viewbox.size])
            full_tr = self._transform_cache.get([self._viewbox_tr, self._projection])
            self._transform_cache.roll()
            self._set_scene_transform(full_tr)

    bg = scene_desc["background"]
    canvas = scene.SceneCanvas(size=(w, h), show=False, bgcolor=bg, keys=None)
    view = canvas.central_widget.add_view(border_width=0, margin=0, padding=0)
    view.camera = LookAtCamera()

    light = scene_desc["light"]
    amb = scene_desc["ambient"]
    cull = os.environ.get("PEERS_NO_CULL", "") not in ("1", "true", "yes")
    for obj in scene_desc["objects"]:
        md = MeshData(vertices=obj["vertices"], faces=obj["faces"])
        md._vertex_normals = obj["normals"].astype(np.float32)  # use our normals, not recomputed ones
        mesh = scene.visuals.Mesh(meshdata=md, color=tuple(obj["color"]) + (1.0,), shading="smooth",
                                  parent=view.scene)
        # Opaque (vispy's Mesh default is the 'translucent' preset = blending on)
        # and back-face culling, as chiaroscuro does for closed meshes.
        mesh.set_gl_state("opaque", depth_test=True, cull_face=cull)
        sf = mesh.shading_filter
        sf.light_dir = tuple(light["direction"])  # travel direction, scene coords
        sf.diffuse_light = tuple(light["color"]) + (light["intensity"],)
        sf.specular_light = tuple(light["color"]) + (light["intensity"],)
        sf.ambient_light = tuple(amb) + (1.0,)
        sf.ambient_coefficient = (1.0, 1.0, 1.0, 1.0)
        sf.diffuse_coefficient = (1.0, 1.0, 1.0, 1.0)
        sf.specular_coefficient = tuple(obj["specular"]) + (1.0,)
        sf.shininess = obj["shininess"]

    # force a layout pass so the viewbox has its final size before timing
    canvas.size = (w, h)
    view.camera.view_changed()

    def render_and_read():
        return canvas.render(alpha=True)  # (H, W, 4) uint8; draw + glReadPixels

    gl_info = {}
    try:
        from vispy.gloo import gl

        canvas.set_current()
        gl_info = {
            "gl_renderer": gl.glGetParameter(gl.GL_RENDERER),
            "gl_version": gl.glGetParameter(gl.GL_VERSION),
        }
    except Exception as exc:  # pragma: no cover
        gl_info = {"gl_renderer": f"? ({exc})"}
    return render_and_read, {
        "version": vispy.__version__,
        "backend": backend,
        "shading": "Phong (vispy ShadingFilter smooth, per-fragment)",
        "aa": "none (single-sample FBO)",
        "state": "opaque, depth test, " + ("back-face culling" if cull else "no culling"),
        "readback": "SceneCanvas.render() -> glReadPixels RGBA uint8",
        **gl_info,
    }


if __name__ == "__main__":
    run_peer("vispy", setup, parse_args())
