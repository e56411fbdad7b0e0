# The test split of nh-envs (docs/benchmarks.md, "Splits"): generated ONCE by
# benchmarks/make_test_split.py (seed 20261219) from the dev split. Nothing is ever chosen on it.
# Do not edit by hand.
scenarios:
- name: dong_xu_circle
  env_id: nh_envs/DongXu2001-v0
  env_kwargs:
    initial_pose:
    - 3.551
    - 0.0
    - 2.0308
  seeds:
  - 2000
  group: paper
  description: 'test instance of dev row dong_xu_circle: Dong & Xu (2001), §IV: adaptive
    chained form, circle r = 2, ω = 1, dt = 1 ms'
- name: fierro_line
  env_id: nh_envs/FierroLewis1997Line-v0
  env_kwargs:
    start:
    - 1.179
    - 2.305
  seeds:
  - 2000
  group: paper
  description: 'test instance of dev row fierro_line: Fierro & Lewis (1997), §5.3:
    line with friction and a bounded disturbance'
- name: fierro_vertical
  env_id: nh_envs/FierroLewis1997Vertical-v0
  env_kwargs:
    initial_pose:
    - 1.836
    - 2.288
    - 0.0
  seeds:
  - 2000
  group: paper
  description: 'test instance of dev row fierro_vertical: Fierro & Lewis (1997), §5.1:
    vertical line from (2, 2, 0), forward/backward manoeuvres'
- name: fierro_parking
  env_id: nh_envs/FierroLewis1997Parking-v0
  env_kwargs:
    initial_pose:
    - -1.112
    - 1.156
    - 0.0
  seeds:
  - 2000
  group: paper
  description: 'test instance of dev row fierro_parking: Fierro & Lewis (1997), §5.2:
    point stabilisation at the origin from (−1, 1, 0)'
- name: lang_ekf
  env_id: nh_envs/Lang2013EKF-v0
  env_kwargs:
    mismatch:
      half_track: 1.081
      wheel_radius: 0.8885
  seeds:
  - 2000
  - 2001
  group: paper
  description: 'test instance of dev row lang_ekf: Lang (2013): P3-AT with nominal
    r, b off by 10 %, EKF calibration'
- name: slip_lemniscate
  env_id: nh_envs/SlipLemniscate2021-v0
  env_kwargs:
    scale: 2.274
  seeds:
  - 2000
  - 2001
  group: paper
  description: 'test instance of dev row slip_lemniscate: LAJD (2021), §4: flexible
    plant ε = 3e-5, lemniscate path at a rising speed'
- name: slip_lemniscate_eps0
  env_id: nh_envs/SlipLemniscate2021-v0
  env_kwargs:
    scale: 2.428
    epsilon: 0.0
  seeds:
  - 2000
  - 2001
  group: paper
  description: 'test instance of dev row slip_lemniscate_eps0: LAJD (2021), §4''s
    rigid twin: the same preset at ε = 0'
- name: circle
  env_id: nh_envs/Tracking-v0
  env_kwargs:
    reference: circle
    radius: 1.026
    speed: 0.435
    duration: 20.0
  seeds:
  - 2000
  - 2001
  group: reference
  description: 'test instance of dev row circle: circle r = 1 m at 0.5 m/s'
- name: lemniscate
  env_id: nh_envs/Tracking-v0
  env_kwargs:
    reference: lemniscate
    scale: 1.779
    period: 31.3
    duration: 20.0
  seeds:
  - 2000
  - 2001
  group: reference
  description: 'test instance of dev row lemniscate: lemniscate of Gerono, scale 1.5
    m, period 30 s'
- name: figure_eight
  env_id: nh_envs/Tracking-v0
  env_kwargs:
    reference: figure_eight
    scale: 1.376
    period: 28.63
    duration: 20.0
  seeds:
  - 2000
  - 2001
  group: reference
  description: 'test instance of dev row figure_eight: lemniscate of Bernoulli, scale
    1.5 m, period 30 s'
- name: spline_9101
  env_id: nh_envs/Tracking-v0
  env_kwargs:
    reference: random_spline
    seed: 9101
    speed: 0.4183
    duration: 20.0
  seeds:
  - 2000
  - 2001
  group: reference
  description: 'test instance of dev row spline_9001: held-out random spline (shape
    seed 9001)'
- name: spline_9102
  env_id: nh_envs/Tracking-v0
  env_kwargs:
    reference: random_spline
    seed: 9102
    speed: 0.5356
    duration: 20.0
  seeds:
  - 2000
  - 2001
  group: reference
  description: 'test instance of dev row spline_9002: held-out random spline (shape
    seed 9002)'
- name: flex_eps1.4e-04
  env_id: nh_envs/Tracking-v0
  env_kwargs:
    reference: lemniscate
    scale: 1.619
    period: 12.38
    plant: flexible
    epsilon: 0.00014
    duration: 20.0
  seeds:
  - 2000
  - 2001
  group: slip
  description: 'test instance of dev row flex_eps1e-4: flexible plant ε = 0.0001,
    lemniscate at ≈ 1 m/s peak'
- name: flex_eps1.4e-03
  env_id: nh_envs/Tracking-v0
  env_kwargs:
    reference: lemniscate
    scale: 1.442
    period: 13.77
    plant: flexible
    epsilon: 0.0014
    duration: 20.0
  seeds:
  - 2000
  - 2001
  group: slip
  description: 'test instance of dev row flex_eps1e-3: flexible plant ε = 0.001, lemniscate
    at ≈ 1 m/s peak'
- name: flex_eps2.2e-03
  env_id: nh_envs/Tracking-v0
  env_kwargs:
    reference: lemniscate
    scale: 1.681
    period: 13.91
    plant: flexible
    epsilon: 0.0022
    duration: 20.0
  seeds:
  - 2000
  - 2001
  group: slip
  description: 'test instance of dev row flex_eps1e-2: flexible plant ε = 0.01, lemniscate
    at ≈ 1 m/s peak'
- name: slip_lemniscate_eps1.0e-02
  env_id: nh_envs/SlipLemniscate2021-v0
  env_kwargs:
    scale: 2.348
    epsilon: 0.01049
  seeds:
  - 2000
  - 2001
  group: slip
  description: 'test instance of dev row slip_lemniscate_eps1e-2: LAJD (2021), §4''s
    path following at ε = 1e-2 (slip-aware law''s regime)'
- name: flex_eps1.2e-04_lowgrip
  env_id: nh_envs/Tracking-v0
  env_kwargs:
    reference: lemniscate
    scale: 1.291
    period: 16.19
    plant: flexible
    epsilon: 0.00012
    grip: 0.2613
    duration: 20.0
  seeds:
  - 2000
  - 2001
  group: slip
  description: 'test instance of dev row flex_eps1e-4_lowgrip: flexible plant ε =
    0.0001, low grip µ_f = 0.3'
- name: flex_eps2.0e-03_lowgrip
  env_id: nh_envs/Tracking-v0
  env_kwargs:
    reference: lemniscate
    scale: 1.677
    period: 17.42
    plant: flexible
    epsilon: 0.002
    grip: 0.3223
    duration: 20.0
  seeds:
  - 2000
  - 2001
  group: slip
  description: 'test instance of dev row flex_eps1e-3_lowgrip: flexible plant ε =
    0.001, low grip µ_f = 0.3'
- name: flex_eps4.1e-03_lowgrip
  env_id: nh_envs/Tracking-v0
  env_kwargs:
    reference: lemniscate
    scale: 1.361
    period: 12.42
    plant: flexible
    epsilon: 0.0041
    grip: 0.3118
    duration: 20.0
  seeds:
  - 2000
  - 2001
  group: slip
  description: 'test instance of dev row flex_eps1e-2_lowgrip: flexible plant ε =
    0.01, low grip µ_f = 0.3'
- name: payload_circle
  env_id: nh_envs/Tracking-v0
  env_kwargs:
    reference: circle
    radius: 0.901
    speed: 0.5979
    mismatch:
      inertia: 1.548
      mass: 1.417
    duration: 20.0
  seeds:
  - 2000
  - 2001
  group: payload
  description: 'test instance of dev row payload_circle: +50 % mass and inertia the
    nominal model does not know'
- name: payload_lemniscate
  env_id: nh_envs/Tracking-v0
  env_kwargs:
    reference: lemniscate
    scale: 1.23
    period: 31.02
    mismatch:
      inertia: 1.478
      mass: 1.551
    duration: 20.0
  seeds:
  - 2000
  - 2001
  group: payload
  description: 'test instance of dev row payload_lemniscate: +50 % mass and inertia
    the nominal model does not know'
- name: geometry_lemniscate
  env_id: nh_envs/Tracking-v0
  env_kwargs:
    reference: lemniscate
    scale: 1.257
    period: 31.45
    mismatch:
      half_track: 1.091
      wheel_radius: 1.094
    duration: 20.0
  seeds:
  - 2000
  - 2001
  group: geometry
  description: 'test instance of dev row geometry_lemniscate: true wheel radius and
    half-track 10 % above nominal'
- name: geometry_circle
  env_id: nh_envs/Tracking-v0
  env_kwargs:
    reference: circle
    radius: 0.9681
    speed: 0.5635
    mismatch:
      half_track: 1.118
      wheel_radius: 0.881
    duration: 20.0
  seeds:
  - 2000
  - 2001
  group: geometry
  description: 'test instance of dev row geometry_circle: true wheel radius 10 % below,
    half-track 10 % above nominal'
- name: disturbance_sine
  env_id: nh_envs/Tracking-v0
  env_kwargs:
    reference: lemniscate
    scale: 1.239
    period: 26.49
    disturbance:
      amplitude:
      - 0.9258
      - 0.44
      frequency:
      - 1.635
      - 3.436
      kind: sinusoid
      phase:
      - 0.0
      - 1.5707963267948966
    duration: 20.0
  seeds:
  - 2000
  - 2001
  group: disturbance
  description: 'test instance of dev row disturbance_sine: d_v = 1.0 sin 2t N, d_ω
    = 0.5 cos 3t N m (Fierro & Lewis (1997)''s τ_d)'
- name: disturbance_noise
  env_id: nh_envs/Tracking-v0
  env_kwargs:
    reference: circle
    radius: 0.9022
    speed: 0.4561
    disturbance:
      amplitude:
      - 1.088
      - 0.3306
      kind: noise
    duration: 20.0
  seeds:
  - 2000
  - 2001
  group: disturbance
  description: 'test instance of dev row disturbance_noise: band-limited noise torques,
    |d_v| ≤ 1 N, |d_ω| ≤ 0.3 N m'
- name: friction_lemniscate
  env_id: nh_envs/Tracking-v0
  env_kwargs:
    reference: lemniscate
    scale: 1.686
    period: 25.72
    friction:
      coulomb: 0.1122
      viscous: 0.02153
    duration: 20.0
  seeds:
  - 2000
  - 2001
  group: disturbance
  description: 'test instance of dev row friction_lemniscate: unmodelled shaft friction
    c_v = 0.02 N m s, c_c = 0.1 N m'
- name: noise_lemniscate
  env_id: nh_envs/Tracking-v0
  env_kwargs:
    reference: lemniscate
    scale: 1.669
    period: 25.33
    noise:
      pose: 0.005141
      wheel_speeds: 0.0432
    duration: 20.0
  seeds:
  - 2000
  - 2001
  group: noise
  description: 'test instance of dev row noise_lemniscate: measurement noise σ = 5
    mm / 5 mrad on the pose, 0.05 rad/s wheels'
- name: actuation_delay
  env_id: nh_envs/Tracking-v0
  env_kwargs:
    reference: lemniscate
    scale: 1.776
    period: 17.18
    action_delay: true
    duration: 20.0
  seeds:
  - 2000
  - 2001
  group: actuation
  description: 'test instance of dev row actuation_delay: one-step actuator delay,
    lemniscate at ≈ 1 m/s peak'
- name: actuation_torque_half
  env_id: nh_envs/Tracking-v0
  env_kwargs:
    reference: lemniscate
    scale: 1.32
    period: 16.27
    mismatch:
      torque_limit: 0.4639
    duration: 20.0
  seeds:
  - 2000
  - 2001
  group: actuation
  description: 'test instance of dev row actuation_torque_half: the true actuators
    saturate at half the nominal torque limit'
- name: actuation_payload2
  env_id: nh_envs/Tracking-v0
  env_kwargs:
    reference: lemniscate
    scale: 1.268
    period: 35.57
    mismatch:
      inertia: 2.112
      mass: 2.137
    duration: 20.0
  seeds:
  - 2000
  - 2001
  group: actuation
  description: 'test instance of dev row actuation_payload2: × 2 mass and inertia
    the nominal model does not know'
- name: actuation_grip0.27_eps1.2e-02
  env_id: nh_envs/Tracking-v0
  env_kwargs:
    reference: circle
    radius: 0.8443
    speed: 0.5244
    plant: flexible
    epsilon: 0.01169
    grip: 0.2749
    duration: 20.0
  seeds:
  - 2000
  - 2001
  group: actuation
  description: 'test instance of dev row actuation_grip0.3_eps1e-2: flexible plant
    ε = 1e-2, grip µ_f = 0.3, circle'
- name: actuation_noise10
  env_id: nh_envs/Tracking-v0
  env_kwargs:
    reference: lemniscate
    scale: 1.638
    period: 29.22
    noise:
      pose: 0.04668
      wheel_speeds: 0.0531
    duration: 20.0
  seeds:
  - 2000
  - 2001
  group: actuation
  description: 'test instance of dev row actuation_noise10: pose noise ten times noise_lemniscate''s
    (σ = 5 cm / 50 mrad)'
- name: path_lemniscate
  env_id: nh_envs/PathFollowing-v0
  env_kwargs:
    reference: lemniscate
    scale: 1.259
    period: 24.42
    path_speed: 0.5948
    duration: 20.0
  seeds:
  - 2000
  - 2001
  group: path
  description: 'test instance of dev row path_lemniscate: path following of a lemniscate
    at 0.5 m/s (|d| and α)'
- name: path_rising_speed
  env_id: nh_envs/PathFollowing-v0
  env_kwargs:
    reference: lemniscate
    scale: 1.77
    period: 32.46
    path_speed:
    - 0.3251
    - 1.077
    duration: 20.0
  seeds:
  - 2000
  - 2001
  group: path
  description: 'test instance of dev row path_rising_speed: path following, speed
    ramped 0.3 -> 0.9 m/s'
- name: parking
  env_id: nh_envs/Parking-v0
  env_kwargs:
    duration: 20.0
  seeds:
  - 2000
  - 2001
  group: parking
  description: 'test instance of dev row parking: park at the origin from a random
    pose in a 2 m box'
- name: pymunk_circle
  env_id: nh_envs/Tracking-v0
  env_kwargs:
    reference: circle
    radius: 1.026
    speed: 0.435
    duration: 20.0
    plant: pymunk
  seeds:
  - 2000
  - 2001
  group: pymunk
  description: 'test instance of dev row circle: circle r = 1 m at 0.5 m/s; pymunk
    plant (sim-to-sim)'
- name: pymunk_lemniscate
  env_id: nh_envs/Tracking-v0
  env_kwargs:
    reference: lemniscate
    scale: 1.779
    period: 31.3
    duration: 20.0
    plant: pymunk
  seeds:
  - 2000
  - 2001
  group: pymunk
  description: 'test instance of dev row lemniscate: lemniscate of Gerono, scale 1.5
    m, period 30 s; pymunk plant (sim-to-sim)'
- name: pymunk_spline_9101
  env_id: nh_envs/Tracking-v0
  env_kwargs:
    reference: random_spline
    seed: 9101
    speed: 0.4183
    duration: 20.0
    plant: pymunk
  seeds:
  - 2000
  - 2001
  group: pymunk
  description: 'test instance of dev row spline_9001: held-out random spline (shape
    seed 9001); pymunk plant (sim-to-sim)'
- name: pymunk_path_lemniscate
  env_id: nh_envs/PathFollowing-v0
  env_kwargs:
    reference: lemniscate
    scale: 1.259
    period: 24.42
    path_speed: 0.5948
    duration: 20.0
    plant: pymunk
  seeds:
  - 2000
  - 2001
  group: pymunk
  description: 'test instance of dev row path_lemniscate: path following of a lemniscate
    at 0.5 m/s (|d| and α); pymunk plant (sim-to-sim)'
- name: pymunk_parking
  env_id: nh_envs/Parking-v0
  env_kwargs:
    duration: 20.0
    plant: pymunk
  seeds:
  - 2000
  - 2001
  group: pymunk
  description: 'test instance of dev row parking: park at the origin from a random
    pose in a 2 m box; pymunk plant (sim-to-sim)'
- name: parking_obstacles
  env_id: nh_envs/ParkingObstacles-v0
  env_kwargs:
    duration: 20.0
  seeds:
  - 2000
  - 2001
  group: pymunk
  description: 'test seeds of dev row parking_obstacles: park among walls and obstacles
    (pymunk); a collision fails the episode'
