"""The reference of the batched vector env, sampled once per control step and looked up.

In the batched mode (:mod:`nh_envs.vector`) every robot tracks the same time-indexed
reference and is observed at the times ``t = k dt``, ``k = 0 .. max_steps``. A
:class:`TabulatedReference` samples the reference once at all those times, with the
reference's own numpy formula on the array ``arange(max_steps + 1) * dt``, and the vector env's
step looks the rows ``k`` of that table up instead of evaluating the formula on the ``(N,)``
array ``k * dt`` again (a few dozen numpy calls per step; at a small N their overhead is most
of the reference's cost). The numbers are the same: the table's times are the step's times bit
for bit (the same product), and the built-in references are element-wise formulas whose
numpy value at one time does not depend on the other elements of the array
(tests/test_vector_speedpath.py checks every family).

Only :meth:`sample` at times the env has :meth:`bound <TabulatedReference.bind>` (the very
array object of the step's snapshot) is looked up; any other call, and every ``position``, is
the reference's own.
"""

from __future__ import annotations

import math
from types import ModuleType
from typing import Any

import numpy as np

from .base import Reference
from .sample import RefSample

__all__ = ["TabulatedReference", "MAX_TABLE_STEPS", "tabulable"]

#: the longest episode (in control steps) whose reference is tabulated (8 floats a step)
MAX_TABLE_STEPS = 200_000


def tabulable(reference: Any, max_steps: int) -> bool:
    """Whether :class:`TabulatedReference` serves ``reference``: a built-in reference (an
    element-wise formula, see the module docstring) over at most :data:`MAX_TABLE_STEPS`."""
    return (
        isinstance(reference, Reference)
        and type(reference).__module__.startswith("nh_envs.references.")
        and 0 <= max_steps <= MAX_TABLE_STEPS
    )


class TabulatedReference:
    """``reference`` with its samples at ``t = k dt``, ``k = 0 .. max_steps``, in a table.

    Everything but :meth:`sample` at the bound times is the wrapped reference's own.
    """

    __slots__ = ("reference", "_table", "_t", "_k")

    def __init__(self, reference: Reference, dt: float, max_steps: int) -> None:
        self.reference = reference
        t = np.arange(max_steps + 1, dtype=np.int64) * dt  # as the env's ``k * dt``
        s = reference.sample(t, np)
        fields = (s.x, s.y, s.theta, s.v, s.omega, s.dv, s.domega, s.ddomega)
        table = np.empty((len(fields), t.size))
        for j, f in enumerate(fields):
            table[j] = f
        self._table = table
        self._t: np.ndarray | None = None
        self._k: np.ndarray | None = None

    def bind(self, t: np.ndarray, k: np.ndarray) -> None:
        """The next :meth:`sample` of the array object ``t`` (= ``k * dt``) is looked up."""
        self._t, self._k = t, k

    def sample(self, t: Any, m: ModuleType = math) -> RefSample:
        if t is self._t and m is np and self._k is not None:
            try:
                rows = self._table.take(self._k, axis=1)
            except IndexError:  # beyond the table (not reached by the env's steps)
                return self.reference.sample(t, m)
            return RefSample(*rows)
        return self.reference.sample(t, m)

    def position(self, t: Any, m: ModuleType = math) -> tuple[Any, Any]:
        return self.reference.position(t, m)

    def __getattr__(self, name: str) -> Any:
        return getattr(self.reference, name)
