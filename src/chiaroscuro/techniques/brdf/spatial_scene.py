"""The spatial-BRDF demo (McAllister's SBRDF; the lecture's implementation slide): one Lafortune material whose
lobes vary across the surface, loaded from PNG files the demo writes (so it exercises the image loaders).

The maps (MAP_SIZE², procedural): painted regions — a disc and two stripes of blue-paint-like lobes (a blunt
glossy isotropic lobe, a little off-specular (Cn < |Ct|), and a broad back-scattering one, the grey
version of the Cornell blue-paint fit's first lobe) over a blue ρd — on a brushed-metal field whose lobes are anisotropic along u
(sharp along t, broad along b: the highlight is a streak across the brushing).  Drawn on a plate and on a
uv sphere (u round the sphere: brushed in circles), under a point light whose highlight on the plate
falls across the disc's edge, so it visibly changes shape at the boundary.

Files written to <cache>/spatial-brdf/ (CHIAROSCURO_CACHE, bake/cache.py; a temporary folder if that is not
writable): diffuse.png (sRGB ρd), lobe1_albedo.png (sRGB ρs factor), lobe1_parameters.png (RGBA over the
default ranges), lobe2_c.png + lobe2_n.png (C as RGB, n as 16-bit grey).
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

from ... import math3d
from ...reference.spatial_brdf import SPATIAL_LAFORTUNE
from ...render.registry import Card
from ...scene.camera import Camera
from ...scene.demos import Demo
from ...scene.lafortune import Lafortune, LafortuneLobe
from ...scene.lights import DirectionalLight, PointLight
from ...scene.lobe_maps import (parameter_image, parameter_images, parameter_map_from_image,
                                parameter_map_from_images)
from ...scene.material import Material
from ...scene.mesh import Mesh
from ...scene.scene import Scene

MAP_SIZE = 256
#: (Ct, Cn, Cb, n) per region and lobe, on the 8-bit grid of the default image ranges (steps 0.01 and 1).
PAINT_LOBES = ((-1.0, 0.95, -1.0, 40.0), (0.87, 0.80, 0.87, 20.0))
BRUSHED_LOBES = ((-1.0, 1.0, -0.2, 120.0), (-1.0, 1.0, -0.6, 12.0))
#: sRGB colours: ρd and lobe 1's albedo factor per region.
PAINT_DIFFUSE, BRUSHED_DIFFUSE = (0.60, 0.66, 0.86), (0.10, 0.10, 0.11)
PAINT_SHEEN, BRUSHED_SHEEN = (0.85, 0.85, 0.85), (1.0, 0.92, 0.80)
#: The lobes' uniform albedos ρs (the maps' factors multiply them).
LOBE_ALBEDOS = ((1.0, 1.0, 1.0), (0.35, 0.35, 0.35))


def painted() -> np.ndarray:
    """MAP_SIZE² bool: where the paint is (row 0 = v = 1): a disc left of centre and two stripes along v."""
    centres = (np.arange(MAP_SIZE) + 0.5) / MAP_SIZE
    u, v = np.meshgrid(centres, 1.0 - centres, indexing="xy")
    disc = (u - 0.34) ** 2 + (v - 0.62) ** 2 < 0.17 ** 2
    stripes = (np.abs(u - 0.78) < 0.05) | (np.abs(u - 0.92) < 0.025)
    return disc | stripes


def _by_region(paint, in_paint, in_metal) -> np.ndarray:
    return np.where(paint[..., None], np.asarray(in_paint, np.float64), np.asarray(in_metal, np.float64))


def maps() -> dict:
    """The demo's maps as arrays: diffuse and lobe 1 albedo (sRGB floats in [0, 1]), each lobe's parameters."""
    paint = painted()
    return {
        "diffuse": _by_region(paint, PAINT_DIFFUSE, BRUSHED_DIFFUSE),
        "lobe1_albedo": _by_region(paint, PAINT_SHEEN, BRUSHED_SHEEN),
        "lobe1_parameters": _by_region(paint, PAINT_LOBES[0], BRUSHED_LOBES[0]),
        "lobe2_parameters": _by_region(paint, PAINT_LOBES[1], BRUSHED_LOBES[1]),
    }


def write_map_files(folder: Path | None = None) -> Path:
    """The maps as PNG files in `folder` (default: the demo's cache folder, or a temporary one where that cannot
    be written); returns the folder."""
    if folder is None:
        from ...bake.cache import cache_dir

        try:
            return write_map_files(cache_dir() / "spatial-brdf")
        except OSError:
            return write_map_files(Path(tempfile.mkdtemp(prefix="chiaroscuro-spatial-brdf-")))
    from PIL import Image

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    m = maps()
    for name in ("diffuse", "lobe1_albedo"):
        Image.fromarray(np.round(m[name] * 255.0).astype(np.uint8), "RGB").save(folder / f"{name}.png")
    parameter_image(m["lobe1_parameters"]).save(folder / "lobe1_parameters.png")
    c_image, n_image = parameter_images(m["lobe2_parameters"])
    c_image.save(folder / "lobe2_c.png")
    n_image.save(folder / "lobe2_n.png")
    return folder


def spatial_material(folder: Path) -> Material:
    """The demo's material, every map read from the files in `folder`."""
    first = LafortuneLobe(albedo=LOBE_ALBEDOS[0], albedo_texture=folder / "lobe1_albedo.png",
                          parameter_texture=parameter_map_from_image(folder / "lobe1_parameters.png"))
    second = LafortuneLobe(albedo=LOBE_ALBEDOS[1],
                           parameter_texture=parameter_map_from_images(folder / "lobe2_c.png", folder / "lobe2_n.png"))
    return Material(diffuse=(1.0, 1.0, 1.0), texture=folder / "diffuse.png",
                    brdf=Lafortune(lobes=(first, second), name="painted and brushed"))


#: The point light over the plate: its highlight seen from the camera falls across the disc's right edge.
LAMP = PointLight(position=(0.9, 1.6, 0.0), color=(1.0, 0.97, 0.92), intensity=3.0, attenuation=(1.0, 0.0, 0.08))


def spatial_brdf_scene() -> Scene:
    material = spatial_material(write_map_files())
    scene = Scene(background=(0.03, 0.035, 0.05), ambient=(0.05, 0.05, 0.06))
    scene.add(Mesh.plane((3.0, 3.0), (1, 1), name="plate"), material=material, name="painted and brushed plate")
    scene.add(Mesh.uv_sphere(0.55, 96, 48, name="sphere"), material=material,
              transform=math3d.translate((0.9, 0.55, -1.0)), name="painted and brushed sphere")
    scene.add_light(LAMP)
    scene.add_light(DirectionalLight(direction=(-0.6, -1.0, -0.3), color=(0.55, 0.6, 0.7), intensity=0.6))
    scene.camera = Camera.look_at(eye=(-2.4, 2.2, 0.15), target=(0.3, 0.0, 0.0), fov_y=45.0, near=0.3, far=20.0)
    return scene


DEMOS = (
    Demo("spatial-brdf", "a spatially varying Lafortune BRDF loaded from PNG maps: blue-paint-like regions (a disc, "
                         "stripes) on brushed metal anisotropic along u, on a plate and a sphere; the point light's "
                         "highlight changes shape across the paint's edge", spatial_brdf_scene),
)

CARDS = (
    Card("spatial-brdf", "Spatial BRDF: painted and brushed regions", "spatial-brdf", ("blinn-phong",),
         "McAllister's SBRDF: per texel ρd, per lobe an albedo factor and (Ct, Cn, Cb, n), read from PNG files. "
         "The disc and stripes carry isotropic paint lobes, the rest brushed-metal lobes anisotropic along u: the "
         "lamp's round highlight on the paint turns into a streak across the brushing at the disc's edge.",
         check=SPATIAL_LAFORTUNE),
)
