"""nh-envs: Gymnasium environments for torque-driven nonholonomic wheeled robots.

``import nh_envs`` registers every id (``nh_envs/Tracking-v0`` ...). It imports numpy and
gymnasium only: never torch, stable-baselines3 or pymunk.
"""

from types import ModuleType

from . import compat as _compat
from .params import PRESETS, RobotParams, get_robot
from .registration import ENV_IDS, register_all

register_all()
_compat.install()  # the old import paths (nh_envs.config ...) for one release


def __getattr__(name: str) -> ModuleType:
    return _compat.moved_attribute(name)


__version__ = "0.1.0"

__all__ = ["ENV_IDS", "PRESETS", "RobotParams", "get_robot", "__version__"]
