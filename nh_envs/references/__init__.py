"""References: trajectories (flat outputs with analytic derivatives), paths, target poses.

docs/models.md, section "References". A trajectory reference is a smooth flat output
``p(t) = (x_r(t), y_r(t))`` of the unicycle: every curve only supplies the position and its
time derivatives up to the 4th order, and the generic :func:`flat_output_sample` turns them
into the reference pose, velocities and their derivatives. Modules:

- :mod:`.sample`: :class:`RefSample` and :func:`flat_output_sample` (the flat-output map);
- :mod:`.base`: :class:`Reference` (with :meth:`Reference.feasibility`) and
  :class:`CurveReference`;
- :mod:`.curves`: ``circle``, ``line``, ``vertical_line`` (Fierro & Lewis (1997), §5.1),
  ``sine``;
- :mod:`.lemniscates`: ``lemniscate`` (of Gerono) and ``figure_eight`` (lemniscate of
  Bernoulli, optionally stretched);
- :mod:`.spline`: ``random_spline`` (closed, seeded, periodic quintic B-spline, C⁴);
- :mod:`.targets`: :class:`TargetPose`, the constant pose of the parking task;
- :mod:`.feasibility`: :class:`Feasibility` and :func:`check_feasible` (can the rigid model
  follow a reference exactly within the robot's torque limit, with the torques of
  :func:`nh_envs.dynamics.rigid.inverse_dynamics`);
- :mod:`.registry`: :data:`REFERENCES` and :func:`make_reference` (built-ins by name);
- :mod:`.paths`: :class:`Path`, the arclength re-parameterisation of a curve for path
  following (curvature ``κ(s)``, projection, signed lateral distance), and :func:`make_path`.

Each built-in has validated parameters and a seeded random variant (``Circle.random(seed)``).
"""

from __future__ import annotations

from .base import CurveReference, Reference
from .curves import Circle, Line, Sine, VerticalLine
from .feasibility import Feasibility, check_feasible
from .lemniscates import FigureEight, Lemniscate
from .paths import Path, PathProjection, PathSample, make_path
from .registry import REFERENCES, make_reference
from .sample import RefSample, flat_output_sample
from .spline import RandomSpline, bspline_basis_matrix
from .targets import TargetPose

__all__ = [
    "RefSample",
    "flat_output_sample",
    "Feasibility",
    "Reference",
    "CurveReference",
    "Circle",
    "Line",
    "Lemniscate",
    "FigureEight",
    "Sine",
    "RandomSpline",
    "VerticalLine",
    "TargetPose",
    "REFERENCES",
    "make_reference",
    "check_feasible",
    "PathSample",
    "PathProjection",
    "Path",
    "make_path",
    "bspline_basis_matrix",
]
