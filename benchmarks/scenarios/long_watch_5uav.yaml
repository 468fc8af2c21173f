# The long_watch mission (diagrams/long_watch.yaml) with the 5 UAVs and 2 leaders of
# diagrams/five_uav_two_leaders.yaml (Δ = 30 s, each vehicle over the target every 150 s):
# the 5-UAV case of benchmarks/bench_replanning.py (replan solve times).
name: long_watch_5uav
description: 5 UAVs (2 leaders) watch a target for 600 s; it stops for 40 s and later runs 40 % fast.
t_f: 150.0
delta: 30.0
d_safe: 1.5
random_seed: 7
vehicles:
  - name: uav1
    initial_position: [-12.0, 8.0]
    initial_heading: 0.0
    initial_gamma: 0.05
    initial_pose_offset: [-0.5, 0.5, 0.05]
  - name: uav2
    leader: true
    initial_position: [-12.0, 4.0]
    initial_heading: 0.0
    initial_gamma: 0.0
    initial_pose_offset: [0.5, -0.5, 0.0]
  - name: uav3
    initial_position: [-12.0, 0.0]
    initial_heading: 0.0
    initial_gamma: -0.05
    initial_pose_offset: [1.0, 0.0, -0.05]
  - name: uav4
    initial_position: [-12.0, -4.0]
    initial_heading: 0.0
    initial_gamma: 0.05
    initial_pose_offset: [0.0, 0.5, 0.0]
  - name: uav5
    leader: true
    initial_position: [-12.0, -8.0]
    initial_heading: 0.0
    initial_gamma: 0.0
    initial_pose_offset: [0.5, 0.5, 0.0]
limits:
  v_min: 0.8
  v_max: 3.0
  omega_max: 0.6
target:
  path:                # a long road: ~720 m of straights and gentle bends
    start: [0.0, 0.0]
    heading: 0.0
    segments:
      - {length: 40.0, curvature: 0.0}
      - {length: 50.0, curvature: 0.025}
      - {length: 30.0, curvature: 0.0}
      - {length: 40.0, curvature: -0.03}
      - {length: 120.0, curvature: 0.0}
      - {length: 60.0, curvature: 0.02}
      - {length: 100.0, curvature: 0.0}
      - {length: 60.0, curvature: -0.02}
      - {length: 220.0, curvature: 0.0}
  nominal_speed: 1.0
  speed_changes:
    - {time: 203.0, speed: 0.000001, ramp: 4.0}   # stops ...
    - {time: 243.0, speed: 1.0, ramp: 4.0}        # ... for 40 s
    - {time: 390.0, speed: 1.4, ramp: 5.0}        # runs 40 % fast ...
    - {time: 465.0, speed: 1.0, ramp: 5.0}        # ... for 75 s
  sensor_noise: 0.05
  sensor_rate: 10.0
  sensor_smoothing: 0.95
  estimator: alpha_beta   # (chosen) as its figures were measured (default: kalman)
planner:
  degree: 7
  segments: 5
  elevation: 2
  epsilon: 0.5
network:
  rate: 10.0
  topology: schedule
  schedule: []
  dropout_probability: 0.2
  delivery: sampled
coordination:
  a: 1.75
  b: 4.25
  k: 0.6
  kp: 0.2
  ki: 0.05
  gamma_dot_max: 0.3
  gamma_ddot_max: 0.1
  gamma_dot_d_max: 0.25
  gamma_ddot_d_max: 0.1
  pace_law: paper   # (chosen) the law its figures were measured with (default: feedforward)
tracker:
  k_x: 0.5
  k_y: 0.05
  k_theta: 0.6
monitoring:
  until: 600.0         # intercepts at 50, 100, …, 600 s of the target's virtual time
  replan: true
  triggers: [window, coordination]
  lead: 20.0           # replan 20 s before the window runs out
  saturation_time: 4.0 # ... or when γ̇_d has sat at its bound for 4 s
  gamma_error: 0.75    # ... or when a leader is 0.75 s off the target
  holdoff: 8.0
  min_lead: 8.0        # a trigger waits while an intercept is < 8 s ahead (default 3 s): with
                       # 5 vehicles an intercept every 30 s, and re-timing one 2.5–5 s ahead
                       # made the window infeasible (issue 14b: 4 → 1 failed replans, 15 → 16/20)
  latency: 0.5         # the new plan takes effect 0.5 s after its trigger (deterministic)
  miss_share: null   # (chosen) as its figures were measured (default: 0.5)
log_rate: 20.0
simulator:
  integration_scheme: runge_kutta2
  max_step_size: 0.05
  use_error_control: false
