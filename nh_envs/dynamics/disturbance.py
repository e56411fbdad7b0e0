"""Seeded, bounded generalised disturbances ``τ_d(t) = (d_v(t), d_ω(t))`` (Fierro & Lewis (1997)'s τ_d).

Input
    time ``t`` [s] (float or ``(N,)`` array).
Output
    ``(d_v, d_ω)``: a force along the heading [N] and a yaw moment [N m], added to
    ``B̄ τ`` in the reduced dynamics (docs/models.md, "Rigid model").
Parameters
    :class:`DisturbanceSpec` (frozen): the kind, the amplitude per channel (which is also the
    bound, ``|d_j(t)| ≤ amplitude_j`` for every kind) and the frequencies.

Kinds
    ``none``       τ_d = 0.
    ``constant``   τ_d = amplitude.
    ``sinusoid``   d_j = A_j sin(ω_j t + φ_j): the Fierro–Lewis line uses
                   ``d_v = 1.0 sin 2t``, ``d_ω = 0.5 cos 3t`` (phase π/2).
    ``noise``      band-limited noise: a sum of K sinusoids with frequencies drawn uniformly
                   in (0, bandwidth] rad/s and random phases, weights w_k ≥ 0 with Σ w_k = 1,
                   so ``|d_j| ≤ A_j`` by the triangle inequality. Drawn per episode from the
                   env's seeded generator.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..validation import boolean, choice, integer, known_keys, pair, positive

__all__ = ["DisturbanceSpec", "Disturbance", "make_disturbance_spec"]

_KINDS = ("none", "constant", "sinusoid", "noise")
#: the bound of every amplitude [N, N m], frequency [rad/s] and phase [rad] of a disturbance
_MAX = 1e6


@dataclass(frozen=True, slots=True)
class DisturbanceSpec:
    """What disturbance to draw; JSON-able through :func:`make_disturbance_spec`."""

    kind: str = "none"
    # bound per channel (d_v [N], d_ω [N m]), in [0, 1e6]
    amplitude: tuple[float, float] = (0.0, 0.0)
    frequency: tuple[float, float] = (1.0, 1.0)  # ω_j of the sinusoid, |ω_j| <= 1e6 [rad/s]
    phase: tuple[float, float] = (0.0, 0.0)  # φ_j of the sinusoid, |φ_j| <= 1e6 [rad]
    bandwidth: float = 5.0  # highest frequency of the noise, in (0, 1e6] [rad/s]
    components: int = 8  # K, sinusoids in the noise, in [1, 1000]
    random_phase: bool = False  # sinusoid: draw φ_j per episode instead of using `phase`

    def __post_init__(self) -> None:
        choice("disturbance kind", self.kind, _KINDS)
        for name in ("amplitude", "frequency", "phase"):
            lo = 0.0 if name == "amplitude" else -_MAX
            value = pair(f"disturbance {name}", getattr(self, name), broadcast=True, lo=lo, hi=_MAX)
            object.__setattr__(self, name, value)
        positive("disturbance bandwidth", self.bandwidth, unit="rad/s", hi=_MAX)
        integer("disturbance components", self.components, lo=1, hi=1000)
        boolean("disturbance random_phase", self.random_phase)

    @property
    def bound(self) -> tuple[float, float]:
        """``sup_t |d_j(t)|`` for every kind."""
        return (0.0, 0.0) if self.kind == "none" else self.amplitude

    def draw(self, rng: np.random.Generator | None) -> Disturbance:
        """A realisation for one episode (only ``noise`` and ``random_phase`` use ``rng``)."""
        a = np.asarray(self.amplitude)
        if self.kind == "none" or not np.any(a):
            return Disturbance(np.zeros((2, 0)), np.zeros((2, 0)), np.zeros((2, 0)), np.zeros(2))
        if self.kind == "constant":
            return Disturbance(np.zeros((2, 0)), np.zeros((2, 0)), np.zeros((2, 0)), a.copy())
        if self.kind == "sinusoid":
            phase = np.asarray(self.phase)
            if self.random_phase:
                phase = _rng(rng).uniform(0.0, 2 * np.pi, size=2)
            return Disturbance(
                a[:, None], np.asarray(self.frequency)[:, None], phase[:, None], np.zeros(2)
            )
        g = _rng(rng)
        k = int(self.components)
        w = g.uniform(0.0, 1.0, size=(2, k))
        w /= w.sum(axis=1, keepdims=True)
        freq = g.uniform(0.0, self.bandwidth, size=(2, k))
        phase = g.uniform(0.0, 2 * np.pi, size=(2, k))
        return Disturbance(a[:, None] * w, freq, phase, np.zeros(2))


def _rng(rng: np.random.Generator | None) -> np.random.Generator:
    if rng is None:
        raise ValueError("this disturbance is random: pass the env's seeded generator")
    return rng


@dataclass(frozen=True)
class Disturbance:
    """One drawn realisation: ``d_j(t) = offset_j + Σ_k A_jk sin(ω_jk t + φ_jk)``."""

    amp: np.ndarray  # (2, K)
    freq: np.ndarray  # (2, K) [rad/s]
    phase: np.ndarray  # (2, K) [rad]
    offset: np.ndarray  # (2,)
    _terms: list[list[tuple[float, float, float]]] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        terms = [
            [(float(a), float(f), float(p)) for a, f, p in zip(*row)]
            for row in zip(self.amp, self.freq, self.phase)
        ]
        object.__setattr__(self, "_terms", terms)

    def __call__(self, t: float) -> tuple[float, float]:
        """``(d_v, d_ω)`` at a scalar time (the single env's fast path)."""
        out = [float(self.offset[0]), float(self.offset[1])]
        for j in (0, 1):
            for a, f, p in self._terms[j]:
                out[j] += a * math.sin(f * t + p)
        return out[0], out[1]


def make_disturbance_spec(
    value: None | str | Mapping[str, Any] | DisturbanceSpec,
) -> DisturbanceSpec:
    """From the env's flat ``disturbance=`` kwarg: ``None``, a kind name, a dict, or a spec."""
    if value is None:
        return DisturbanceSpec()
    if isinstance(value, DisturbanceSpec):
        return value
    if isinstance(value, str):
        return DisturbanceSpec(kind=value)
    if isinstance(value, Mapping):
        return DisturbanceSpec(
            **known_keys("disturbance", value, sorted(DisturbanceSpec.__dataclass_fields__))
        )
    raise TypeError(
        f"disturbance must be None, a kind name, a dict or a DisturbanceSpec, got {value!r}"
    )
