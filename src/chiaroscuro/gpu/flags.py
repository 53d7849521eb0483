"""wgpu's flag names, handed out by gpu/ so that no module outside it imports wgpu (an import-linter contract)."""

from __future__ import annotations

import wgpu

BufferUsage = wgpu.BufferUsage
TextureUsage = wgpu.TextureUsage
ShaderStage = wgpu.ShaderStage
MapMode = wgpu.MapMode

#: The short names the passes' bind-group layout tables and buffer creations are written with.
BU, TU, SS = BufferUsage, TextureUsage, ShaderStage
