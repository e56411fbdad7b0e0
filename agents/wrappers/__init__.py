"""What an agent's env is wrapped in: residual actions, observation features, the SB3 adapter.

* :mod:`agents.wrappers.residual`: ``ResidualWrapper``, a baseline's torque plus a bounded
  learned correction
* :mod:`agents.wrappers.features`: ``FeatureWrapper``, the leaky error integral and the nominal
  feed-forward torque appended to the observation
* :mod:`agents.wrappers.vec_env`: ``NativeVecEnv``, nh-envs' batched vector env as an SB3
  ``VecEnv`` (imports stable-baselines3)
"""
