# SAC on randomized tracking (rigid plant). To fit the 30-minute budget on 2 cores (SB3's default
# SAC runs ≈ 60-70 steps/s here) it uses smaller networks ([64, 64] instead of [256, 256]), a
# smaller batch (128) and a lower update ratio: 4 envs, one gradient step per vector step = one
# update per 4 transitions (SB3's default: one per transition). A first run at 1/8 and 150k steps
# (3.8 min) had not learned to track (rmse_pos_ss 0.6-1.4 m).
algo: sac
timesteps: 300000
n_envs: 4
vec_env: dummy  # the shipped agent was trained so: its card's command retrains the same model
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
    disturbance: [0.0, 1.0]
hyperparams:
  learning_rate: 3.0e-4
  buffer_size: 200000
  learning_starts: 5000
  batch_size: 128
  tau: 0.005
  gamma: 0.99
  train_freq: 1                  # every vector step (4 transitions)
  gradient_steps: 1              # update ratio 1/4
  ent_coef: auto
  policy_kwargs:
    net_arch: [64, 64]
    log_std_init: -1.0
normalize: {enabled: true, norm_obs: true, norm_reward: false}
eval:
  freq: 50000
  episodes: 4
  scenarios:
    heldout: {}
    spline_nominal: {randomize: null, reference: random_spline, seed: 3}
    payload_lemniscate: {randomize: null, reference: lemniscate, scale: 1.5, period: 30.0, mismatch: {mass: 1.5, inertia: 1.5}}
  baselines: [backstepping]
checkpoint_freq: 100000
# a run without shaping (300k steps) ended at rmse_pos_ss 0.6-1.4 m: potential-based shaping Φ = −10 ρ
# (policy-invariant; ρ = ‖p − p_r‖) adds a gradient where the env's Gaussian (σ = 0.1 m) is flat.
reward_shaping: {distance: 10.0}
