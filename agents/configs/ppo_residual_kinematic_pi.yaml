# Residual PPO correcting kinematic_pi (agents.residual.ResidualWrapper: correction
# <= 0.1 τ_max behind an error gate and a dead zone; the baseline's action and the tracking
# features in the observation; the policy mean's output layer zero at the start) under
# payload, geometry, friction, slip and disturbance randomization. The shipped agent
# `residual_kinematic_pi` (median of 3 seeds). 1 M steps (seed 0, 7.8 CPU-min) ended where
# 150 k did (lemniscate 0.127 mm, payload 0.187, friction 0.319 against kinematic_pi's 0.124,
# 0.183, 0.288; low-grip slip 121 against 143, swinging between 93 and 180 from one evaluation
# to the next): no gain for the budget.
algo: ppo
timesteps: 150000
n_envs: 8
vec_env: dummy  # the residual wrapper runs per env
residual: {baseline: kinematic_pi, scale: 0.1}
env_kwargs:
  reference: random_spline
  duration: 20.0
  randomize:
    reference: [random_spline, circle, lemniscate, figure_eight]
    speed: [0.2, 0.7]
    radius: [0.8, 2.0]
    scale: [1.0, 2.0]
    extent: [2.0, 3.5]
    init_position: [0.0, 0.2]
    init_heading: [0.0, 0.2]
    payload: [1.0, 2.0]            # a payload the nominal model does not know
    wheel_radius: [0.88, 1.12]
    half_track: [0.88, 1.12]
    viscous_friction: [0.0, 0.03]
    coulomb_friction: [0.0, 0.12]
    plant: [rigid, flexible]
    epsilon: [1.0e-4, 1.0e-2]      # slip
    grip: [0.3, 1.0]
    disturbance: [0.0, 0.3]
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
    log_std_init: -1.5             # σ ≈ 0.22: exploration mostly beyond the dead zone (0.1)
normalize: {enabled: true, norm_obs: true, norm_reward: true}
# pay for the correction (agents.envs.RewardTerms): 2 |c|², i.e. 0.04 per step at the bound
# c = 0.1 τ_max on both wheels, 4e-4 at 0.01 τ_max (what a +50 % payload needs), less than a
# 1 mm better tracking earns (≈ 0.02 per step from the env's sharp term)
reward_shaping: {correction: 2.0}
eval:
  freq: 50000
  episodes: 2
  scenarios:
    lemniscate: {randomize: null, reference: lemniscate, scale: 1.5, period: 30.0}
    payload_lemniscate: {randomize: null, reference: lemniscate, scale: 1.5, period: 30.0, mismatch: {mass: 1.5, inertia: 1.5}}
    geometry_circle: {randomize: null, reference: circle, radius: 1.0, speed: 0.5, mismatch: {wheel_radius: 0.9, half_track: 1.1}}
    friction_lemniscate: {randomize: null, reference: lemniscate, scale: 1.5, period: 30.0, friction: {viscous: 0.02, coulomb: 0.1}}
    flex_lowgrip: {randomize: null, reference: lemniscate, scale: 1.5, period: 15.0, plant: flexible, epsilon: 1.0e-2, grip: 0.3}
  baselines: [kinematic_pi]
checkpoint_freq: 0
