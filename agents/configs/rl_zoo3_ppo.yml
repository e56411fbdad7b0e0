# PPO hyperparameters for nh-envs in rl-zoo3's format (rl-zoo3 is not a dependency of nh-envs):
#
#   pip install rl-zoo3
#   python -m rl_zoo3.train --algo ppo --env nh_envs/Tracking-v0 --gym-packages nh_envs \
#       -conf agents/configs/rl_zoo3_ppo.yml
#
# The values are those of agents/configs/ppo_tracking.yaml and ppo_parking.yaml (the shipped
# agents' configs, trained with `nh-envs train`), written the way rl-zoo3 reads them. rl-zoo3
# runs its own loop (DummyVecEnv of Monitor-wrapped envs, its own evaluation), so its numbers
# are not the cards' numbers. Parking's potential-based shaping is agents.envs.DistanceShaping
# as an env wrapper (needs the `rl` extra of nh-envs, which rl-zoo3 needs anyway).
nh_envs/Tracking-v0:
  n_envs: 8
  n_timesteps: !!float 4e5
  policy: 'MlpPolicy'
  normalize: true
  n_steps: 256
  batch_size: 256
  n_epochs: 10
  learning_rate: lin_3e-4
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs: "dict(net_arch=[128, 128], log_std_init=-0.5)"
  env_kwargs:
    reference: random_spline
    duration: 20.0
    randomize:
      reference: [random_spline, circle, lemniscate, figure_eight]
      speed: [0.2, 0.7]
      radius: [0.8, 2.0]
      scale: [1.0, 2.0]
      extent: [2.0, 3.5]
      init_position: [0.0, 0.3]
      init_heading: [0.0, 0.3]
      payload: [0.9, 1.6]
      wheel_radius: [0.88, 1.12]
      half_track: [0.88, 1.12]
      viscous_friction: [0.0, 0.02]
      coulomb_friction: [0.0, 0.12]
      plant: [rigid, flexible]
      epsilon: [1.0e-4, 1.0e-2]
      grip: [0.3, 1.0]
      disturbance: [0.0, 1.0]

nh_envs/Parking-v0:
  n_envs: 8
  n_timesteps: !!float 4e5
  policy: 'MlpPolicy'
  normalize: true
  n_steps: 256
  batch_size: 256
  n_epochs: 10
  learning_rate: lin_3e-4
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs: "dict(net_arch=[128, 128], log_std_init=-0.5)"
  env_wrapper:
    - agents.envs.DistanceShaping:
        k: 20.0
        gamma: 0.99
  env_kwargs:
    duration: 20.0
    randomize:
      payload: [0.9, 1.6]
      wheel_radius: [0.9, 1.1]
      half_track: [0.9, 1.1]
      viscous_friction: [0.0, 0.02]
      coulomb_friction: [0.0, 0.05]
