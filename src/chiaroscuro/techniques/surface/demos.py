"""The surface-detail demo scenes (no downloaded assets: the height fields are height_fields.py's).

"surface-detail": a grid of flat square tiles, one column per surface slot (plain, normal map, bump map,
parallax with offset limiting, parallax occlusion, distance map) and one row per height field (bricks,
stones, rivets), under a low sun that rakes across the relief.  Every tile has the same albedo texture
(coloured by its height field) so the plain column shows what the texture alone gives.
"bump-environment": the lecture's bump + environment map: spheres under the procedural sky, a plain mirror
beside a bump-mapped mirror and a bump-mapped glass, each reflecting (refracting) about the tilted normal.

A column whose slot no record brings yet (registry.material_slot is None) is left out; the others close up.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ... import math3d
from ...reference import checks
from ...render import registry
from ...render.registry import Card
from ...scene.camera import Camera
from ...scene.demos import Demo
from ...scene.lights import DirectionalLight
from ...scene.material import BumpMap, DistanceMapped, Material, Parallax
from ...scene.mesh import Mesh
from ...scene.scene import Scene
from ..environment.scenes import SUN, sky, sky_environment
from . import height_fields

#: Side of a tile (world units; the tile's uv spans 0..1 once: Mesh.uv_scale = (TILE, TILE)).
TILE = 1.0
#: Gap between tiles.
GAP = 0.18
#: The relief's height (world units): raised for the normal and bump maps, carved for parallax and the distance map.
DEPTH = 0.06
#: Texels per side of each height field.
FIELD_SIZE = 128


@dataclass(frozen=True)
class Field:
    """One row of tiles: a height field and the albedo its low (joint) and high (face) parts get."""

    name: str
    height: np.ndarray
    low: tuple     # sRGB albedo where h = 0 (mortar, sand, the plate's grooves)
    high: tuple    # sRGB albedo where h = 1 (the brick, stone, rivet faces)
    specular: tuple
    shininess: float

    def albedo(self) -> np.ndarray:
        """H×W×3 sRGB: the two colours blended by the height (a soft step, so joints read as joints)."""
        t = np.clip((self.height - 0.2) / 0.5, 0.0, 1.0)[..., None]
        t = t * t * (3.0 - 2.0 * t)
        return (np.asarray(self.low) * (1.0 - t) + np.asarray(self.high) * t).astype(np.float32)


_FIELDS: list = []


def fields() -> tuple:
    """The demo's three fields, generated once per process (stones take a moment)."""
    if not _FIELDS:
        _FIELDS.extend((
            Field("bricks", height_fields.bricks(FIELD_SIZE, rows=4, columns=2, bevel=0.12, seed=3),
                  (0.62, 0.6, 0.56), (0.72, 0.3, 0.2), (0.05, 0.05, 0.05), 12.0),
            Field("stones", height_fields.stones(FIELD_SIZE, cells=9, seed=5),
                  (0.66, 0.58, 0.44), (0.6, 0.6, 0.62), (0.1, 0.1, 0.1), 24.0),
            Field("rivets", height_fields.rivets(FIELD_SIZE, grid=3, seed=7),
                  (0.45, 0.47, 0.5), (0.7, 0.72, 0.75), (0.5, 0.5, 0.5), 48.0),
        ))
    return tuple(_FIELDS)


def depth_over_texel(field_size: int = FIELD_SIZE, depth: float = DEPTH, tile: float = TILE) -> float:
    """DEPTH in texels of a FIELD_SIZE field spread over a TILE (normal_map_from_height's unit)."""
    return depth * field_size / tile


#: The columns, left to right: (card label, what the material gets besides its albedo) per surface slot.
COLUMNS = (
    ("plain", lambda f: {}),
    ("normal map", lambda f: {"normal_map": height_fields.normal_map_from_height(f.height, depth_over_texel())}),
    ("bump map", lambda f: {"surface": BumpMap(f.height, scale=DEPTH)}),
    ("parallax (offset limiting)", lambda f: {"surface": Parallax(f.height, depth=DEPTH, occlusion=False)}),
    ("parallax occlusion", lambda f: {"surface": Parallax(f.height, depth=DEPTH, occlusion=True, min_steps=8, max_steps=32)}),
    ("distance map", lambda f: {"surface": DistanceMapped(f.height, depth=DEPTH, iterations=16, slices=16)}),
)


def tile_centre(column: int, row: int, columns: int = len(COLUMNS)) -> tuple:
    """Tiles lie in y = 0, `columns` of them centred along +x, rows from the back (row 0) to the front."""
    pitch = TILE + GAP
    return ((column - (columns - 1) / 2) * pitch, 0.0, (row - 1) * pitch)


#: The raking sun: from the left and a little behind, 22° above the horizon.
SUN_ELEVATION, SUN_AZIMUTH = 22.0, -60.0


def sun_direction() -> tuple:
    """The direction the sunlight travels (towards the scene)."""
    e, a = np.radians(SUN_ELEVATION), np.radians(SUN_AZIMUTH)
    towards_sun = np.array([np.sin(a) * np.cos(e), np.sin(e), -np.cos(a) * np.cos(e)])
    return tuple(-towards_sun)


def surface_detail_scene() -> Scene:
    scene = Scene(background=(0.05, 0.055, 0.07), ambient=(0.12, 0.12, 0.14))
    tile = Mesh.plane((TILE, TILE), (1, 1), name="tile")
    for row, field in enumerate(fields()):
        albedo = field.albedo()
        shown = [(label, extra(field)) for label, extra in COLUMNS]
        for column, (label, choice) in enumerate(shown):
            material = Material(diffuse=(1, 1, 1), texture=albedo, specular=field.specular, shininess=field.shininess, **choice)
            scene.add(tile, material=material, transform=math3d.translate(tile_centre(column, row, len(shown))),
                      name=f"{field.name}, {label}")
    scene.add_light(DirectionalLight(direction=sun_direction(), color=(1.0, 0.96, 0.88), intensity=1.1))
    scene.camera = Camera.look_at(eye=(0.0, 6.2, 5.9), target=(0.0, -0.1, 0.2), fov_y=40.0, near=0.5, far=30.0)
    return scene


def normal_map_relief(obj):
    """(height field, raised height) a surface-detail tile's normal map was made from (the card's check)."""
    for field in fields():
        if obj.name.startswith(field.name + ","):
            return field.height, DEPTH
    return None


#: The bump + environment spheres: radius, and how many times the height field repeats around (u) and pole to pole (v).
SPHERE_RADIUS, SPHERE_TILES = 0.9, (8, 4)
#: Their bumps' height (world units).
BUMP_HEIGHT = 0.025


def tiled_sphere(name: str) -> Mesh:
    """A uv sphere whose uvs run SPHERE_TILES times over it (the maps repeat), so the bumps stay small."""
    r = Mesh.uv_sphere(SPHERE_RADIUS, 96, 48).render
    return Mesh(r.positions, r.indices, r.normals, r.uvs * np.asarray(SPHERE_TILES, np.float32), name=name)


def bump_environment_scene() -> Scene:
    _, stones, rivets = fields()
    scene = Scene(background=(0.5, 0.6, 0.8), ambient=(0.0, 0.0, 0.0))
    scene.environment = sky_environment()
    scene.add(Mesh.plane((12, 12), (1, 1), name="ground"), material=Material(diffuse=(0.45, 0.42, 0.38), environment_lighting=1.0))
    spheres = (
        ("plain mirror sphere", Material(diffuse=(0, 0, 0), reflectivity=0.95)),
        ("bump-mapped mirror sphere (rivets)", Material(diffuse=(0, 0, 0), reflectivity=0.95,
                                                        surface=BumpMap(rivets.height, scale=BUMP_HEIGHT))),
        ("bump-mapped glass sphere (stones)", Material(diffuse=(0, 0, 0), transmission=0.9, reflectivity=0.08, ior=1.5,
                                                       surface=BumpMap(stones.height, scale=BUMP_HEIGHT))),
    )
    for k, (name, material) in enumerate(spheres):
        scene.add(tiled_sphere(name), material=material, transform=math3d.translate((2.1 * (k - 1), SPHERE_RADIUS, 0.0)), name=name)
    scene.add_light(DirectionalLight(direction=tuple(-SUN), intensity=1.0))
    scene.camera = Camera.look_at((0.0, 2.0, 6.5), (0.0, 0.8, 0.0), fov_y=45.0, near=0.3, far=50.0)
    return scene


DEMOS = (
    Demo("surface-detail", "surface detail side by side: plain, normal map, bump map, parallax (offset limiting), parallax "
                           "occlusion and distance map, each on procedural bricks, stones and rivets under a low sun",
         surface_detail_scene),
    Demo("bump-environment", "bump + environment map: a plain mirror sphere beside a bump-mapped mirror (rivets) and a "
                             "bump-mapped glass (stones), reflecting and refracting the procedural sky about the tilted normal",
         bump_environment_scene),
)




CARDS = (
    Card("surface-detail", "Surface detail: normal, bump, parallax, POM, distance map", "surface-detail", ("blinn-phong",),
         "Columns left to right: plain (albedo only), tangent-space normal map, bump map, parallax with offset limiting, "
         "parallax occlusion (8–32 steps), distance map (16 sphere-tracing steps); rows: procedural bricks, stones, rivets "
         f"{DEPTH:g} deep on 1×1 tiles, lit by a sun {SUN_ELEVATION:g}° high.",
         check=checks.relief_normals(normal_map_relief)),
    Card("bump-environment", "Bump + environment map", "bump-environment", ("blinn-phong", "environment"),
         "The environment slot reflects (refracts) about the bump map's tilted normal: a plain mirror sphere, a mirror "
         "with rivets and a glass with stones under the procedural sky.",
         check=checks.combined(checks.environment(sky), checks.relief_normals())),
)
