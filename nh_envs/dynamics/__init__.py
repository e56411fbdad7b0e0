"""Pure, batched plant dynamics (rigid, flexible ε-slip, pymunk) and the plant registry."""

from .inputs import Inputs, WheelPair
from .plant import PLANTS, Plant, RigidPlant, make_plant, register_plant

__all__ = ["Inputs", "WheelPair", "PLANTS", "Plant", "RigidPlant", "make_plant", "register_plant"]
