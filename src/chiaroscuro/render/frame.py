"""Frame: the plain-data result of one render, read back lazily.

Nothing leaves the GPU until an attribute is asked for; `image()` reads
8-bit sRGB texels written by a presentation pass rather than converting
floats on the CPU; staging buffers are reused from frame to frame.  A
renderer double-buffers its targets: when a third frame needs them, the
oldest live frame first copies what it holds (colour, 8-bit image, depth,
timings) into numpy, so old frames stay valid.

A direct frame (render/display.py) was drawn straight into the 8-bit image and
holds no linear colour: `color` renders the same frame (scene version, camera,
recipe) again into the linear target when it is first read, and refuses once
the scene's version or the registered techniques have changed, or when the
frame rendered again does not give this frame's 8-bit image within 1 LSB (a
change no version saw).  A change that leaves every 8-bit pixel as it was
(e.g. a brighter light where the image clips already) goes unseen.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..errors import ChiaroscuroError, InputError
from . import registry

AOV_NAMES = ("normal", "position", "object_id", "depth", "stencil", "visibility")


class Frame:
    def __init__(self, renderer, targets, scene, camera, recipe, cpu_times, ctx):
        self.width = renderer.width
        self.height = renderer.height
        self.camera = camera
        self.recipe = recipe
        #: The GPU passes of the frame, in order.
        self.passes = tuple(ctx.passes)
        #: The passes plus the steps done inside another pass (e.g. shadow-map lookups in "scene").
        self.steps = tuple(ctx.steps)
        self._shadowed_lights = ctx.shadowed_lights
        self._extra_aovs = dict(ctx.extra_aovs)
        self._skip_objects = frozenset(ctx.skip_objects)
        self._aov_hooks = list(ctx.aov_hooks)
        self._renderer = renderer
        self._targets = targets
        #: Drawn straight into the 8-bit target: no linear colour until `color` renders it (render/display.py).
        self.direct = targets.direct
        self._records = registry.records() if self.direct else ()  # what renders its colour again
        self._scene = scene
        self._scene_version = scene.version
        self._cpu_encode_ms, self._submit_ms = cpu_times
        self._cache: dict = {}

    # -- lazily read attributes ----------------------------------------------
    def _cached(self, key, read):
        """self._cache[key], computed by read() the first time while holding the renderer's lock: another
        thread's render must not reuse (or evict) these targets, or map the staging buffers, meanwhile."""
        if key not in self._cache:
            with self._renderer.lock:
                if key not in self._cache:  # evicted (copied to numpy) while this thread waited
                    self._cache[key] = read()
        return self._cache[key]

    def _live_targets(self):
        if self._targets is None:
            raise ChiaroscuroError("this frame's GPU targets were released; read its data before rendering more frames")
        return self._targets

    @property
    def color(self) -> np.ndarray:
        """H×W×4 float32 linear scene-referred colour (alpha 1 where drawn and on the background), before
        the recipe's exposure and tone mapping, which only image() applies.  A direct frame renders itself
        again in linear colour for this (the same pixels as Recipe(direct=False) would have given)."""
        return self._cached("color", self._read_color)

    def _read_color(self) -> np.ndarray:
        if not self.direct:
            return self._renderer._readback.texture(self._live_targets().hdr).astype(np.float32)
        if self._scene.version != self._scene_version:
            raise ChiaroscuroError("the scene changed after this frame was rendered straight to 8 bits; read Frame.color "
                                   "before changing the scene, or render with Recipe(direct=False)")
        if registry.records() != self._records:
            raise ChiaroscuroError("the registered techniques changed after this frame was rendered straight to 8 bits; "
                                   "read Frame.color before registering or removing one, or render with Recipe(direct=False)")
        image = self.image_array()  # before the render again, which may take these targets
        linear = self._renderer.render(self._scene, self.camera, replace(self.recipe, direct=False))
        # Not every change moves Scene.version (an assigned environment, the light list edited in place, a newer
        # AO bake): the render again must give this frame's image (the HDR path is within 1 LSB of the direct one),
        # or it is another picture's colour.
        if np.abs(linear.image_array().astype(np.int16) - image).max(initial=0) > 1:
            raise ChiaroscuroError("the scene changed after this frame was rendered straight to 8 bits (rendered again, it "
                                   "no longer gives this frame's image); read Frame.color before changing the scene, or "
                                   "render with Recipe(direct=False)")
        return linear.color

    def image_array(self) -> np.ndarray:
        """H×W×4 uint8, sRGB-encoded, as written to PNG: colour × recipe.exposure, tone mapped
        (recipe.tone_mapping), clipped to [0, 1]."""
        return self._cached("image", lambda: self._renderer._read_image(self._live_targets(), self.recipe))

    def image(self):
        """The frame as an 8-bit sRGB PIL image (RGBA)."""
        from PIL import Image

        return Image.fromarray(self.image_array(), mode="RGBA")

    def _repr_png_(self) -> bytes:
        """PNG bytes of image(): Jupyter and IPython show a Frame inline."""
        import io

        buffer = io.BytesIO()
        self.image().save(buffer, format="PNG")
        return buffer.getvalue()

    @property
    def depth(self) -> np.ndarray:
        """H×W float32 eye-space distance along the view axis; inf where nothing was drawn."""
        cam = self.camera
        return self._cached("depth", lambda: self._renderer._readback.depth(
            self._live_targets().depth, cam.depth_mode, cam.near, cam.linear_far))

    @property
    def depth_ndc(self) -> np.ndarray:
        """H×W float32 raw depth-buffer values (reversed-Z: 1 at the near plane, 0 at far/infinity and where
        nothing was drawn; gpu/state.py)."""
        return self._cached("depth_ndc", lambda: self._renderer._readback.depth(self._live_targets().depth, "raw"))

    @property
    def coverage(self) -> np.ndarray:
        """H×W bool: where any surface was drawn."""
        return np.isfinite(self.depth)

    def aov(self, name: str, light: int | None = None) -> np.ndarray:
        """Auxiliary outputs: "normal" / "position" (H×W×3 world, NaN where empty), "object_id"
        (H×W int32, −1 where empty), "depth", "stencil" (H×W uint8), "visibility" (H×W in [0, 1]
        for light `light`, 1 on the background); techniques may publish more (e.g. debug views)."""
        if name not in AOV_NAMES and name not in self._extra_aovs:
            raise InputError(f"unknown AOV {name!r}; available: {', '.join(AOV_NAMES)}")
        if light is not None and name != "visibility":
            raise InputError(f"light=… goes with the 'visibility' AOV only, not {name!r}")
        if name == "depth":
            return self.depth
        if name == "stencil":
            return self._cached("stencil", lambda: self._renderer._readback.stencil(self._live_targets().depth))
        if name == "visibility":
            n = len(self._scene.lights)
            if isinstance(light, bool) or not isinstance(light, (int, np.integer)) or not (0 <= light < n):
                raise InputError(f"visibility needs light=i with 0 <= i < {n} (the scene's number of lights)")
            return self._cached(f"visibility{int(light)}", lambda: self._visibility(int(light)))
        if name in self._extra_aovs:
            return self._cached(name, self._extra_aovs[name])
        if name not in self._cache:
            if self._scene.version != self._scene_version:
                raise ChiaroscuroError("the scene changed after this frame was rendered; ask for AOVs before changing it")
            self._cache.update(self._renderer._render_aovs(self._scene, self.camera, self._skip_objects, self._aov_hooks))
        return self._cache[name]

    def _visibility(self, light: int) -> np.ndarray:
        if not self._shadowed_lights & (1 << light):
            return np.ones((self.height, self.width), np.float32)  # no shadow technique: every point sees it
        mask = self._renderer._readback.texture(self._live_targets().masks.texture, layer=light)[..., 0]
        return np.where(self.coverage, mask, 1.0).astype(np.float32)

    @property
    def timings(self) -> dict:
        """{"passes": {pass: GPU ms}, "gpu_ms": total, "cpu_encode_ms": Python's ms to plan, upload and
        encode the frame (with the waits of stages that submit work of their own and read it back while encoding:
        CSG's sequence discovery in a view's first frame, its sampling in the second; that GPU time is in
        "passes" too), "submit_ms": the driver's queue.submit call, "untimed_passes": passes past the timer's
        capacity (listed in Frame.passes, not timed)}."""
        return self._cached("timings", self._read_timings)

    def _read_timings(self) -> dict:
        passes = self._targets.timer.read() if self._targets is not None else {}
        untimed = self._targets.timer.untimed if self._targets is not None else 0
        return {"passes": passes, "gpu_ms": float(sum(passes.values())), "cpu_encode_ms": self._cpu_encode_ms,
                "submit_ms": self._submit_ms, "untimed_passes": untimed}

    # -- target recycling -----------------------------------------------------
    def _evict(self):
        """Copy what the GPU targets hold into numpy before the renderer reuses them."""
        with self._renderer.lock:
            if self._targets is None:
                return
            if not self.direct:  # a direct frame's colour is rendered again when read, not kept
                self.color
            self.image_array(), self.depth, self.timings
            for i in range(len(self._scene.lights)):
                if self._shadowed_lights & (1 << i):
                    self.aov("visibility", light=i)
            self._targets = None

    def __repr__(self):
        return f"Frame({self.width}x{self.height}, passes={list(self.passes)})"
