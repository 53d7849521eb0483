"""gpu/pass_calls.py: render-pass calls recorded once and replayed through wgpu-native's C functions give the
pixels the public wgpu-py methods give, for every call it knows; anything else falls back to those methods."""

import numpy as np
import pytest
import wgpu

import chiaroscuro as cs
from chiaroscuro.gpu import get_gpu, pass_calls
from chiaroscuro.gpu.readback import Readback

SIZE = 32
SHADER = """
struct Tint { value: vec4<f32> };
@group(0) @binding(0) var<uniform> tint: Tint;
@vertex fn vs(@location(0) p: vec2<f32>) -> @builtin(position) vec4<f32> { return vec4<f32>(p, 0.5, 1.0); }
@fragment fn fs() -> @location(0) vec4<f32> { return tint.value; }
"""


def _setup():
    gpu = get_gpu()
    dev = gpu.device
    module = dev.create_shader_module(code=SHADER)
    layout = dev.create_bind_group_layout(entries=[{"binding": 0, "visibility": wgpu.ShaderStage.FRAGMENT,
                                                    "buffer": {"type": "uniform", "has_dynamic_offset": True}}])

    def pipeline_with(stencil):
        return dev.create_render_pipeline(
            layout=dev.create_pipeline_layout(bind_group_layouts=[layout]),
            vertex={"module": module, "entry_point": "vs",
                    "buffers": [{"array_stride": 8, "attributes": [{"format": "float32x2", "offset": 0, "shader_location": 0}]}]},
            primitive={"topology": "triangle-list"},
            depth_stencil={"format": gpu.depth_stencil_format, "depth_write_enabled": False, "depth_compare": "always",
                           "stencil_front": stencil, "stencil_back": stencil},
            fragment={"module": module, "entry_point": "fs", "targets": [{"format": "rgba8unorm"}]})

    pipeline = pipeline_with({"compare": "always", "pass_op": "replace"})
    stencil_pipeline = pipeline_with({"compare": "equal", "pass_op": "keep"})
    tints = np.zeros((3, 64), np.float32)  # three tints 256 bytes apart (the dynamic offset's alignment)
    tints[0, :4], tints[1, :4], tints[2, :4] = (1, 0, 0, 1), (0, 0.5, 1, 1), (0, 1, 0, 1)
    uniform = dev.create_buffer_with_data(data=tints.tobytes(), usage=wgpu.BufferUsage.UNIFORM)
    group = dev.create_bind_group(layout=layout, entries=[{"binding": 0, "resource": {"buffer": uniform, "offset": 0, "size": 16}}])
    spare_quad = [[-1, -1], [-1, -1], [1, -1], [1, 1], [-1, 1]]  # vertex 0 a spare: the quad at 1..4
    full_screen = [[1, 1], [-1, 1], [-1, -1], [1, 1], [-1, -1], [1, -1]]  # at 5..10
    quad = np.array(spare_quad + full_screen, np.float32)
    vertices = dev.create_buffer_with_data(data=quad.tobytes(), usage=wgpu.BufferUsage.VERTEX)
    indices = dev.create_buffer_with_data(data=np.array([0, 1, 2, 0, 2, 3], np.uint32).tobytes(), usage=wgpu.BufferUsage.INDEX)
    colour = dev.create_texture(size=(SIZE, SIZE, 1), format="rgba8unorm",
                                usage=wgpu.TextureUsage.RENDER_ATTACHMENT | wgpu.TextureUsage.COPY_SRC)
    depth = dev.create_texture(size=(SIZE, SIZE, 1), format=gpu.depth_stencil_format, usage=wgpu.TextureUsage.RENDER_ATTACHMENT)
    return gpu, (pipeline, group, vertices, indices, stencil_pipeline), colour, depth


def _draws(rp, pipeline, group, vertices, indices, stencil_pipeline):
    """Every call pass_calls knows how to replay natively, each with an effect on the pixels: non-zero first and
    base indices and vertices, an asymmetric viewport, and a draw that passes only where the stencil holds the
    reference the first draw wrote."""
    rp.set_pipeline(pipeline)
    rp.set_vertex_buffer(0, vertices)
    rp.set_index_buffer(indices, "uint32")
    rp.set_stencil_reference(3)
    rp.set_bind_group(0, group, [0])
    rp.set_scissor_rect(2, 3, 12, 9)
    rp.draw_indexed(3, 1, 3, 1, 0)  # indices 3..5 (0, 2, 3) + base vertex 1: the quad's upper left half
    rp.set_stencil_reference(5)
    rp.set_bind_group(0, group, [256])
    rp.set_viewport(16, 4, 16, 8, 0.0, 1.0)
    rp.set_scissor_rect(0, 0, SIZE, SIZE)
    rp.draw(3, 1, 1, 0)  # vertices 1..3: the quad's lower right half, in the viewport, blue
    rp.set_pipeline(stencil_pipeline)  # green where the stencil holds 3: the first draw's pixels
    rp.set_viewport(0, 0, SIZE, SIZE, 0.0, 1.0)
    rp.set_stencil_reference(3)
    rp.set_bind_group(0, group, [512])
    rp.draw(6, 1, 5, 0)  # the full-screen pair at vertices 5..10
    rp.begin_occlusion_query(0)
    rp.end_occlusion_query()


def _frame(gpu, colour, depth, encode):
    enc = gpu.device.create_command_encoder()
    rp = enc.begin_render_pass(
        color_attachments=[{"view": colour.create_view(), "load_op": "clear", "store_op": "store", "clear_value": (0, 0, 0, 0)}],
        depth_stencil_attachment={"view": depth.create_view(), "depth_load_op": "clear", "depth_store_op": "store",
                                  "depth_clear_value": 0.0, "stencil_load_op": "clear", "stencil_store_op": "store"},
        occlusion_query_set=_frame.queries)
    encode(rp)
    rp.end()
    gpu.queue.submit([enc.finish()])
    return Readback(gpu).texture(colour).copy()


@pytest.mark.parametrize("native", [True, False])
def test_replay_gives_the_recorded_pixels(native, monkeypatch):
    gpu, objects, colour, depth = _setup()
    _frame.queries = gpu.device.create_query_set(type="occlusion", count=1)
    direct = _frame(gpu, colour, depth, lambda rp: _draws(rp, *objects))
    green, blue = direct[..., 1] == 255, direct[..., 2] == 255
    # Where each draw lands, worked out here: the first draw's upper left half of the screen (NDC y > x) inside
    # its scissor box, turned green by the stencil test; the second's lower right half (y < x) of its viewport.
    r, c = np.mgrid[0:SIZE, 0:SIZE] + 0.5
    upper_left = (1 - 2 * r / SIZE > 2 * c / SIZE - 1) & (c >= 2) & (c < 14) & (r >= 3) & (r < 12)
    u, v = 2 * (c - 16) / 16 - 1, 1 - 2 * (r - 4) / 8
    lower_right = (v < u) & (c >= 16) & (r >= 4) & (r < 12)
    tie = np.abs(u - v) < 1e-6  # pixel centres on the diagonal: the rasteriser's tie rule
    assert np.array_equal(green, upper_left) and upper_left.sum() > 50
    assert np.array_equal(blue[~tie], lower_right[~tie]) and lower_right.sum() > 40

    kept = {}

    def record(rp):
        kept["recording"] = pass_calls.PassRecording(rp)
        _draws(kept["recording"], *objects)

    assert np.array_equal(_frame(gpu, colour, depth, record), direct)
    recording = kept["recording"]
    assert recording.native() is not None, "every call here has a native form: the fast path must be taken"
    monkeypatch.setattr(pass_calls, "NATIVE", native)
    assert np.array_equal(_frame(gpu, colour, depth, recording.replay), direct)


def test_a_call_without_a_native_form_replays_through_wgpu_py():
    gpu, objects, colour, depth = _setup()
    _frame.queries = gpu.device.create_query_set(type="occlusion", count=1)

    def draws(rp):
        rp.push_debug_group("probe")
        _draws(rp, *objects)
        rp.pop_debug_group()

    direct = _frame(gpu, colour, depth, draws)
    kept = {}

    def record(rp):
        kept["recording"] = pass_calls.PassRecording(rp)
        draws(kept["recording"])

    _frame(gpu, colour, depth, record)
    assert kept["recording"].native() is None
    assert np.array_equal(_frame(gpu, colour, depth, kept["recording"].replay), direct)


def test_csg_still_view_replays_natively_with_the_same_pixels(monkeypatch):
    """The CSG still view's recorded passes (stage._replayed) take the native path, and its pixels are those
    of the same replay through wgpu-py."""
    compiled = []
    native = pass_calls.PassRecording.native

    def spy(self):
        calls = native(self)
        compiled.append(calls is not None)
        return calls

    monkeypatch.setattr(pass_calls.PassRecording, "native", spy)
    r = cs.Renderer(96, 96)
    images = {}
    for on in (True, False):
        monkeypatch.setattr(pass_calls, "NATIVE", on)
        scene = cs.demo_scene("csg-grid")
        for _ in range(4):  # first use, sampling, recording, replays
            frame = r.render(scene, scene.camera, cs.Recipe(csg="scs"))
        images[on] = frame.image_array().copy()
    assert compiled and all(compiled)  # the depth and shading passes' recordings, each compiled to C calls
    assert np.array_equal(images[True], images[False])
