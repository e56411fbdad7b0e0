"""Fixed-step explicit integrators on *component tuples*.

A state is a tuple of components; each component is a Python float (the single-env scalar
fast path) or an ``(N,)`` array (the batched path). The same code serves both, so the two
paths agree to round-off (tested). The right-hand side takes the state as one value,
``f(s, *args)`` (a sequence of components: the stages are lists), and returns its
components' rates as a tuple.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

__all__ = ["rk4", "rk4_substeps"]

Components = tuple[Any, ...]


def rk4(f: Callable[..., Components], s: Sequence[Any], h: float, *args: Any) -> Components:
    """One classical Runge-Kutta step of ``ṡ = f(s, *args)`` (order 4).

    ``hh = 0.5 * h`` is formed once: ``si + 0.5 * h * ki`` evaluates ``(0.5 * h) * ki``
    anyway, so the stages are the same numbers; the stages and the result are built by list
    comprehensions (cheaper than generator expressions on the single env's fast path).
    """
    k1 = f(s, *args)
    hh = 0.5 * h
    k2 = f([si + hh * ki for si, ki in zip(s, k1)], *args)
    k3 = f([si + hh * ki for si, ki in zip(s, k2)], *args)
    k4 = f([si + h * ki for si, ki in zip(s, k3)], *args)
    h6 = h / 6.0
    return tuple(
        [si + h6 * (a + 2.0 * b + 2.0 * c + d) for si, a, b, c, d in zip(s, k1, k2, k3, k4)]
    )


def rk4_substeps(
    f: Callable[..., Components], s: Sequence[Any], dt: float, n_sub: int, *args: Any
) -> Components:
    """``n_sub`` RK4 steps of size ``dt / n_sub`` with the inputs ``args`` held (ZOH)."""
    if n_sub < 1:
        raise ValueError(f"n_sub must be >= 1, got {n_sub}")
    h = dt / n_sub
    out = rk4(f, s, h, *args)
    for _ in range(n_sub - 1):
        out = rk4(f, out, h, *args)
    return out
