"""The exception types every layer of nh-envs shares.

:class:`NotApplicableError` is raised by a policy factory's ``build(env)`` when the policy
cannot run that env (its task, plant or observation); the evaluator reports such an episode
as ``"not_applicable"`` instead of an error. ``baselines.base.NotApplicableError`` subclasses it.
"""

from __future__ import annotations

__all__ = ["NotApplicableError"]


class NotApplicableError(ValueError):
    """The policy cannot run this scenario (its task, plant or observation)."""
