"""The metrics moved to :mod:`nh_envs.evaluation.metrics`; this name re-exports them."""

from __future__ import annotations

from .evaluation.metrics import *  # noqa: F403
from .evaluation.metrics import __all__  # noqa: F401
