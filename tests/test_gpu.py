"""The GPU layer: adapter facts, WGSL includes, caches, uniform layouts, readback, timestamps."""

import numpy as np
import pytest
import wgpu

import chiaroscuro as cs
from chiaroscuro.errors import ChiaroscuroError
from chiaroscuro.gpu import get_gpu
from chiaroscuro.gpu.pipelines import render_pipeline
from chiaroscuro.gpu.readback import Readback
from chiaroscuro.gpu.shaders import load_wgsl
from chiaroscuro.gpu.state import OPAQUE
from chiaroscuro.gpu.targets import depth_stencil_texture
from chiaroscuro.render import uniforms
from chiaroscuro.render.scene_gpu import FRAME_LAYOUT, OBJECT_LAYOUT

from compute_probe import dispatch_once


def test_one_shared_device_with_negotiated_features():
    gpu = get_gpu()
    assert get_gpu() is gpu
    assert gpu.features <= set(gpu.adapter.features)
    assert gpu.depth_stencil_format in ("depth32float-stencil8", "depth24plus-stencil8")


def test_adapter_override_unknown_name(monkeypatch):
    from chiaroscuro.gpu import device

    monkeypatch.setenv("CHIAROSCURO_ADAPTER", "no-such-adapter-xyz")
    with pytest.raises(ChiaroscuroError, match="matches no adapter"):
        device._choose_adapter()


def test_wgsl_include_expands_shared_files_once():
    src = load_wgsl("render/forward.wgsl")
    assert "#include" not in src
    assert src.count("struct FrameUniforms") == 1  # common.wgsl reached through lighting.wgsl only once
    assert "fn blinn_phong" in src


def test_pipeline_cache_returns_same_object():
    gpu = get_gpu()
    from chiaroscuro.render.renderer import VISIBILITY_LAYOUT
    from chiaroscuro.render.shading import DEFAULT_ENTRIES, DEFAULT_SHADER

    args = (gpu, DEFAULT_SHADER, OPAQUE, ("rgba16float",), gpu.depth_stencil_format, (FRAME_LAYOUT, OBJECT_LAYOUT, VISIBILITY_LAYOUT))
    entries = dict(zip(("vertex_entry", "fragment_entry"), DEFAULT_ENTRIES))
    assert render_pipeline(*args, **entries) is render_pipeline(*args, **entries)


STRIDE_PROBE = """
#include "common.wgsl"
@group(0) @binding(0) var<storage, read> objects: array<ObjectData>;
@group(0) @binding(1) var<storage, read_write> out: array<u32>;
@compute @workgroup_size(1) fn main() { out[0] = arrayLength(&objects); }
"""


def test_object_table_stride_matches_numpy(tmp_path, monkeypatch):
    """arrayLength(buffer of N numpy records) == N only if the WGSL stride equals OBJECT_DTYPE.itemsize."""
    from chiaroscuro.gpu import shaders

    gpu = get_gpu()
    n = 7
    buf = gpu.device.create_buffer(size=n * uniforms.OBJECT_DTYPE.itemsize, usage=wgpu.BufferUsage.STORAGE)
    out = gpu.device.create_buffer(size=16, usage=wgpu.BufferUsage.STORAGE | wgpu.BufferUsage.COPY_SRC)
    src = shaders._INCLUDE.sub(lambda m: load_wgsl("render/shaders/" + m.group(1)), STRIDE_PROBE)
    dispatch_once(gpu, src, [buf, out])
    got = np.frombuffer(gpu.queue.read_buffer(out), np.uint32)[0]
    assert got == n


def test_stencil_and_raw_depth_readback_of_cleared_target():
    gpu = get_gpu()
    tex = depth_stencil_texture(gpu, 33, 17)
    enc = gpu.device.create_command_encoder()
    rp = enc.begin_render_pass(color_attachments=[], depth_stencil_attachment={
        "view": tex.create_view(), "depth_load_op": "clear", "depth_store_op": "store", "depth_clear_value": 0.25,
        "stencil_load_op": "clear", "stencil_store_op": "store", "stencil_clear_value": 201,
    })
    rp.end()
    gpu.queue.submit([enc.finish()])
    rb = Readback(gpu)
    stencil = rb.stencil(tex)
    assert stencil.shape == (17, 33) and np.all(stencil == 201)
    depth = rb.depth(tex, "raw")
    assert np.allclose(depth, 0.25)
    # Linearised (reversed-Z, z = n (f - d) / ((f - n) d)): z = 0.25 with near 1, far 10 -> d = n f / (n + z (f - n)),
    # and the other modes: d = n / z (infinite far), d = f - z (f - n) (orthographic).
    assert np.allclose(rb.depth(tex, "perspective", 1.0, 10.0), 10 / (1 + 0.25 * 9), rtol=1e-6)
    assert np.allclose(rb.depth(tex, "infinite", 1.0, float("inf")), 1 / 0.25, rtol=1e-6)
    assert np.allclose(rb.depth(tex, "orthographic", 1.0, 10.0), 10 - 0.25 * 9, rtol=1e-6)


def test_frame_timings_and_stencil_aov():
    scene = cs.demo_scene("spheres")
    frame = cs.Renderer(64, 48).render(scene, scene.camera)
    t = frame.timings
    assert t["cpu_encode_ms"] > 0
    if get_gpu().has_timestamps:
        assert set(t["passes"]) == {"scene"} and t["passes"]["scene"] >= 0
    assert np.all(frame.aov("stencil") == 0)  # the forward pass clears and never writes stencil


def test_static_scene_records_draws_once():
    scene = cs.demo_scene("spheres")
    r = cs.Renderer(32, 32)
    r.render(scene, scene.camera)
    sg = r.scene_gpu(scene)
    bundles = dict(sg.bundles)
    r.render(scene, scene.camera)
    assert sg.bundles == bundles  # replayed, not re-recorded
    scene.objects[1].transform = cs.math3d.translate((0, 2, 0))
    r.render(scene, scene.camera)
    assert sg.bundles == bundles  # a transform is a uniform upload, not a new bundle
    scene.add(cs.Mesh.box())
    r.render(scene, scene.camera)
    assert sg.bundles != bundles
