"""Scenes: objects (mesh + material + 4×4 transform), lights, background, ambient light.

A Scene counts its changes: `structure_version` moves when objects are added
or removed (the recorded draw bundles depend on it), `version` on any change
(uniforms are re-uploaded only then).  Techniques cache their prepared data
on (scene identity, version).
"""

from __future__ import annotations

import itertools
import weakref

import numpy as np

from ..errors import InputError
from .frozen import frozen
from .lights import MAX_LIGHTS, DirectionalLight, Light, PointLight, SpotLight
from .material import TEXTURE_FIELDS, Material, check_surface
from .mesh import Mesh

_scene_ids = itertools.count(1)


def _rgb(value, what) -> tuple:
    try:
        arr = np.asarray(value, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        arr = np.array([])
    if arr.shape != (3,) or not np.all(np.isfinite(arr)) or np.any(arr < 0):
        raise InputError(f"{what} must be three non-negative numbers (r, g, b), got {value!r}")
    return tuple(float(x) for x in arr)


TRANSFORM_HINT = ("an object's transform is read-only (edits in place would not reach the next render); assign a new "
                  "matrix instead, e.g. obj.transform = chiaroscuro.math3d.translate((1, 0, 0)) @ obj.transform")
VELOCITY_HINT = "an object's velocity is read-only; assign a new one instead, e.g. obj.velocity = (1, 0, 0)"


def check_surfaces(mesh, csg, material, name: str):
    """check_surface for a mesh, or for every primitive of a CSG tree with the material it is shaded with (its
    own, else the object's): the shading pass draws the primitives, never the stand-in box."""
    if csg is None:
        check_surface(mesh, material, name)
    else:
        for primitive in csg.primitives:
            check_surface(primitive.mesh, primitive.material or material, f"{name} ({primitive.label})")


def _matrix(value) -> np.ndarray:
    try:
        m = np.eye(4) if value is None else np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        m = np.zeros(0)
    if m.shape != (4, 4) or not np.all(np.isfinite(m)):
        raise InputError("an object's transform must be a finite 4x4 matrix")
    if abs(np.linalg.det(m[:3, :3])) < 1e-12:
        raise InputError("an object's transform must be invertible (its 3x3 part has determinant 0)")
    return frozen(m, TRANSFORM_HINT)


class WeakScene:
    """A class attribute holding its Scene weakly: what a scene (or a cache keyed weakly on it) owns must
    not keep that scene alive, or a dropped scene and its GPU objects are never freed (issue #8)."""

    def __set_name__(self, owner, name):
        self.slot = f"_weak_{name}"

    def __get__(self, obj, objtype=None):
        if obj is None:
            return self
        return obj.__dict__[self.slot]()

    def __set__(self, obj, scene):
        obj.__dict__[self.slot] = weakref.ref(scene)


class SceneObject:
    """One drawable: a mesh with a material, placed by a 4×4 model matrix."""

    _scene = WeakScene()  # the scene owns its objects, not the other way round

    def __init__(self, scene: "Scene", mesh, material: Material, transform, name: str, object_id: int):
        self._scene = scene
        self.mesh = mesh
        self._material = material
        self._transform = _matrix(transform)
        self.name = name
        self.object_id = object_id
        #: The CSG tree when this object is one (techniques/csg); `mesh` is then a box over its bounds.
        self._csg = None

    def _changed(self, structure: bool = False):
        scene = self._scene  # None once the scene is gone: nothing left to re-upload
        if scene is not None:
            scene._touch(structure=structure)

    @property
    def csg(self):
        return self._csg

    @csg.setter
    def csg(self, node):
        if not getattr(node, "is_csg_node", False):
            raise InputError(f"an object's csg must be a CSG node (chiaroscuro.csg), got {type(node).__name__}")
        check_surfaces(node.stand_in_mesh(), node, self._material, self.name)
        self._csg = node
        self.mesh = node.stand_in_mesh()
        self._changed(structure=True)

    @property
    def transform(self) -> np.ndarray:
        """4×4 model matrix, read-only: assign a new one (the setter bumps the scene's version)."""
        return self._transform

    @transform.setter
    def transform(self, value):
        mirrored = self.mirrored
        self._transform = _matrix(value)
        # Mirroring flips which winding faces the viewer: the recorded draws' pipelines change (object_state).
        self._changed(structure=self.mirrored != mirrored)

    @property
    def mirrored(self) -> bool:
        """Whether the transform mirrors (a negative determinant): the mesh's triangles wind the other way."""
        return bool(np.linalg.det(self._transform[:3, :3]) < 0.0)

    @property
    def material(self) -> Material:
        return self._material

    @material.setter
    def material(self, value: Material):
        if not isinstance(value, Material):
            raise InputError("an object's material must be a chiaroscuro Material")
        check_surfaces(self.mesh, self._csg, value, self.name)
        structural = any(getattr(value, name) is not getattr(self._material, name) for name in TEXTURE_FIELDS) \
            or value.two_sided != self._material.two_sided
        self._material = value
        self._changed(structure=structural)

    @property
    def velocity(self) -> np.ndarray:
        """World units per second; motion blur (techniques/multipass, Recipe.shutter) translates the object by
        velocity × t during the shutter.  Zero by default."""
        return getattr(self, "_velocity", _NO_VELOCITY)

    @velocity.setter
    def velocity(self, value):
        try:
            v = np.asarray(value, dtype=np.float64)
        except (TypeError, ValueError):
            v = np.zeros(0)
        if v.shape != (3,) or not np.all(np.isfinite(v)):
            raise InputError(f"an object's velocity must be 3 finite numbers (world units per second), got {value!r}")
        self._velocity = frozen(v, VELOCITY_HINT)
        self._changed()

    def __repr__(self):
        return f"SceneObject({self.name!r}, {self.mesh!r})"


_NO_VELOCITY = frozen(np.zeros(3), VELOCITY_HINT)


class Scene:
    def __init__(self, background=(0.05, 0.05, 0.08), ambient=(0.1, 0.1, 0.1), name: str = "scene"):
        self.uid = next(_scene_ids)
        self.name = name
        self.objects: list[SceneObject] = []
        self.lights: list[Light] = []
        self._background = _rgb(background, "the scene's background")
        self._ambient = _rgb(ambient, "the scene's ambient light")
        self.version = 0
        self.structure_version = 0
        #: A suggested view (demo scenes set one; the CLI frames the bounds otherwise).
        self.camera = None
        #: A chiaroscuro.Environment cube map (techniques/environment): the background and what mirrors,
        #: glass and environment-lit materials see; None for the flat background colour.
        self.environment = None

    def _touch(self, structure: bool = False):
        self.version += 1
        if structure:
            self.structure_version += 1

    @property
    def background(self):
        return self._background

    @background.setter
    def background(self, value):
        self._background = _rgb(value, "the scene's background")
        self._touch()

    @property
    def ambient(self):
        return self._ambient

    @ambient.setter
    def ambient(self, value):
        self._ambient = _rgb(value, "the scene's ambient light")
        self._touch()

    def add(self, item, material: Material | None = None, transform=None, name: str | None = None):
        """Add a Mesh, a trimesh (anything with vertices and faces) or a CSG node; return its SceneObject."""
        mesh = item
        csg = item if getattr(item, "is_csg_node", False) else None
        if csg is not None:
            mesh = csg.stand_in_mesh()
        elif not isinstance(mesh, Mesh):
            if hasattr(item, "vertices") and hasattr(item, "faces"):
                mesh = Mesh.from_trimesh(item)
            else:
                raise InputError(f"Scene.add needs a chiaroscuro Mesh, got {type(item).__name__}")
        material = material or Material()
        if not isinstance(material, Material):
            raise InputError("material must be a chiaroscuro Material")
        check_surfaces(mesh, csg, material, name or getattr(mesh, "name", None) or f"object{len(self.objects)}")
        obj = SceneObject(self, mesh, material, transform, name or getattr(mesh, "name", None) or f"object{len(self.objects)}", len(self.objects))
        obj._csg = csg
        self.objects.append(obj)
        self._touch(structure=True)
        return obj

    def remove(self, obj: SceneObject):
        if not isinstance(obj, SceneObject) or not any(o is obj for o in self.objects):
            raise InputError(f"remove needs one of this scene's objects (what scene.add returned), got {type(obj).__name__}")
        self.objects.remove(obj)
        for i, o in enumerate(self.objects):
            o.object_id = i
        self._touch(structure=True)

    def add_light(self, light: Light) -> Light:
        if not isinstance(light, (PointLight, DirectionalLight, SpotLight)):
            raise InputError("add_light needs a PointLight, DirectionalLight or SpotLight")
        if len(self.lights) >= MAX_LIGHTS:
            raise InputError(f"a scene can hold at most {MAX_LIGHTS} lights")
        self.lights.append(light)
        self._touch()
        return light

    def set_light(self, index: int, light: Light):
        if isinstance(index, bool) or not isinstance(index, (int, np.integer)) or not 0 <= index < len(self.lights):
            raise InputError(f"set_light needs the index of one of the scene's {len(self.lights)} lights, got {index!r}")
        if not isinstance(light, (PointLight, DirectionalLight, SpotLight)):
            raise InputError(f"set_light needs a PointLight, DirectionalLight or SpotLight, got {type(light).__name__}")
        self.lights[index] = light
        self._touch()

    @property
    def triangle_count(self) -> int:
        return sum(o.csg.triangle_count if o.csg is not None else len(o.mesh.faces) for o in self.objects)

    def bounds(self, objects=None) -> np.ndarray:
        """2×3 world-space bounding box of every object, or of the objects of the indices `objects` (with the
        surface a distance map carves below it)."""
        lo, hi = self.object_boxes(objects)
        if not len(lo):
            return np.zeros((2, 3))
        return np.array([lo.min(0), hi.max(0)])

    def object_boxes(self, objects=None, shutter: float = 0.0) -> tuple:
        """(lo, hi), N×3 each: the world box of every object (or of the indices `objects`), as `bounds` takes
        them, all at once (a light's map asks for every caster's at each redraw); with `shutter` > 0 each box is
        swept over the shutter (motion blur's sub-frames draw an object moved by velocity × t, 0 ≤ t ≤ shutter)."""
        chosen = self.objects if objects is None else [self.objects[i] for i in objects]
        if not chosen:
            return np.zeros((0, 3)), np.zeros((0, 3))
        boxes = np.array([o.mesh.bounds for o in chosen], np.float64)  # N×2×3
        reach = np.array([o.material.surface.reach or 0.0 for o in chosen], np.float64)  # carved below the mesh
        boxes = boxes + reach[:, None, None] * np.array([[-1.0], [1.0]])
        corner = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)])  # 8 corners: which end
        corners = np.concatenate([boxes[:, corner, np.arange(3)], np.ones((len(chosen), 8, 1))], axis=2)
        world = np.einsum("nij,nkj->nki", np.array([o.transform for o in chosen], np.float64), corners)
        world = world[..., :3] / world[..., 3:]
        lo, hi = world.min(axis=1), world.max(axis=1)
        if shutter > 0.0:
            moved = np.array([o.velocity for o in chosen], np.float64) * shutter
            lo, hi = np.minimum(lo, lo + moved), np.maximum(hi, hi + moved)
        return lo, hi

    def __repr__(self):
        return f"Scene({self.name!r}, {len(self.objects)} objects, {len(self.lights)} lights, {self.triangle_count} triangles)"
