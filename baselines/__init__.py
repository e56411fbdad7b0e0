"""The classical controllers of the four source papers, as SB3-compatible policies.

Importing this package imports every controller module, which registers itself in
:data:`baselines.base.BASELINES` through :func:`~baselines.base.register_baseline`.
"""

from .base import BASELINES, Baseline, NotApplicableError, make_baseline, register_baseline

# controller modules register themselves on import (one line each, below)
# isort: split
from . import backstepping, kanayama, nn_backstepping, stabilization  # noqa: F401, I001  (001, 002)
from . import dong_xu, ekf_kanayama, slip_frenet  # noqa: F401, E402  (000, 002, 003)

__all__ = ["BASELINES", "Baseline", "NotApplicableError", "make_baseline", "register_baseline"]
