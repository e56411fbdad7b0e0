# Residual PPO correcting backstepping (agents.residual.ResidualWrapper, correction <= 0.3 τ_max)
# under payload, geometry and slip randomization. The shipped agent `residual_backstepping`.
algo: ppo
timesteps: 300000
n_envs: 8
vec_env: dummy  # the residual wrapper runs per env; the shipped agent was trained so
# a second run with scale 0.1 (log_std_init -1.0) was worse where it matters (low grip 12 mm vs
# 6.4 mm) and not better where backstepping is exact (nominal spline 3.9 mm vs 3.6 mm).
residual: {baseline: backstepping, scale: 0.3}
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
    payload: [1.0, 1.6]            # a payload the nominal model does not know
    wheel_radius: [0.88, 1.12]
    half_track: [0.88, 1.12]
    viscous_friction: [0.0, 0.02]
    coulomb_friction: [0.0, 0.12]
    plant: [rigid, flexible]
    epsilon: [1.0e-4, 1.0e-2]      # slip
    grip: [0.3, 1.0]
    disturbance: [0.0, 1.0]
hyperparams:
  n_steps: 256
  batch_size: 256
  n_epochs: 10
  learning_rate: lin_3e-4
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch: [128, 128]
    log_std_init: -1.5             # start close to the baseline (σ ≈ 0.22 of the 0.3 scale)
normalize: {enabled: true, norm_obs: true, norm_reward: true}
eval:
  freq: 100000
  episodes: 4
  scenarios:
    heldout: {}
    spline_nominal: {randomize: null, reference: random_spline, seed: 3}
    payload_lemniscate: {randomize: null, reference: lemniscate, scale: 1.5, period: 30.0, mismatch: {mass: 1.5, inertia: 1.5}}
    flex_lowgrip: {randomize: null, reference: lemniscate, scale: 1.5, period: 15.0, plant: flexible, epsilon: 1.0e-2, grip: 0.3}
  baselines: [backstepping]
checkpoint_freq: 100000
