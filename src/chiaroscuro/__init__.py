"""chiaroscuro: advanced real-time GPU rendering techniques on WebGPU.

    import chiaroscuro as cs
    scene = cs.demo_scene("demo")
    frame = cs.Renderer(640, 480).render(scene, cs.Camera.look_at((0, 2, 6), (0, 0.5, 0)))
    frame.image().save("out.png")
"""

from . import _runtime_dir  # before wgpu is imported: the Vulkan loader's XDG_RUNTIME_DIR warning  # noqa: F401
from . import math3d
from .errors import CacheWarning, ChiaroscuroError, ChiaroscuroWarning, DeviceError, InputError, OutputError
from .render import TECHNIQUES, Frame, Recipe, Renderer, demo_scene, demo_scene_names
from .scene import (
    BlinnPhong, BumpMap, DistanceMapped, LAFORTUNE_PRESETS, Lafortune, LafortuneLobe, Parallax, Toon, VertexNormal, Camera, DirectionalLight, Material, Mesh, PointLight, Scene, SpotLight, load_mesh, load_scene,
)
# Spatial BRDFs: lobe parameter maps from (and to) image files (scene/lobe_maps.py).
from .scene.lobe_maps import parameter_image, parameter_images, parameter_map_from_image, parameter_map_from_images

from . import techniques  # registers every technique's record (techniques.RECORDS)  # noqa: E402,F401
from .techniques.ambient import AmbientOcclusion  # noqa: E402  (options objects: Recipe(shadows=cs.ShadowMap(...)))
from .techniques.csg import Csg  # noqa: E402
from .techniques.multipass import Accumulation  # noqa: E402
from .techniques.npr import Contours, Edges, Hatching  # noqa: E402
from .techniques.subsurface import Absorption, TextureSpaceDiffusion, Wrap  # noqa: E402
from .techniques.shadows import OcclusionIntervals, PlanarShadows, ShadowMap, ShadowVolumes  # noqa: E402
from . import csg  # image-space CSG trees: cs.csg.box(...) - cs.csg.sphere(...)  # noqa: E402,F401
from .techniques.environment import Environment  # cube maps: scene.environment = cs.Environment(...)  # noqa: E402
from . import batch  # cs.batch(job): frame sequences, sweeps and bakes on Dask distributed  # noqa: E402,F401
from .viewer import Viewer  # the window: cs.Viewer(scene).run() (rendercanvas imported only when a window opens)  # noqa: E402

__version__ = "0.1.0"

__all__ = [
    "Accumulation", "AmbientOcclusion", "Absorption", "Contours", "Csg", "Edges", "Hatching", "TextureSpaceDiffusion", "Wrap", "OcclusionIntervals", "PlanarShadows", "ShadowMap",
    "ShadowVolumes",
    "BlinnPhong", "BumpMap", "DistanceMapped", "LAFORTUNE_PRESETS", "Lafortune", "LafortuneLobe", "Parallax", "Toon", "VertexNormal", "CacheWarning", "Camera", "ChiaroscuroError", "ChiaroscuroWarning", "Environment", "DeviceError", "OutputError", "DirectionalLight", "Frame", "InputError", "Material", "Mesh",
    "PointLight", "Recipe", "Renderer", "Scene", "SpotLight", "TECHNIQUES", "Viewer", "demo_scene", "demo_scene_names",
    "batch", "load_mesh", "load_scene", "math3d",
    "parameter_image", "parameter_images", "parameter_map_from_image", "parameter_map_from_images",
]
