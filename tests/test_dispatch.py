"""The committed fixtures hold under a lowered SIMD dispatch (docs/reproducibility.md).

A CI machine shows only its own SIMD path. This test reruns the agent-fixture checks (the
shipped agents' actions, the pinned agent row of the leaderboard) in a subprocess whose torch,
MKL and numpy dispatch is lowered to the generic paths, so a test that asserts bits of one CPU
fails here too, on any machine:

* ``ATEN_CPU_CAPABILITY=default``: torch's own vectorised kernels (tanh, elementwise) without
  AVX2 / AVX-512;
* ``MKL_CBWR=COMPATIBLE``: MKL's sgemm (the network's linear layers) on its CPU-independent
  code path, which rounds differently from its AVX2 / AVX-512 paths;
* ``NPY_DISABLE_CPU_FEATURES=X86_V3`` (when numpy dispatches an X86_V3 path on this CPU):
  numpy's AVX2 / FMA3 loops off.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("torch")
pytest.importorskip("stable_baselines3")

ROOT = Path(__file__).resolve().parents[1]

#: the checks against committed fixtures that depend on float32 network outputs
FIXTURE_TESTS = (
    "tests/test_safe_agents.py::test_shipped_agents_are_safe_and_act_as_before_the_export",
    "tests/test_pinned_numbers.py::test_leaderboard_numbers_are_pinned[parking/ppo_parking]",
)

#: what the subprocess reports of its dispatch before it runs the tests
_PROBE = """
import json, sys
import torch
from nh_envs.bench.numerics import numpy_dispatch
json.dump({"aten": torch.backends.cpu.get_cpu_capability(),
           "x86_v3": "X86_V3" in numpy_dispatch()["dispatch_enabled"]}, sys.stdout)
print()
import pytest
sys.exit(pytest.main(["-q", "-p", "no:cacheprovider", *sys.argv[1:]]))
"""


def lowered_dispatch_env() -> dict[str, str]:
    """The environment of the lowered dispatch: this one, with the three settings above (the
    numpy one only where numpy can disable X86_V3: it refuses features it does not dispatch)."""
    from nh_envs.bench.numerics import numpy_dispatch

    env = dict(os.environ, ATEN_CPU_CAPABILITY="default", MKL_CBWR="COMPATIBLE")
    if "X86_V3" in numpy_dispatch()["dispatch_enabled"]:
        env["NPY_DISABLE_CPU_FEATURES"] = "X86_V3"
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    env.setdefault("SDL_VIDEODRIVER", "dummy")
    return env


def test_agent_fixtures_hold_under_the_generic_dispatch():
    env = lowered_dispatch_env()
    proc = subprocess.run(
        [sys.executable, "-c", _PROBE, *FIXTURE_TESTS],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    first, _, rest = proc.stdout.partition("\n")
    probe = json.loads(first)
    assert probe["aten"] == "DEFAULT", probe  # the setting took effect
    if "NPY_DISABLE_CPU_FEATURES" in env:
        assert not probe["x86_v3"], probe
    assert proc.returncode == 0, rest[-4000:] + proc.stderr[-2000:]
    assert f"{len(FIXTURE_TESTS)} passed" in rest, rest[-2000:]
