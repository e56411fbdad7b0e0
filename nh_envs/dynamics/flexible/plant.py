"""The flexible plant (``plant="flexible"``): the ε-slip model of :mod:`.model` stepped by the
IMEX scheme of :mod:`.imex`, behind the :class:`~nh_envs.dynamics.plant.Plant` contract.

State
    ``(N, 10)`` rows ``(x, y, θ, φR, φL, u, w, ω, ΩR, ΩL)`` (:mod:`.model`).
Input
    Wheel torques ``(N, 2)`` [N m] (saturated by :meth:`Plant.step`) and the disturbance
    ``(N, 2)`` [N, N m], held over ``dt``.
Parameters
    The robot, and the options ``epsilon`` (ε ≥ 0; 0 is the rigid plant), ``grip`` (µ_f or
    None) and ``delta`` (δ [m/s]), collected in :class:`.model.FlexibleParams`.
"""

from __future__ import annotations

import math
from typing import Any, ClassVar

import numpy as np

from ...params import Robot
from ..bounds import StateBounds
from ..inputs import Inputs
from ..plant import (
    NO_EVENTS,
    BatchStep,
    Events,
    Pair,
    Plant,
    Rows,
    ScalarState,
    ScalarStep,
    measured,
)
from .imex import advance, step_components
from .model import (
    OM,
    OML,
    OMR,
    STATE_DIM,
    WLAT,
    FlexibleParams,
    FlexibleState,
    U,
    initial_state,
    slip_velocities,
)

__all__ = ["FlexiblePlant"]


class FlexiblePlant(Plant):
    """The ε-slip plant of :mod:`nh_envs.dynamics.flexible` (IMEX RK4/L-stable, substeps).

    Options: ``epsilon`` (ε ≥ 0; 0 is the rigid plant), ``grip`` (µ_f or None) and ``delta``
    (δ [m/s], 0.01 by default: see :class:`FlexibleParams`).
    """

    name = "flexible"
    state_dim = STATE_DIM
    State = FlexibleState
    options: ClassVar[dict[str, Any]] = {"epsilon": 3e-5, "grip": None, "delta": 0.01}
    # (x, y, θ, φR, φL, u, w, ω, ΩR, ΩL)
    state_kinds = (
        *("position", "position", "angle", "angle", "angle"),
        *("speed", "speed", "yaw_rate", "wheel_speed", "wheel_speed"),
    )

    #: substeps per control period when ``n_substeps`` is None. Two (h = 10 ms at dt = 0.02)
    #: keep the step within 2x the rigid step; against Radau over 10 s the position error is
    #: <= 5.3e-5 m for ε in [1e-4, 1e-2]. The slip is within 5 % wherever |σ| > 1e-6 with 4
    #: substeps; with 2, one sample at ε = 1e-3 where |w| = 2.9e-6 m/s is 10 % off
    #: (``tests/test_flexible.py``).
    default_substeps: ClassVar[int] = 2

    def __init__(self, n_substeps: int | None = None, **options: Any) -> None:
        super().__init__(n_substeps, **options)
        self.params = FlexibleParams(
            epsilon=self.config["epsilon"], grip=self.config["grip"], delta=self.config["delta"]
        )

    def n_substeps(self, robot: Robot) -> int:
        """``fixed_substeps``, or :attr:`default_substeps` (for every robot)."""
        return self.default_substeps if self.fixed_substeps is None else self.fixed_substeps

    def initial_state(
        self, pose: np.ndarray, velocity: np.ndarray, robot: Robot
    ) -> tuple[np.ndarray, Events]:
        return initial_state(pose, velocity, robot), NO_EVENTS

    def _advance(
        self, state: Rows, tau: Rows, disturbance: Rows, robot: Robot, dt: float, n_sub: int
    ) -> BatchStep:
        return advance(state, tau, robot, self.params, dt, n_sub, disturbance), NO_EVENTS

    def observe(self, state: np.ndarray, robot: Robot) -> dict[str, np.ndarray]:
        u, w, om, om_r, om_l = (state[:, k] for k in (U, WLAT, OM, OMR, OML))
        _, s_r, s_l = slip_velocities(u, w, om, om_r, om_l, robot)
        return measured(u, om, om_r, om_l, np.stack([w, s_r, s_l], axis=-1))

    def _advance_scalar(
        self, s: ScalarState, tau: Pair, disturbance: Pair, robot: Robot, dt: float, n_sub: int
    ) -> ScalarStep:
        inputs = Inputs(tau[0], tau[1], disturbance[0], disturbance[1])
        return step_components(s, inputs, robot, self.params, dt, n_sub, math), NO_EVENTS

    def observe_scalar(self, s: tuple[float, ...], robot: Robot) -> tuple[float, ...]:
        u, w, om, om_r, om_l = s[U], s[WLAT], s[OM], s[OMR], s[OML]
        _, s_r, s_l = slip_velocities(u, w, om, om_r, om_l, robot)
        return (u, om, om_r, om_l, w, s_r, s_l)

    def is_valid_scalar(self, s: tuple[float, ...], robot: Robot, bounds: StateBounds) -> bool:
        # abs(nan) <= bound is False: the comparisons also reject NaN and inf
        x, y, th, phr, phl, u, w, om, om_r, om_l = s
        pos, speed, wheel = bounds.position, bounds.speed, bounds.wheel_speed
        return (
            abs(x) <= pos
            and abs(y) <= pos
            and abs(u) <= speed
            and abs(w) <= speed
            and abs(om) <= bounds.yaw_rate
            and abs(om_r) <= wheel
            and abs(om_l) <= wheel
            and math.isfinite(th)
            and math.isfinite(phr)
            and math.isfinite(phl)
        )
