"""Render/compute pipeline and sampler caches keyed by their full descriptors.

Pipelines use explicit bind-group layouts so one bind group serves every
pipeline of a technique; layouts are cached by their entry tuples.
"""

from __future__ import annotations

from dataclasses import dataclass

from .shaders import shader_module
from .state import PassState


@dataclass(frozen=True)
class VertexLayout:
    """One interleaved vertex buffer: stride and (shader location, format, offset) triples."""

    stride: int
    attributes: tuple

    def descriptor(self) -> dict:
        return {
            "array_stride": self.stride,
            "step_mode": "vertex",
            "attributes": [{"shader_location": loc, "format": fmt, "offset": off} for loc, fmt, off in self.attributes],
        }


#: The mesh vertex buffer every technique draws: position, normal, uv, tangent (xyz + handedness).
MESH_VERTEX = VertexLayout(48, ((0, "float32x3", 0), (1, "float32x3", 12), (2, "float32x2", 24), (3, "float32x4", 32)))
#: Positions only, for depth-only and stencil passes that read the same buffer.
MESH_POSITION_ONLY = VertexLayout(48, ((0, "float32x3", 0),))


def bind_group_layout(gpu, entries: tuple):
    """entries: tuples (binding, visibility, kind, detail) -> a cached GPUBindGroupLayout.

    kind: "uniform" | "storage" | "read-only-storage" | "texture" | "array-texture" | "volume-texture" |
    "depth-texture" | "uint-texture" | "cube-texture" | "cube-array-texture" | "sampler" | "comparison-sampler" |
    "storage-texture" (write-only; detail: the format, or (format, view dimension) for a layered view) |
    "read-only-storage-texture" (detail as for "storage-texture").
    """
    cache = gpu.cache("bind_group_layouts")
    layout = cache.get(entries)
    if layout is None:
        desc = []
        for binding, visibility, kind, detail in entries:
            e = {"binding": binding, "visibility": visibility}
            if kind in ("uniform", "storage", "read-only-storage"):
                e["buffer"] = {"type": kind, "has_dynamic_offset": bool(detail)}
            elif kind == "texture":
                e["texture"] = {"sample_type": detail or "float", "view_dimension": "2d"}
            elif kind == "unfilterable-texture":
                e["texture"] = {"sample_type": "unfilterable-float", "view_dimension": detail or "2d"}
            elif kind == "array-texture":
                e["texture"] = {"sample_type": "float", "view_dimension": "2d-array"}
            elif kind == "cube-texture":
                e["texture"] = {"sample_type": "float", "view_dimension": "cube"}
            elif kind == "cube-array-texture":
                e["texture"] = {"sample_type": "float", "view_dimension": "cube-array"}
            elif kind == "volume-texture":
                e["texture"] = {"sample_type": "float", "view_dimension": "3d"}
            elif kind == "depth-texture":
                e["texture"] = {"sample_type": "depth", "view_dimension": detail or "2d"}
            elif kind == "uint-texture":
                e["texture"] = {"sample_type": "uint", "view_dimension": "2d"}
            elif kind == "sampler":
                e["sampler"] = {"type": detail or "filtering"}
            elif kind == "comparison-sampler":
                e["sampler"] = {"type": "comparison"}
            elif kind in ("storage-texture", "read-only-storage-texture"):  # detail: format or (format, view dimension)
                fmt, dimension = (detail, "2d") if isinstance(detail, str) else detail
                access = "write-only" if kind == "storage-texture" else "read-only"
                e["storage_texture"] = {"access": access, "format": fmt, "view_dimension": dimension}
            else:
                raise ValueError(f"unknown binding kind {kind!r}")
            desc.append(e)
        layout = gpu.device.create_bind_group_layout(entries=desc)
        cache[entries] = layout
    return layout


def render_pipeline(
    gpu,
    shader: str,
    state: PassState,
    color_formats: tuple,
    depth_format: str | None,
    layouts: tuple,
    vertex_layouts: tuple = (MESH_VERTEX,),
    vertex_entry: str = "vs_main",
    fragment_entry: str | None = "fs_main",
    constants: tuple = (),
    sample_count: int = 1,
):
    """A cached GPURenderPipeline; `layouts` are bind-group-layout entry tuples, `constants` WGSL overrides."""
    key = (shader, state, color_formats, depth_format, layouts, vertex_layouts, vertex_entry, fragment_entry, constants, sample_count)
    cache = gpu.cache("render_pipelines")
    pipeline = cache.get(key)
    if pipeline is not None:
        return pipeline
    module = shader_module(gpu, shader)
    layout = gpu.device.create_pipeline_layout(bind_group_layouts=[bind_group_layout(gpu, e) for e in layouts])
    consts = dict(constants)
    vertex = {"module": module, "entry_point": vertex_entry, "buffers": [v.descriptor() for v in vertex_layouts]}
    if consts:
        vertex["constants"] = consts
    fragment = None
    if fragment_entry is not None:
        fragment = {"module": module, "entry_point": fragment_entry, "targets": state.targets(color_formats)}
        if consts:
            fragment["constants"] = consts
    pipeline = gpu.device.create_render_pipeline(
        label=f"{shader}:{fragment_entry}",
        layout=layout,
        vertex=vertex,
        primitive=state.primitive(),
        depth_stencil=state.depth_stencil(depth_format),
        multisample={"count": sample_count},
        fragment=fragment,
    )
    cache[key] = pipeline
    return pipeline


def compute_pipeline(gpu, shader: str, entry: str, layouts: tuple, constants: tuple = ()):
    key = (shader, entry, layouts, constants)
    cache = gpu.cache("compute_pipelines")
    pipeline = cache.get(key)
    if pipeline is None:
        layout = gpu.device.create_pipeline_layout(bind_group_layouts=[bind_group_layout(gpu, e) for e in layouts])
        compute = {"module": shader_module(gpu, shader), "entry_point": entry}
        if constants:
            compute["constants"] = dict(constants)
        pipeline = gpu.device.create_compute_pipeline(label=f"{shader}:{entry}", layout=layout, compute=compute)
        cache[key] = pipeline
    return pipeline


def sampler(gpu, **desc):
    key = tuple(sorted(desc.items()))
    cache = gpu.cache("samplers")
    s = cache.get(key)
    if s is None:
        s = gpu.device.create_sampler(**desc)
        cache[key] = s
    return s
