"""What is drawn: meshes, cameras, lights, materials, scenes, loaders and demo scenes."""

from .camera import Camera
from .demos import demo_scene, demo_scene_names
from .lights import DirectionalLight, PointLight, SpotLight
from .loaders import load_mesh, load_scene
from .material import BlinnPhong, Material, Toon
from .mesh import Mesh
from .scene import Scene, SceneObject

__all__ = [
    "BlinnPhong", "Camera", "DirectionalLight", "Material", "Mesh", "PointLight", "Scene", "SceneObject", "SpotLight", "Toon",
    "demo_scene", "demo_scene_names", "load_mesh", "load_scene",
]
