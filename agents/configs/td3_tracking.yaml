# TD3 on randomized tracking (rigid plant): smaller networks ([64, 64]) and update ratio 1/4
# (4 envs, one gradient step per vector step) to fit the CPU budget.
algo: td3
timesteps: 300000
n_envs: 4
vec_env: dummy  # as the shipped off-policy agent (sac_tracking) was trained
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
  learning_rate: 1.0e-3
  buffer_size: 200000
  learning_starts: 5000
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 1
  action_noise: {sigma: 0.1}
  policy_kwargs:
    net_arch: [64, 64]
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
# a run without shaping (300k steps) ended at rmse_pos_ss 0.08-0.8 m: potential-based shaping Φ = −10 ρ
# (policy-invariant; ρ = ‖p − p_r‖) adds a gradient where the env's Gaussian (σ = 0.1 m) is flat.
reward_shaping: {distance: 10.0}
# Not shipped: with this shaping (300k steps) TD3 reached 1.3 / 4.2 cm on two eval scenarios, 27 cm
# on the randomized one, bang-bang (torque_rate 4.5-6 N m, ≈ 30-70x backstepping's);
# sac_tracking is the shipped off-policy agent.
