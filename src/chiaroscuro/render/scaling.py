"""How a frame's cost grows with the triangle count: the peer scene at four detail levels (scene/demos.peer_scene:
12 818, 51 128, 204 368 and 817 328 triangles), frames interleaved in one process (render/comparison.py)."""

from __future__ import annotations

from .comparison import interleaved_medians

#: peer_scene's detail levels the sweep draws (each 4× the triangles of the one before).
DETAILS = (-1, 0, 1, 2)


def marginal_costs(triangles, ms) -> list:
    """ms per 100k triangles between successive levels (the slope of cost against triangles)."""
    return [1e5 * (m1 - m0) / (t1 - t0) for (t0, m0), (t1, m1) in zip(zip(triangles, ms), zip(triangles[1:], ms[1:]))]


def peer_scene_by_triangles(width: int = 1024, height: int = 768, frames: int = 20, warmup: int = 3) -> dict:
    """A bench figure: "peer scene by triangles", ms per frame (GPU timestamps, wall where the device has none) at
    each level; value = the steepest step's ms per triangle over the first step's (1 = linear growth).  Process
    CPU ms beside them: on a software rasteriser sharing its cores, the steadier of the two."""
    from ..scene.demos import peer_scene

    scenes = {detail: peer_scene(detail) for detail in DETAILS}
    med, timestamps = interleaved_medians(scenes, width=width, height=height, frames=frames, warmup=warmup)
    column = 2 if timestamps else 0
    triangles = [scenes[d].triangle_count for d in DETAILS]
    ms = [med[d][column] for d in DETAILS]
    slopes = marginal_costs(triangles, ms)
    unit = "GPU" if timestamps else "wall"
    levels = " / ".join(f"{t / 1000:.1f}k {m:.1f}" for t, m in zip(triangles, ms))
    return {"name": f"peer scene by triangles ({width}x{height}, {frames} frames interleaved): {unit} ms per frame "
                    f"{levels}; ms per 100k triangles per step " + " / ".join(f"{s:.1f}" for s in slopes)
                    + "; process CPU ms " + " / ".join(f"{med[d][1]:.1f}" for d in DETAILS) + ", per 100k triangles per step "
                    + " / ".join(f"{s:.1f}" for s in marginal_costs(triangles, [med[d][1] for d in DETAILS])),
            "value": max(slopes) / slopes[0] if slopes[0] > 0 else float("nan"), "unit": "× the first step's ms per triangle"}
