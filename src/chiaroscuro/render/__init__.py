"""The frame: Renderer, Recipe, Frame and the forward shading core."""

from . import registry
from .frame import Frame
from .recipe import TECHNIQUES, Options, Recipe, recipe_from_techniques
from .registry import Technique, demo_scene, demo_scene_names
from .renderer import Renderer

__all__ = ["Frame", "Options", "Recipe", "Renderer", "TECHNIQUES", "Technique", "demo_scene", "demo_scene_names",
           "recipe_from_techniques", "registry"]
