"""Pure, batched plant dynamics (rigid, flexible ε-slip, pymunk) and the plant registry."""

from .inputs import Inputs
from .plant import PLANTS, Plant, RigidPlant, make_plant, register_plant

__all__ = ["Inputs", "PLANTS", "Plant", "RigidPlant", "make_plant", "register_plant"]
