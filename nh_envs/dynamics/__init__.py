"""Pure, batched plant dynamics (rigid, flexible ε-slip, pymunk) and the plant registry."""

from .plant import PLANTS, Plant, RigidPlant, make_plant, register_plant

__all__ = ["PLANTS", "Plant", "RigidPlant", "make_plant", "register_plant"]
