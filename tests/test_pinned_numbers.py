"""Pinned leaderboard numbers: the refactors of nh-envs change no number.

Each row is one episode of the default suite (the scenario's first seed) with its metrics as the
pre-refactor code (commit b59c6e9, the first release) computed them through the same
``evaluate`` path that ``make bench`` runs. A change that moves any of them changes the
leaderboard: it must be its own commit that says why, and update this table with the
command's new output.

The table was computed on one CPU; these runs may run on another, whose SIMD paths round the
last bits differently (docs/reproducibility.md). So each row is compared within a tolerance
that the CPU cannot exceed and a change of the code does (see ``_REL_TOL``).
"""

from __future__ import annotations

import math

import pytest

import nh_envs  # noqa: F401
from nh_envs.bench import evaluate
from nh_envs.bench.suites import get_suite

PINNED: dict[tuple[str, str], dict[str, float]] = {
    ("disturbance_sine", "dong_xu_adaptive"): {
        "rmse_pos": 0.028873970479527358,
        "rmse_pos_ss": 0.019523142702665523,
        "max_pos": 0.0618923690994765,
        "rmse_heading": 0.020944715335410258,
        "effort": 0.0905177108631957,
        "torque_rate": 0.02586242641705065,
        "peak_slip": 0.0,
    },
    ("fierro_line", "backstepping"): {
        "rmse_pos": 0.3566337770970984,
        "rmse_pos_ss": 0.004799170559213838,
        "max_pos": 0.07013804384389691,
        "rmse_heading": 0.5386459390469498,
        "effort": 12.947279917241097,
        "torque_rate": 1.9981038416998225,
        "peak_slip": 0.0,
    },
    ("fierro_vertical", "backstepping"): {
        "rmse_pos": 0.3917853434780385,
        "rmse_pos_ss": 5.198061351682026e-07,
        "max_pos": 0.09490721023948863,
        "rmse_heading": 0.5449564365396544,
        "effort": 12.401789184057215,
        "torque_rate": 2.7141604655191407,
        "peak_slip": 0.0,
    },
    ("flex_eps1e-3", "backstepping"): {
        "rmse_pos": 0.010758388182659475,
        "rmse_pos_ss": 0.001510308868972984,
        "max_pos": 0.0020472044364474,
        "rmse_heading": 0.0038488183008877266,
        "effort": 0.46412066543674746,
        "torque_rate": 0.15899341153451488,
        "peak_slip": 0.002272934282317856,
    },
    ("lang_ekf", "ekf_kanayama"): {
        "rmse_pos": 0.0025920534736964328,
        "rmse_pos_ss": 0.0018259316891313117,
        "max_pos": 0.005418613708887921,
        "rmse_heading": 0.003925159281333134,
        "effort": 2.299915100254295,
        "torque_rate": 2.2572692804564882,
        "peak_slip": 0.0,
    },
    ("lemniscate", "kinematic_pi"): {
        "rmse_pos": 0.002975706480051293,
        "rmse_pos_ss": 0.00012358130788924965,
        "max_pos": 0.001545903769717046,
        "rmse_heading": 0.003519818787295173,
        "effort": 0.12646261675303794,
        "torque_rate": 0.05725098435083169,
        "peak_slip": 0.0,
    },
    ("noise_lemniscate", "kinematic_pvt"): {
        "rmse_pos": 0.026339065852667303,
        "rmse_pos_ss": 0.029114216140940747,
        "max_pos": 0.041397227771320766,
        "rmse_heading": 0.025218066496790034,
        "effort": 0.07760141069020658,
        "torque_rate": 0.08388277857036024,
        "peak_slip": 0.0,
    },
    # the shipped ppo_parking is the median of 5 training seeds since 2026-12-22 (seed 3; it
    # settles 1.28 m short of the target, as 3 of the 5 seeds do; docs/results.md)
    ("parking", "ppo_parking"): {
        "rmse_pos": 1.2627282230761308,
        "rmse_pos_ss": 1.2761755902836476,
        "max_pos": 1.276186018106767,
        "rmse_heading": 0.013634685143151892,
        "effort": 0.036949361533867096,
        "torque_rate": 0.04944201062801864,
        "peak_slip": 0.0,
    },
    ("path_lemniscate", "slip_frenet"): {
        "rmse_pos": 0.02770399884143777,
        "rmse_pos_ss": 0.026948845517014545,
        "max_pos": 0.06272077808563914,
        "rmse_heading": 0.06265552603672717,
        "effort": 0.04970268231768354,
        "torque_rate": 0.027456402145743044,
        "peak_slip": 0.0,
    },
    ("payload_lemniscate", "kinematic_pi"): {
        "rmse_pos": 0.003663112334382642,
        "rmse_pos_ss": 0.00018319309399150258,
        "max_pos": 0.0018226436931049407,
        "rmse_heading": 0.003633369760546847,
        "effort": 0.25804379059666366,
        "torque_rate": 0.07521788456225169,
        "peak_slip": 0.0,
    },
    # issue 11: the pymunk lateral impulse acts along the mid-substep axle (rmse_pos_ss was 3.9455e-4 m, now 3.9490e-4 m)
    ("pymunk_circle", "backstepping"): {
        "rmse_pos": 0.0064249413260246135,
        "rmse_pos_ss": 0.00039489532458127124,
        "max_pos": 0.0022846784948235997,
        "rmse_heading": 0.011866059597505257,
        "effort": 0.1455259785954334,
        "torque_rate": 0.09725616927224913,
        "peak_slip": 0.0,
    },
}

_SUITE = {s.name: s for s in get_suite("default")}

#: relative tolerance of a pinned metric, by the arithmetic that produced it.
#: - "baseline": float64 numpy through the controller, plant and metrics. IEEE +, -, *, /, sqrt
#:   round the same on every CPU; what may differ is a libm ulp (glibc picks FMA or non-FMA
#:   variants of sin, exp ... by CPU) amplified by the closed loop over the episode. Measured:
#:   every baseline row is bit-identical on an AVX-512 machine (where the table was made), on
#:   an AVX2-only AMD EPYC, and there with numpy's X86_V3 loops disabled
#:   (NPY_DISABLE_CPU_FEATURES=X86_V3). 1e-9 allows a 1e-16 ulp a growth of 1e7 over the
#:   horizon; a change of any formula moves these metrics by far more than 1e-9.
#: - "agent": float32 torch (MKL sgemm) through the network every step. Its actions differ by
#:   a few float32 ulps across CPUs and BLAS paths (3.6e-7 at most, tests/test_safe_agents.py);
#:   the parking episode is a contracting stabilisation, so they move its metrics by 2.5e-8
#:   relative (AVX2 EPYC vs the AVX-512 table) and 8.8e-8 (there with MKL_CBWR=COMPATIBLE).
#:   1e-6 keeps a margin of 10 over the worst measured and stays 4 orders below what a changed
#:   weight or normalisation does. Long or chaotic agent episodes are not pinned here: their
#:   last bits grow to percent (docs/reproducibility.md).
_REL_TOL = {"baseline": 1e-9, "agent": 1e-6}
_AGENTS = {"ppo_parking"}


@pytest.mark.parametrize(
    ("scenario", "policy"), sorted(PINNED), ids=[f"{s}/{p}" for s, p in sorted(PINNED)]
)
def test_leaderboard_numbers_are_pinned(scenario: str, policy: str) -> None:
    sc = _SUITE[scenario]
    res = evaluate(policy, sc.env_id, sc.env_kwargs, episodes=1, seed=int(sc.seeds[0]))
    (ep,) = res.episodes
    assert ep.status == "ok", ep.reason
    for key, want in PINNED[(scenario, policy)].items():
        got = ep.metrics[key]
        rel = _REL_TOL["agent" if policy in _AGENTS else "baseline"]
        assert math.isclose(got, want, rel_tol=rel, abs_tol=1e-15), (key, got, want)
