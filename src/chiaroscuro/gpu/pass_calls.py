"""Render-pass calls recorded once and replayed into later passes, through wgpu-native's C functions.

A technique that draws the same pass frame after frame (CSG's still views: hundreds of scissors, stencil
references and draws) records the calls once (`PassRecording` stands in for the pass and forwards every call)
and replays them into each later frame's pass (`replay`).  The replay calls the native functions the
wgpu-py methods call, with the arguments those methods would pass, prepared once when the recording is
compiled: on this machine a wgpu-py pass method costs about 1.6 µs a call, the C function behind it about
0.5 µs (`set_scissor_rect`, 5000 calls).  What the methods add is checking and converting arguments, which
the recording's first run already did with the same arguments, and capturing errors around each call.
wgpu-native keeps a render pass's validation errors (a scissor outside the target, a bad draw range) until
the pass ends, and `end` and the encoder's `finish` are still wgpu-py calls, so those still raise.  An error
wgpu-native reports at the call itself, such as a call on a pass that has already ended, is only logged on
this path; a replay always goes into a pass just begun, where that cannot happen.

The native functions are wgpu-py's private module (`wgpu.backends.wgpu_native._ffi`), so everything here
falls back to the public methods: when that module or a function is missing, or a call has no native form
here, `replay` calls the recorded methods as they were recorded.  The recording keeps every object its calls
name alive as long as it is kept.
"""

from __future__ import annotations

try:  # wgpu-py's own cffi handles on wgpu-native (private: checked, with a fallback)
    from wgpu.backends.wgpu_native._ffi import ffi as _ffi
    from wgpu.backends.wgpu_native._ffi import lib as _lib
    from wgpu.backends.wgpu_native._mappings import enummap as _enummap
except Exception:  # pragma: no cover - another backend or a wgpu-py that moved them
    _ffi = _lib = _enummap = None

#: Set False to replay through the public wgpu-py methods (the A/B baseline; tests compare the two).
NATIVE = True


def _whole(size):
    return size if size else _lib.WGPU_WHOLE_SIZE


def _bind_group(index, group, offsets=()):
    offsets = list(offsets)
    array = _ffi.new("uint32_t[]", offsets) if offsets else _ffi.NULL
    return "wgpuRenderPassEncoderSetBindGroup", (int(index), group._internal, len(offsets), array)


def _bundles(bundles):
    array = _ffi.new("WGPURenderBundle[]", [b._internal for b in bundles])
    return "wgpuRenderPassEncoderExecuteBundles", (len(bundles), array)


#: wgpu-py render-pass method -> (native function name, its arguments after the pass), as the method builds them.
_NATIVE_FORMS = {
    "set_pipeline": lambda pipeline: ("wgpuRenderPassEncoderSetPipeline", (pipeline._internal,)),
    "set_bind_group": _bind_group,
    "set_vertex_buffer": lambda slot, buffer, offset=0, size=None: (
        "wgpuRenderPassEncoderSetVertexBuffer", (int(slot), buffer._internal, int(offset), int(_whole(size)))),
    "set_index_buffer": lambda buffer, index_format, offset=0, size=None: (
        "wgpuRenderPassEncoderSetIndexBuffer",
        (buffer._internal, _enummap[f"IndexFormat.{index_format}"], int(offset), int(_whole(size)))),
    "draw": lambda count, instances=1, first=0, first_instance=0: (
        "wgpuRenderPassEncoderDraw", (int(count), int(instances), int(first), int(first_instance))),
    "draw_indexed": lambda count, instances=1, first=0, base=0, first_instance=0: (
        "wgpuRenderPassEncoderDrawIndexed", (int(count), int(instances), int(first), int(base), int(first_instance))),
    "set_scissor_rect": lambda x, y, w, h: ("wgpuRenderPassEncoderSetScissorRect", (int(x), int(y), int(w), int(h))),
    "set_viewport": lambda x, y, w, h, near, far: (
        "wgpuRenderPassEncoderSetViewport", tuple(float(v) for v in (x, y, w, h, near, far))),
    "set_stencil_reference": lambda ref: ("wgpuRenderPassEncoderSetStencilReference", (int(ref),)),
    "begin_occlusion_query": lambda index: ("wgpuRenderPassEncoderBeginOcclusionQuery", (int(index),)),
    "end_occlusion_query": lambda: ("wgpuRenderPassEncoderEndOcclusionQuery", ()),
    "execute_bundles": _bundles,
}


class PassRecording:
    """Stands in for a render pass while its calls are made once: forwards every call to the pass and keeps
    (method, args) to replay them (`replay`)."""

    def __init__(self, rp):
        self._rp, self.ops = rp, []
        self._native = None  # compiled on the first replay: [(C function, args)], or False when not possible

    def __getattr__(self, name):
        method = getattr(type(self._rp), name)

        def call(*args):
            self.ops.append((method, args))
            return method(self._rp, *args)
        return call

    def detach(self):
        """Drop the pass the calls were made on (ended: kept, it would hold its attachments alive)."""
        self._rp = None

    def native(self):
        """The calls as (C function, arguments after the pass), or None when one has no native form here."""
        if self._native is None:
            self._native = _compile(self.ops) or False
        return self._native or None

    def replay(self, rp):
        """The recorded calls again, on the pass `rp` (a real render pass encoder)."""
        calls = self.native() if NATIVE else None
        if calls is None:
            for method, args in self.ops:
                method(rp, *args)
            return
        ptr = rp._internal
        for function, args in calls:
            function(ptr, *args)


def _compile(ops):
    if _lib is None:
        return None
    out = []
    try:
        for method, args in ops:
            form = _NATIVE_FORMS.get(method.__name__)
            if form is None:
                return None
            name, c_args = form(*args)
            out.append((getattr(_lib, name), c_args))
    except (AttributeError, KeyError, TypeError):  # a wgpu-py whose internals differ: the public methods
        return None
    return out
