# Residual PPO correcting backstepping (agents.residual.ResidualWrapper: correction
# <= 0.1 τ_max behind an error gate and a dead zone; the baseline's action and the tracking
# features in the observation; the policy mean's output layer zero at the start) under
# payload, geometry, friction, slip and disturbance randomization. The shipped agent `residual_backstepping` (median of 3 seeds).
# History: scale 0.3 without the baseline's action or the features in the observation tracked
# the nominal rows ≈ 1 mm worse than backstepping alone (≈ 0.01 mm). 1 M steps (seed 0, 7.9
# CPU-min) corrected more where the model is wrong (payload_lemniscate 0.57 mm, backstepping
# 1.27) but drifted where it is exact (lemniscate 0.68 mm against 0.007, geometry_circle 4.7 mm
# against 0.000): the longer budget trades "never worse" for the gains, so 150 k it stays.
algo: ppo
timesteps: 150000
n_envs: 8
vec_env: dummy  # the residual wrapper runs per env
residual: {baseline: backstepping, scale: 0.1}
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
# pay for the correction (agents.envs.RewardTerms): 30 |c|², i.e. 0.6 per step at the bound
# c = 0.1 τ_max on both wheels, 6e-3 at 0.01 τ_max (what a +50 % payload needs). Weight 2 (3
# seeds, 150k steps) was better than backstepping on 13 of 18 perturbed rows but up to 0.17 mm
# worse on the circles, where backstepping is exact; weight 10 kept the reference rows within
# 0.03 mm but was worse than backstepping under disturbance torques and pose noise (make bench:
# disturbance_noise 2.29 mm against 1.65, noise_lemniscate 2.37 against 1.82); weight 30 (seed
# 0, this config's evaluation) is within 0.04 mm of backstepping on every evaluation scenario
# but the slip one, where it is better (14.0 mm against 16.2).
reward_shaping: {correction: 30.0}
eval:
  freq: 50000
  episodes: 2
  scenarios:
    lemniscate: {randomize: null, reference: lemniscate, scale: 1.5, period: 30.0}
    payload_lemniscate: {randomize: null, reference: lemniscate, scale: 1.5, period: 30.0, mismatch: {mass: 1.5, inertia: 1.5}}
    geometry_circle: {randomize: null, reference: circle, radius: 1.0, speed: 0.5, mismatch: {wheel_radius: 0.9, half_track: 1.1}}
    friction_lemniscate: {randomize: null, reference: lemniscate, scale: 1.5, period: 30.0, friction: {viscous: 0.02, coulomb: 0.1}}
    flex_lowgrip: {randomize: null, reference: lemniscate, scale: 1.5, period: 15.0, plant: flexible, epsilon: 1.0e-2, grip: 0.3}
    disturbance_noise: {randomize: null, reference: circle, radius: 1.0, speed: 0.5, disturbance: {kind: noise, amplitude: [1.0, 0.3]}}
    noise_lemniscate: {randomize: null, reference: lemniscate, scale: 1.5, period: 30.0, noise: {pose: 0.005, wheel_speeds: 0.05}}
  baselines: [backstepping]
checkpoint_freq: 0
