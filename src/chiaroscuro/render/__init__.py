"""The frame: Renderer, Recipe, Frame and the forward shading core."""

from .frame import Frame
from .recipe import TECHNIQUES, Recipe, recipe_from_techniques
from .renderer import Renderer

__all__ = ["Frame", "Recipe", "Renderer", "TECHNIQUES", "recipe_from_techniques"]
