"""``python -m nh_envs.bench.cli`` is ``nh-envs``."""

import sys

from . import main

sys.exit(main())
