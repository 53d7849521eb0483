"""What is drawn: meshes, cameras, lights, materials, scenes, loaders and the demo scenes' builders
(looked up by name in render.registry: cs.demo_scene)."""

from .camera import Camera
from .lights import DirectionalLight, PointLight, SpotLight
from .loaders import load_mesh, load_scene
from .lafortune import LAFORTUNE_PRESETS, Lafortune, LafortuneLobe
from .material import BlinnPhong, BumpMap, DistanceMapped, Material, Parallax, Toon, VertexNormal
from .mesh import Mesh
from .scene import Scene, SceneObject

__all__ = [
    "BlinnPhong", "BumpMap", "DistanceMapped", "LAFORTUNE_PRESETS", "Lafortune", "LafortuneLobe", "Parallax", "VertexNormal", "Camera", "DirectionalLight", "Material", "Mesh", "PointLight", "Scene", "SceneObject", "SpotLight", "Toon",
    "load_mesh", "load_scene",
]
