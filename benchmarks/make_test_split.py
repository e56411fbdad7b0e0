"""Generate the test split, ``nh_envs/bench/suite_data/test.json``, from the dev split once.

    python benchmarks/make_test_split.py            # writes the file (refuses to overwrite)
    python benchmarks/make_test_split.py --check    # exit 1 if the committed file differs

The test split (docs/benchmarks.md, "Splits") has every group and family of the dev split
(``get_suite("dev")``, the default suite) with new instances, drawn ONCE here with the fixed
seed :data:`SEED` and committed; nothing is ever chosen on it. Per dev row:

* every shape or perturbation parameter with a single dev value ``p`` (radius, speed, scale,
  period, path speed, grip, a start pose coordinate, disturbance amplitudes and frequencies,
  friction, noise levels) is drawn uniformly in ``[0.8 p, 1.2 p]``; a mismatch factor ``f``
  (true = nominal × f) keeps its direction and draws its deviation: ``1 + (f − 1) U(0.8, 1.2)``;
* the ε sweep (dev: 1e-4, 1e-3, 1e-2) draws three new ε log-uniformly in the dev range
  [1e-4, 1e-2], one in each third of it (in decades), with and without low grip separately;
* random splines get new shape seeds (9101, 9102; dev 9001, 9002);
* a draw closer than 2 % to the dev value is drawn again, so no test value equals a dev one;
* the evaluation seeds are new: 2000, 2001 (dev 1000-1002); the rows whose episode does not
  depend on the seed (a fixed start, no noise: the Fierro & Lewis and Dong & Xu rows) get one
  seed, 2000. Two seeds per row (dev: three) keep ``make bench`` (every training seed of every
  agent, ×5) within its 15-minute budget on 2 cores: the training seeds multiply the runs;
* the pymunk rows are the pymunk twins of their rigid test rows (same kwargs and seeds), so
  the sim-to-sim pairs stay pairs; ``parking_obstacles`` keeps its room (its clearance is
  checked on 3000 starts) and gets new seeds.

The durations are the dev ones (20 s; the papers' presets theirs).
"""

from __future__ import annotations

import argparse
import copy
import json
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "nh_envs" / "bench" / "suite_data" / "test.json"
#: the one seed of every draw
SEED = 20261219
#: the evaluation seeds of the test split (dev uses 1000-1999)
TEST_SEEDS = (2000, 2001)
#: a single-valued dev parameter p is drawn in [(1 − SPREAD) p, (1 + SPREAD) p]
SPREAD = 0.2
#: a draw this close to its dev value (relative) is drawn again
MIN_CHANGE = 0.02
#: random-spline shape seeds of the test split (dev: 9001, 9002)
SPLINE_SEEDS = {9001: 9101, 9002: 9102}
#: the ε range of the dev sweep
EPS_RANGE = (1e-4, 1e-2)
#: rows whose episode does not depend on the evaluation seed: one seed
DETERMINISTIC = {"dong_xu_circle", "fierro_line", "fierro_vertical", "fierro_parking"}
#: numeric kwargs drawn around their dev value
SCALED = {"radius", "speed", "scale", "period", "grip", "path_speed", "x0"}
#: preset defaults (nh_envs/registration.py) that the test rows draw explicitly
PRESET_DRAWS: dict[str, dict[str, Any]] = {
    "dong_xu_circle": {"initial_pose": [3.0, 0.0, 0.5]},  # θ0 − π/2 drawn (Dong & Xu: 0.5)
    "fierro_line": {"start": [1.0, 2.0]},
    "fierro_vertical": {"initial_pose": [2.0, 2.0, 0.0]},
    "fierro_parking": {"initial_pose": [-1.0, 1.0, 0.0]},
    "lang_ekf": {"mismatch": {"wheel_radius": 0.9, "half_track": 1.1}},
    "slip_lemniscate": {"scale": 2.5},
    "slip_lemniscate_eps0": {"scale": 2.5},
    "slip_lemniscate_eps1e-2": {"scale": 2.5},
}


class Draw:
    """The seeded draws (module docstring)."""

    def __init__(self, seed: int) -> None:
        self.rng = np.random.default_rng(seed)

    def around(self, p: float) -> float:
        if p == 0.0:
            return 0.0
        while True:
            v = p * self.rng.uniform(1 - SPREAD, 1 + SPREAD)
            if abs(v / p - 1) >= MIN_CHANGE:
                return float(f"{v:.4g}")

    def factor(self, f: float) -> float:
        if f == 1.0:
            return 1.0
        return float(f"{1 + self.around(f - 1):.4g}")

    def eps_sweep(self) -> list[float]:
        lo, hi = (math.log10(e) for e in EPS_RANGE)
        edges = np.linspace(lo, hi, 4)
        out = []
        for a, b in zip(edges[:-1], edges[1:]):
            while True:
                e = 10 ** self.rng.uniform(a, b)
                if all(abs(math.log10(e) - d) > 0.05 for d in (-4, -3, -2)):
                    out.append(float(f"{e:.2g}"))
                    break
        return out


def _value(draw: Draw, key: str, v: Any) -> Any:
    if isinstance(v, bool):
        return v
    if isinstance(v, (int, float)):
        return draw.around(float(v))
    if isinstance(v, (list, tuple)):
        return [_value(draw, key, x) for x in v]
    return v


def _perturb(draw: Draw, kw: dict[str, Any]) -> dict[str, Any]:
    out = copy.deepcopy(kw)
    for k in sorted(out):
        v = out[k]
        if k in SCALED:
            out[k] = _value(draw, k, v)
        elif k == "mismatch":
            out[k] = {m: draw.factor(float(f)) for m, f in sorted(v.items())}
        elif k == "disturbance":
            out[k] = {
                d: (_value(draw, d, x) if d in ("amplitude", "frequency") else x)
                for d, x in sorted(v.items())
            }
        elif k in ("friction", "noise"):
            out[k] = {d: _value(draw, d, x) for d, x in sorted(v.items())}
        elif k in ("initial_pose", "start"):
            out[k] = [_value(draw, k, x) for x in v]
        elif k == "epsilon" and v not in (0, 0.0, None):
            out[k] = draw.around(float(v))
    return out


def _plain(x: Any) -> Any:
    if isinstance(x, dict):
        return {k: _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    if isinstance(x, float) and x.is_integer() and abs(x) < 1e6:
        return x
    return x


def build_rows() -> list[dict[str, Any]]:
    """The test rows (module docstring), in dev order."""
    import nh_envs  # noqa: F401
    from nh_envs.bench.suites import get_suite

    dev = get_suite("dev")
    draw = Draw(SEED)
    sweeps = {"": draw.eps_sweep(), "_lowgrip": draw.eps_sweep()}
    rows: list[dict[str, Any]] = []
    by_dev: dict[str, dict[str, Any]] = {}
    for sc in dev:
        if sc.group == "pymunk":
            continue
        kw = {**PRESET_DRAWS.get(sc.name, {}), **dict(sc.env_kwargs)}
        if sc.name == "dong_xu_circle":
            new = _perturb(draw, kw)
            new["initial_pose"][2] = float(f"{new['initial_pose'][2] + math.pi / 2:.6g}")
        else:
            new = _perturb(draw, kw)
        name = sc.name
        if kw.get("reference") == "random_spline":
            new["seed"] = SPLINE_SEEDS[int(kw["seed"])]
            name = f"spline_{new['seed']}"
        if sc.name.startswith("flex_eps"):
            tag = "_lowgrip" if sc.name.endswith("_lowgrip") else ""
            k = ("1e-4", "1e-3", "1e-2").index(sc.name[len("flex_eps") :].removesuffix(tag))
            new["epsilon"] = sweeps[tag][k]
            name = f"flex_eps{new['epsilon']:.1e}{tag}"
        elif "epsilon" in new and new["epsilon"] and sc.name != "slip_lemniscate":
            name = sc.name.replace("eps1e-2", f"eps{new['epsilon']:.1e}")
        if "grip" in new and sc.group == "actuation":
            name = name.replace("grip0.3", f"grip{new['grip']:.2f}")
        seeds = [TEST_SEEDS[0]] if sc.name in DETERMINISTIC else list(TEST_SEEDS)
        row = {
            "name": name,
            "env_id": sc.env_id,
            "env_kwargs": _plain(new),
            "seeds": seeds,
            "group": sc.group,
            "description": f"test instance of dev row {sc.name}: {sc.description}",
        }
        rows.append(row)
        by_dev[sc.name] = row
    for sc in dev:
        if sc.group != "pymunk":
            continue
        twin = by_dev.get(sc.name.removeprefix("pymunk_"))
        if twin is not None:
            rows.append(
                {
                    "name": f"pymunk_{twin['name']}",
                    "env_id": twin["env_id"],
                    "env_kwargs": {**twin["env_kwargs"], "plant": "pymunk"},
                    "seeds": list(twin["seeds"]),
                    "group": "pymunk",
                    "description": f"{twin['description']}; pymunk plant (sim-to-sim)",
                }
            )
        else:
            rows.append(
                {
                    "name": sc.name,
                    "env_id": sc.env_id,
                    "env_kwargs": dict(sc.env_kwargs),
                    "seeds": list(TEST_SEEDS),
                    "group": sc.group,
                    "description": f"test seeds of dev row {sc.name}: {sc.description}",
                }
            )
    return rows


def render(rows: list[dict[str, Any]]) -> str:
    """The suite file's text: JSON (like default.json), so no extra is needed to read it."""
    doc = {
        "description": (
            'The test split of nh-envs (docs/benchmarks.md, "The protocol"): generated ONCE by '
            f"benchmarks/make_test_split.py (seed {SEED}) from the dev split. Nothing is ever "
            "chosen on it. Do not edit by hand."
        ),
        "scenarios": rows,
    }
    return json.dumps(doc, indent=2, ensure_ascii=False) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="compare with the committed file")
    ap.add_argument("--overwrite", action="store_true")
    a = ap.parse_args(argv)
    text = render(build_rows())
    if a.check:
        same = OUT.is_file() and OUT.read_text(encoding="utf-8") == text
        print("test split: up to date" if same else f"test split: {OUT} differs")
        return 0 if same else 1
    if OUT.exists() and not a.overwrite:
        print(f"error: {OUT} exists (the test split is drawn once); --overwrite", file=sys.stderr)
        return 2
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(text, encoding="utf-8")
    print(OUT)
    return 0


if __name__ == "__main__":
    sys.exit(main())
