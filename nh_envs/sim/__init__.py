"""The simulator's internals, shared by the single env and the vector env.

- :mod:`.kwargs`: the env's kwargs listed once (:data:`~.kwargs.ENV_KWARG_SPECS`);
- :mod:`.config`: the env's kwargs, parsed and validated into a frozen :class:`EnvConfig`;
- :mod:`.tasks`: tracking, path following and parking (errors, reward, termination);
- :mod:`.randomization`: ``randomize=``, the per-episode domain randomisation;
- :mod:`.episode`: what a reset draws (robot, reference, start, disturbance);
- :mod:`.measurement`: the measurement layout (``info["measurement"]``);
- :mod:`.step`: the one step core (:class:`~.step.EpisodeState`,
  :class:`~.step.EpisodeConstants`, actuation, noise, observation, reward, termination).
- :mod:`.autoreset`: Gymnasium's autoreset modes and vector-info layout (the vector env's).

The public faces stay at the :mod:`nh_envs` root (:mod:`nh_envs.env`, :mod:`nh_envs.vector`).
"""
