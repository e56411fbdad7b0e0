"""The classical controllers of the four source papers, as SB3-compatible policies.

Importing this package imports every controller module, which registers itself in
:data:`baselines.base.BASELINES` through :func:`~baselines.base.register_baseline`.
"""

from .base import BASELINES, Baseline, NotApplicableError, make_baseline, register_baseline

# controller modules register themselves on import, in this order: Fierro & Lewis (1997)
# (kanayama, backstepping, nn_backstepping, stabilization), Lang (2013) (wheel_pi, ekf_kanayama),
# Dong & Xu (2001) (dong_xu), LAJD (2021) (slip_frenet), then the nonlinear MPCs (nmpc)
# isort: split
from . import kanayama, wheel_pi, backstepping, nn_backstepping, stabilization  # noqa: F401, I001
from . import dong_xu, ekf_kanayama, slip_frenet  # noqa: F401, E402
from . import nmpc  # noqa: F401, E402  (nonlinear MPC; CasADi is imported when one is built)
from . import tuned  # noqa: F401, E402  (the <name>_tuned baselines of baselines/tuned/*.json)

__all__ = ["BASELINES", "Baseline", "NotApplicableError", "make_baseline", "register_baseline"]
