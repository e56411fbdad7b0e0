"""What decides the last bits of a bench run: the CPU, and the SIMD code numpy, MKL and torch
pick on it (run.json's ``numerics``; docs/reproducibility.md).

numpy dispatches its loops (``exp``, ``sin``, ``add`` ...) by the CPU's instruction set, MKL
its sgemm (the agents' linear layers), torch its vectorised kernels; each path rounds
differently in the last bits. So two runs agree bit for bit only with the same CPU features,
the same versions and the same dispatch settings, which this records:

* ``cpu``: the model name and the SIMD flags (``/proc/cpuinfo`` on Linux, else ``platform``);
* ``numpy``: its version, its baseline and dispatched SIMD targets and those enabled here
  (``numpy._core._multiarray_umath``), and the BLAS it was built with;
* ``torch``: its version (``importlib.metadata``: torch is never imported by nh_envs) and its
  ATen CPU capability (``torch.backends.cpu.get_cpu_capability()``), read from the loaded
  module when this process has already imported it (the agents plug-in does), else from a
  subprocess (:data:`TORCH_PROBE`) when torch is installed;
* ``env``: the environment variables that change the dispatch (:data:`DISPATCH_ENV`).
"""

from __future__ import annotations

import importlib
import importlib.metadata as md
import importlib.util
import json
import os
import platform
import subprocess
import sys
from typing import Any

__all__ = [
    "DISPATCH_ENV",
    "SIMD_FLAG_PREFIXES",
    "TORCH_PROBE",
    "numerics",
    "cpu_info",
    "numpy_dispatch",
]

#: environment variables that change which SIMD path numpy, MKL, OpenBLAS or torch runs
DISPATCH_ENV = (
    "ATEN_CPU_CAPABILITY",
    "NPY_DISABLE_CPU_FEATURES",
    "NPY_ENABLE_CPU_FEATURES",
    "MKL_CBWR",
    "MKL_ENABLE_INSTRUCTIONS",
    "MKL_DEBUG_CPU_TYPE",
    "OPENBLAS_CORETYPE",
    "OMP_NUM_THREADS",
    "MKL_NUM_THREADS",
)
#: /proc/cpuinfo flags that name a SIMD extension (the rest do not change a result)
SIMD_FLAG_PREFIXES = ("sse", "ssse", "avx", "fma", "f16c", "amx", "sve", "asimd", "neon")
#: what the torch subprocess prints (one JSON line)
TORCH_PROBE = (
    "import json, torch; print(json.dumps({"
    "'capability': torch.backends.cpu.get_cpu_capability(), "
    "'mkl': torch.backends.mkl.is_available(), 'mkldnn': torch.backends.mkldnn.is_available()}))"
)


def cpu_info() -> dict[str, Any]:
    """The CPU's model name and SIMD flags."""
    model, flags = "", list[str]()
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as fh:
            for line in fh:
                key, _, value = line.partition(":")
                key = key.strip()
                if key == "model name" and not model:
                    model = value.strip()
                elif key in ("flags", "Features") and not flags:
                    flags = value.split()
                if model and flags:
                    break
    except OSError:
        pass
    simd = sorted(f for f in flags if f.startswith(SIMD_FLAG_PREFIXES))
    return {
        "model": model or platform.processor() or platform.machine(),
        "machine": platform.machine(),
        "simd_flags": simd,
        "count": os.cpu_count(),
    }


def numpy_dispatch() -> dict[str, Any]:
    """numpy's version, SIMD targets (baseline, dispatched, enabled here) and BLAS."""
    import numpy as np

    out: dict[str, Any] = {"version": np.__version__}
    try:  # private, but the one place numpy states its dispatch (numpy.show_runtime prints it)
        um = importlib.import_module("numpy._core._multiarray_umath")
    except ImportError:  # numpy < 2
        um = importlib.import_module("numpy.core._multiarray_umath")
    features = getattr(um, "__cpu_features__", {})
    out["baseline"] = list(getattr(um, "__cpu_baseline__", []))
    out["dispatch"] = list(getattr(um, "__cpu_dispatch__", []))
    out["dispatch_enabled"] = [t for t in out["dispatch"] if features.get(t)]
    try:
        blas = np.show_config(mode="dicts")["Build Dependencies"]["blas"]  # type: ignore[func-returns-value]
        out["blas"] = f"{blas.get('name', '')} {blas.get('version', '')}".strip()
    except Exception:  # noqa: BLE001  (numpy's build info is descriptive only)
        out["blas"] = None
    return out


def _torch(probe: bool) -> dict[str, Any] | None:
    try:
        version = md.version("torch")
    except md.PackageNotFoundError:
        return None
    out: dict[str, Any] = {"version": version, "capability": None, "source": None}
    torch = sys.modules.get("torch")  # loaded by a policy plug-in: no import here
    if torch is not None:
        out.update(
            capability=torch.backends.cpu.get_cpu_capability(),
            mkl=bool(torch.backends.mkl.is_available()),
            mkldnn=bool(torch.backends.mkldnn.is_available()),
            source="this process",
        )
    elif probe and importlib.util.find_spec("torch") is not None:
        try:
            proc = subprocess.run(
                [sys.executable, "-c", TORCH_PROBE],
                capture_output=True,
                text=True,
                timeout=120,
                check=True,
            )
            out.update(json.loads(proc.stdout.strip().splitlines()[-1]), source="subprocess")
        except (OSError, subprocess.SubprocessError, ValueError, IndexError):
            out["source"] = "probe failed"
    return out


def numerics(probe_torch: bool = True) -> dict[str, Any]:
    """run.json's ``numerics`` (module docstring); ``probe_torch=False`` skips the torch
    subprocess (the capability is then recorded only if torch is loaded)."""
    return {
        "cpu": cpu_info(),
        "numpy": numpy_dispatch(),
        "torch": _torch(probe_torch),
        "env": {k: os.environ[k] for k in DISPATCH_ENV if k in os.environ},
    }
