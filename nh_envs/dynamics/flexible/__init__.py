"""Flexible plant: singularly perturbed wheel slip (ε > 0), reducing to the rigid plant at ε = 0.

* :mod:`.model`: the state layout, :class:`FlexibleParams`, the creep forces, the right-hand
  side, energy, the slow-manifold slip and the Frenet rates (docs/models.md, "Flexible model");
* :mod:`.imex`: the IMEX Runge-Kutta step (:func:`step`, :func:`step_components`);
* :mod:`.plant`: :class:`FlexiblePlant`, the ``plant="flexible"`` of the registry.

Every public name of the three is importable from here.
"""

from .imex import advance, step, step_components
from .model import (
    D0,
    G0,
    OM,
    OML,
    OMR,
    PHL,
    PHR,
    STATE_DIM,
    TH,
    WLAT,
    FlexibleParams,
    U,
    X,
    Y,
    contact_dissipation,
    contact_forces,
    derivatives,
    frenet_rates,
    grip_factors,
    initial_state,
    kinetic_energy,
    massless_wheel_speeds,
    power_balance,
    rhs,
    slip_velocities,
    slow_manifold_slip,
    wheel_centre_speeds,
)
from .plant import FlexiblePlant

__all__ = [
    "STATE_DIM",
    "X",
    "Y",
    "TH",
    "PHR",
    "PHL",
    "U",
    "WLAT",
    "OM",
    "OMR",
    "OML",
    "D0",
    "G0",
    "FlexibleParams",
    "wheel_centre_speeds",
    "slip_velocities",
    "grip_factors",
    "contact_forces",
    "massless_wheel_speeds",
    "derivatives",
    "rhs",
    "kinetic_energy",
    "power_balance",
    "contact_dissipation",
    "slow_manifold_slip",
    "frenet_rates",
    "initial_state",
    "step_components",
    "advance",
    "step",
    "FlexiblePlant",
]
