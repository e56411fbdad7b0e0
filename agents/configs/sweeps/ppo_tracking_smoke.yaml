# A smoke sweep (tests/test_sweep.py; about a minute on 2 cores): 2 learning rates x 2 seeds of
# PPO on a short circle, 2048 env steps each, ASHA at 1024 steps. Not a real search: the runs
# are far too short to learn; see ppo_tracking_lr.yaml for one.
name: ppo_tracking_smoke
base: ppo_tracking
env: nh_envs/Tracking-v0
overrides:
  timesteps: 2048
  n_envs: 2
  env_kwargs: {reference: circle, radius: 1.0, speed: 0.4, duration: 4.0}
  hyperparams.n_steps: 256
  hyperparams.batch_size: 128
  hyperparams.n_epochs: 2
  hyperparams.policy_kwargs: {net_arch: [32, 32], log_std_init: -0.5}
  eval: {freq: 1024, episodes: 1, scenarios: {heldout: {}}, baselines: []}
  checkpoint_freq: 0
search:
  hyperparams.learning_rate: {grid: [3.0e-4, 1.0e-3]}
seeds: [0, 1]
metric: heldout/rmse_pos_ss
mode: min
asha: {grace_period: 1024, reduction_factor: 2}
cpus_per_trial: 1
