# PPO parking at a target pose (start: uniform in a 2 m box, any heading) with payload,
# geometry and friction randomization. The shipped agent `ppo_parking`.
algo: ppo
timesteps: 400000
n_envs: 8
vec_env: dummy  # the shipped agent was trained so: its card's command retrains the same model
env_kwargs:
  duration: 20.0
  randomize:
    payload: [0.9, 1.6]
    wheel_radius: [0.9, 1.1]
    half_track: [0.9, 1.1]
    viscous_friction: [0.0, 0.02]
    coulomb_friction: [0.0, 0.05]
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
  freq: 100000
  episodes: 6
  scenarios:
    heldout: {}
    nominal: {randomize: null}
checkpoint_freq: 100000
# the env's reward is nearly flat beyond ~0.3 m from the target (its Gaussian has σ = 0.1 m) while
# its heading term pays for aligning anywhere: a 400k-step run with Φ = −2 ρ still learned to
# align without approaching (rmse_pos_ss 1.2-1.5 m). Potential-based shaping Φ = −20 ρ
# (policy-invariant) makes approaching worth as much per step as the heading term.
reward_shaping: {distance: 20.0}
