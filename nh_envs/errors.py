"""The exception types every layer of nh-envs shares, and the unknown-keyword message.

:class:`NotApplicableError` is raised by a policy factory's ``build(env)`` when the policy
cannot run that env (its task, plant or observation); the evaluator reports such an episode
as ``"not_applicable"`` instead of an error. ``baselines.base.NotApplicableError`` subclasses it.

:func:`unexpected_kwargs` builds the ``TypeError`` of an unknown keyword argument: it carries
Python's own phrase, ``got an unexpected keyword argument 'NAME'`` (what ``def f(**named)``
raises, and what tools such as TorchRL's ``GymEnv`` match on to drop a kwarg they tried), then
every unknown name and the valid ones.
"""

from __future__ import annotations

from collections.abc import Iterable

__all__ = ["NotApplicableError", "UNEXPECTED_KWARG", "unexpected_kwargs"]

#: Python's phrase for an unknown keyword argument (``def f(**named)`` raises it)
UNEXPECTED_KWARG = "got an unexpected keyword argument"


class NotApplicableError(ValueError):
    """The policy cannot run this scenario (its task, plant or observation)."""


def unexpected_kwargs(
    owner: str, unknown: Iterable[object], valid: str, what: str = "key"
) -> TypeError:
    """``TypeError("{owner} got an unexpected keyword argument 'first'; unknown {what}(s)
    [...]; {valid}")``: ``unknown`` in the order they were passed (the first is named in
    Python's phrase), ``valid`` the rest of the message (which names it takes)."""
    names = [str(k) for k in unknown]
    if not names:
        raise ValueError("unexpected_kwargs needs at least one unknown name")
    return TypeError(
        f"{owner} {UNEXPECTED_KWARG} '{names[0]}'; unknown {what}(s) {sorted(names)}; {valid}"
    )
