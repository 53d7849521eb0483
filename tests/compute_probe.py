"""One compute dispatch of a probe shader over storage buffers: how the tests ask the GPU what it sees."""

from __future__ import annotations

from chiaroscuro.gpu.flags import SS
from chiaroscuro.gpu.pipelines import bind_group_layout


def dispatch_once(gpu, code: str, buffers: list, entry: str = "main"):
    """Compile `code` (naga validates it) and run `entry` once; buffers[0] is read-only storage at binding 0,
    the rest read-write storage at bindings 1, 2, ..."""
    entries = tuple((i, SS.COMPUTE, "read-only-storage" if i == 0 else "storage", False) for i in range(len(buffers)))
    layout = bind_group_layout(gpu, entries)
    module = gpu.device.create_shader_module(code=code)
    pipeline = gpu.device.create_compute_pipeline(layout=gpu.device.create_pipeline_layout(bind_group_layouts=[layout]),
                                                  compute={"module": module, "entry_point": entry})
    group = gpu.device.create_bind_group(layout=layout, entries=[
        {"binding": i, "resource": {"buffer": b, "offset": 0, "size": b.size}} for i, b in enumerate(buffers)])
    encoder = gpu.device.create_command_encoder()
    cp = encoder.begin_compute_pass()
    cp.set_pipeline(pipeline)
    cp.set_bind_group(0, group)
    cp.dispatch_workgroups(1)
    cp.end()
    gpu.queue.submit([encoder.finish()])
