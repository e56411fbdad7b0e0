"""Flexible plant: singularly perturbed wheel slip (ε > 0), reducing to the rigid plant at ε = 0.

* :mod:`.model`: the state layout, :class:`FlexibleParams`, the creep forces, the right-hand
  side, energy, the slow-manifold slip and the Frenet rates (docs/models.md, "Flexible model");
* :mod:`.imex`: the IMEX Runge-Kutta step (:func:`step`, :func:`advance`,
  :func:`step_components`);
* :mod:`.plant`: :class:`FlexiblePlant`, the ``plant="flexible"`` of the registry.

Every public name of the three is importable from here.
"""

from . import imex, model, plant
from .imex import *  # noqa: F403
from .model import *  # noqa: F403
from .plant import *  # noqa: F403

__all__ = [*model.__all__, *imex.__all__, *plant.__all__]
