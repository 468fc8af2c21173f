# Continuous monitoring for as long as it takes (issue 14, drake_mon.replanning): the 3 UAVs of
# the paper take turns over the target every Δ = 50 s for 600 s of the target's virtual time
# (12 intercepts), while the target does what time coordination alone cannot absorb:
#
# - it stops for 40 s (t ≈ 205–245 s clock): the fleet cannot fly slower than
#   1 − γ̇_d,max = 0.75, so without replanning its virtual time runs ~30 s ahead of the
#   target's and every later intercept falls ~30 m ahead of it;
# - later it runs 40 % fast for 75 s (t ≈ 390–470 s): beyond Remark 4 (γ̇_d ≤ 1.25), the
#   fleet falls behind at 0.15 s per second.
#
# With replanning (monitoring.replan: true) the Replanner re-anchors the plans on the plan in
# force (position, velocity and acceleration continuous: C²) and re-times them to the target's
# measured progress whenever the window runs out or coordination is no longer enough; each new
# plan takes effect `latency` = 0.5 s (a configured bound on the solve time: same seed, same
# log, bit for bit; a slower solve is flagged `late` in its record) after its trigger. `drake-mon run diagrams/long_watch.yaml` flies it and
# logs every replan in mission.json; `--no-replanning` flies the ablation.
# Everything not given here is as in paper_3uav.yaml (chosen values, see there).
name: long_watch
description: 3 UAVs watch a target for 600 s; it stops for 40 s and later runs 40 % fast.
t_f: 150.0
delta: 50.0
d_safe: 1.5
random_seed: 7
vehicles:
  - name: uav1
    initial_position: [-12.0, 4.0]
    initial_heading: 0.0
    initial_gamma: 0.02
    initial_pose_offset: [-1.0, 1.0, 0.1]
  - name: uav2
    initial_position: [-12.0, 0.0]
    initial_heading: 0.0
    initial_gamma: -0.01
    initial_pose_offset: [1.0, -0.5, -0.1]
  - name: uav3
    leader: true
    initial_position: [-12.0, -4.0]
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
  segments: 6
  elevation: 4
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
  # window: replan after each intercept (every vehicle always flies towards its next one)
  # and 20 s before the window runs out
  lead: 20.0
  saturation_time: 4.0 # coordination: γ̇_d at its bound for 4 s ...
  gamma_error: 0.75    # ... or a leader 0.75 s off the target (its pace law's error)
  holdoff: 8.0         # at most one coordination replan per 8 s (5 during the stop)
  latency: 0.5         # the new plan takes effect 0.5 s after its trigger: a configured
                       # bound, so the same seed gives the same log bit for bit (a solve
                       # that takes longer is flagged `late`; measured_latency: true
                       # waits for it instead)
  min_rate: 0.75       # a stopped target is planned for as one at 0.75 of its speed
  miss_share: null   # (chosen) as its figures were measured (default: 0.5)
log_rate: 20.0
simulator:
  integration_scheme: runge_kutta2
  max_step_size: 0.05
  use_error_control: false
