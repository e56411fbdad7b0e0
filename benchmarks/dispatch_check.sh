#!/usr/bin/env bash
# Run one bench twice, under this machine's native SIMD dispatch and under the generic paths of
# torch, MKL and numpy, and compare the two with `nh-envs compare` (docs/reproducibility.md).
#
#   benchmarks/dispatch_check.sh [OUT] [-- extra nh-envs bench arguments]
#   benchmarks/dispatch_check.sh results-dispatch                        # make bench's run, twice
#   benchmarks/dispatch_check.sh /tmp/dc -- --suite smoke --no-plots     # a minute or two
#
# Writes OUT/native and OUT/generic (each a full bench output with its run.json `numerics`)
# and OUT/compare.txt; exits with nh-envs compare's status (0: within tolerance, 1: not).
# NH_ENVS (default .venv/bin/nh-envs) is the command to run, PY (default .venv/bin/python) its
# Python.
set -euo pipefail

OUT=${1:-results-dispatch}
shift || true
[[ ${1:-} == "--" ]] && shift
BENCH_ARGS=("$@")
[[ ${#BENCH_ARGS[@]} -eq 0 ]] && BENCH_ARGS=(--suite test --policies all)
NH_ENVS=${NH_ENVS:-.venv/bin/nh-envs}
PY=${PY:-.venv/bin/python}

# the generic dispatch: torch's ATen kernels without AVX2/AVX-512, MKL's CPU-independent code
# path, and (where numpy dispatches X86_V3 on this CPU) numpy's AVX2/FMA3 loops off
GENERIC=(ATEN_CPU_CAPABILITY=default MKL_CBWR=COMPATIBLE)
if "$PY" - <<'EOF_PY' 2>/dev/null; then GENERIC+=(NPY_DISABLE_CPU_FEATURES=X86_V3); fi
import sys
from nh_envs.bench.numerics import numpy_dispatch
sys.exit(0 if "X86_V3" in numpy_dispatch()["dispatch_enabled"] else 1)
EOF_PY

mkdir -p "$OUT"
echo "== native dispatch -> $OUT/native" >&2
"$NH_ENVS" bench "${BENCH_ARGS[@]}" --out "$OUT/native" --overwrite
echo "== ${GENERIC[*]} -> $OUT/generic" >&2
env "${GENERIC[@]}" "$NH_ENVS" bench "${BENCH_ARGS[@]}" --out "$OUT/generic" --overwrite
status=0
"$NH_ENVS" compare "$OUT/generic" "$OUT/native" | tee "$OUT/compare.txt" || status=$?
exit "$status"
