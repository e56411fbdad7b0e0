# PPO on randomized tracking with the tracking features (agents.features: the leaky integral of
# the robot-frame error and the nominal feed-forward torque) and a broad reward kernel
# (agents.envs.RewardTerms) that gives a gradient from any start. Otherwise ppo_tracking's
# config, with twice the steps (1.5 M were still improving: heldout 5-7 mm). Hyperparameters: the calibration run
# of docs/benchmarks.md, "Training budget" (PPO [128, 128], n_steps 256 x 8 envs, batch 256,
# 10 epochs, lr 3e-4 decaying linearly, log_std_init -0.5, VecNormalize).
algo: ppo
timesteps: 3000000
n_envs: 8
vec_env: dummy  # the feature wrapper runs per env
features: true
env_kwargs:
  reference: random_spline
  duration: 20.0
  randomize:                       # training ranges (nh_envs.randomization); eval seeds held out
    reference: [random_spline, circle, lemniscate, figure_eight]
    speed: [0.2, 0.7]              # mean reference speed [m/s]
    radius: [0.8, 2.0]             # circle radius [m]
    scale: [1.0, 2.0]              # lemniscate / figure-eight half-width [m]
    extent: [2.0, 3.5]             # random-spline extent [m]
    init_position: [0.0, 0.3]      # start-offset half-width [m]
    init_heading: [0.0, 0.3]       # start-offset half-width [rad]
    payload: [0.9, 1.6]            # factor on true mass and inertia
    wheel_radius: [0.88, 1.12]     # factor on the true wheel radius
    half_track: [0.88, 1.12]       # factor on the true half track
    viscous_friction: [0.0, 0.02]  # true c_v [N m s]
    coulomb_friction: [0.0, 0.12]  # true c_c [N m]
    plant: [rigid, flexible]
    epsilon: [1.0e-4, 1.0e-2]      # flexible plant, log-uniform
    grip: [0.3, 1.0]               # flexible plant (µ_f)
    disturbance: [0.0, 1.0]        # x (5 N, 0.5 N m) band-limited noise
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
    log_std_init: -0.5
normalize: {enabled: true, norm_obs: true, norm_reward: true}
eval:
  freq: 500000
  episodes: 4
  scenarios:
    heldout: {}                                        # training ranges, held-out seeds
    spline_nominal: {randomize: null, reference: random_spline, seed: 3}
    payload_lemniscate: {randomize: null, reference: lemniscate, scale: 1.5, period: 30.0, mismatch: {mass: 1.5, inertia: 1.5}}
    flex_lowgrip: {randomize: null, reference: lemniscate, scale: 1.5, period: 15.0, plant: flexible, epsilon: 1.0e-2, grip: 0.3}
  baselines: [backstepping]
checkpoint_freq: 0
reward_shaping: {kernel: 0.3, kernel_sigma: 0.5}
