# PPO on randomized tracking (the base config agents/configs/ppo_tracking.yaml at 200k steps):
# a grid over the learning rate times 2 random draws of the entropy coefficient and the GAE
# lambda, on 3 seeds = 18 trials; ASHA stops the worse half at 50k and 100k steps. On a cluster:
#   nh-envs sweep agents/configs/sweeps/ppo_tracking_lr.yaml --address auto --out runs/sweeps/lr
name: ppo_tracking_lr
base: ppo_tracking
env: nh_envs/Tracking-v0
overrides:
  timesteps: 200000
  eval.freq: 25000
  eval.baselines: []
search:
  hyperparams.learning_rate: {grid: [lin_1e-4, lin_3e-4, lin_1e-3]}
  hyperparams.ent_coef: {loguniform: [1.0e-5, 1.0e-2]}
  hyperparams.gae_lambda: {uniform: [0.9, 0.98]}
samples: 2
sample_seed: 0
seeds: [0, 1, 2]
metric: heldout/rmse_pos_ss
mode: min
asha: {grace_period: 50000, reduction_factor: 2}
cpus_per_trial: 1
