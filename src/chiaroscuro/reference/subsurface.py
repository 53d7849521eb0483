"""Numpy references for the subsurface techniques (techniques/subsurface; TECHNIQUES.md §6), one section per part.
They share no code with the GPU paths they check."""

from __future__ import annotations

import numpy as np


# -- diffusion
def gaussian_taps(sigma: float, taps: int = 4) -> tuple:
    """The light map's blur kernel for one axis (TECHNIQUES.md §6c, diffusion.py): 2·taps + 1 samples of the
    Gaussian exp(−x²/2σ²) at x = k·h, h = max(1, ⌈3σ/taps⌉) whole texels, normalised to sum 1.
    Returns (offsets in texels, weights)."""
    h = max(1.0, float(np.ceil(3.0 * sigma / taps)))
    x = np.arange(-taps, taps + 1, dtype=np.float64) * h
    w = np.exp(-0.5 * (x / sigma) ** 2)
    return x.astype(np.int64), w / w.sum()


def dense_kernel(sigma: float, taps: int = 4) -> np.ndarray:
    """gaussian_taps as a dense 1-D correlation kernel (zeros between sparse taps), for scipy.ndimage."""
    offsets, weights = gaussian_taps(sigma, taps)
    kernel = np.zeros(2 * int(offsets[-1]) + 1)
    kernel[offsets + offsets[-1]] = weights
    return kernel


def separable_blur(image: np.ndarray, sigma: float, taps: int = 4) -> np.ndarray:
    """image (H×W×C) correlated with the kernel along x (u), then along y (v); edges repeat (mode "nearest")."""
    from scipy.ndimage import correlate1d

    k = dense_kernel(sigma, taps)
    out = correlate1d(image.astype(np.float64), k, axis=1, mode="nearest")
    return correlate1d(out, k, axis=0, mode="nearest")


def sum_of_gaussians(image: np.ndarray, sigmas, weights, taps: int = 4) -> np.ndarray:
    """d'Eon's incremental sum: G_0 = image, G_k = blur(G_{k−1}, σ_k), result Σ_k w_k ⊙ G_k (rgb weights)."""
    current, total = image.astype(np.float64), np.zeros(image.shape[:2] + (3,))
    for sigma, w in zip(sigmas, weights):
        current = separable_blur(current, sigma, taps)
        total += np.asarray(w, np.float64) * current[..., :3]
    return total


def moments(image: np.ndarray) -> tuple:
    """(mass, mean (x, y), variance (x, y)) of a non-negative 2-D image, in texels (x: columns, y: rows)."""
    y, x = np.mgrid[:image.shape[0], :image.shape[1]].astype(np.float64)
    mass = image.sum()
    mx, my = (image * x).sum() / mass, (image * y).sum() / mass
    return mass, (mx, my), ((image * (x - mx) ** 2).sum() / mass, (image * (y - my) ** 2).sum() / mass)


def profile_variance(profile) -> np.ndarray:
    """The rgb variance per axis of a sum-of-Gaussians profile ((variance, rgb weight), ...): Σ w v / Σ w."""
    v = np.array([p[0] for p in profile], np.float64)
    w = np.array([p[1] for p in profile], np.float64)
    return (w * v[:, None]).sum(axis=0) / w.sum(axis=0)


def point_irradiance(points, normals, light_position, intensity, attenuation=(1.0, 0.0, 0.0)) -> np.ndarray:
    """E = I · max(N·L, 0) / (c + l·d + q·d²) of a point light at world points with unit normals (N×3)."""
    d = np.asarray(light_position, np.float64) - np.asarray(points, np.float64)
    dist = np.linalg.norm(d, axis=-1)
    cos = np.maximum((np.asarray(normals, np.float64) * d).sum(-1) / dist, 0.0)
    c, lin, q = attenuation
    return intensity * cos / (c + lin * dist + q * dist ** 2)
