// Shared uniform layouts: Light, FrameUniforms, ObjectData. They are declared once, in render/uniforms.py,
// which also gives their numpy dtypes; "uniforms.wgsl" is generated from those declarations (gpu/layout.py).
#include "uniforms.wgsl"
