"""Analytic accessibility oracles for the ambient-occlusion tests (cosine weighting, no code shared with
the embree bake): the point-to-polygon form factor and the point-to-parallel-disk form factor."""

import math

import numpy as np


def polygon_form_factor(point, normal, polygon) -> float:
    """Cosine-weighted fraction of the hemisphere about `normal` at `point` covered by a planar polygon
    lying wholly in front of the point's tangent plane (Lambert's formula: (1/2π) Σ γ_i N·unit(R_i × R_i+1))."""
    r = np.asarray(polygon, np.float64) - np.asarray(point, np.float64)
    r /= np.linalg.norm(r, axis=1, keepdims=True)
    total = 0.0
    for a, b in zip(r, np.roll(r, -1, axis=0)):
        c = np.cross(a, b)
        length = np.linalg.norm(c)
        if length > 0:
            total += math.acos(float(np.clip(a @ b, -1.0, 1.0))) * float(np.asarray(normal) @ c) / length
    return abs(total) / (2 * math.pi)


def parallel_disk_form_factor(height, offset, radius) -> np.ndarray:
    """Form factor from a point facing a parallel disk of `radius` at `height`, `offset` from its axis
    (Howell's catalogue B-13): ½·(1 − (h² + ρ² − R²) / √((h² + ρ² + R²)² − 4R²ρ²))."""
    h2, p2, r2 = height * height, np.asarray(offset, np.float64) ** 2, radius * radius
    return 0.5 * (1 - (h2 + p2 - r2) / np.sqrt((h2 + p2 + r2) ** 2 - 4 * r2 * p2))


def within_4_sigma(values, expected, rays, what) -> bool:
    """Monte Carlo check of per-vertex estimates from `rays` rays each against exact values."""
    values, expected = np.asarray(values, np.float64), np.asarray(expected, np.float64)
    sigma = np.sqrt(np.maximum(expected * (1 - expected), 1 / rays) / rays)
    err = np.abs(values - expected)
    worst = int(np.argmax(err / sigma))
    print(f"{what}: {len(values)} vertices, max |dA| = {err.max():.4f}, worst {values[worst]:.4f} vs exact "
          f"{expected[worst]:.4f} ({err[worst] / sigma[worst]:.1f} sigma)")
    return bool(np.all(err < 4 * sigma))
