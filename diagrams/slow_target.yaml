# A target that slows down: four UAVs, two of them leaders, fly over the target once every
# Δ = 35 s (t = 35, 70, 105, 140 s = t_f), and the target slows by 15 % from t = 50 s.
#
# The shipped scenarios of the paper's kind speed the target up, so every intercept comes
# early in clock time. Here the leaders see the target fall behind its nominal profile, slow
# the fleet's pace γ̇_d towards 0.85 and the virtual times lag the clock: the last intercept,
# scheduled at γ_4 = 140 s = t_f, is reached near t = 154 s. A run ending at t = t_f would
# stop short of it; by default the mission runs on until every vehicle's virtual time has
# passed its intercept by Δ/4 (drake_mon.mission.horizon), flying the plans' continuation beyond t_f
# (each vehicle straight on at its end velocity), which the verdict checks for the vehicle
# limits and d_safe.
#
# Values taken from the paper are marked (paper); everything marked (chosen) is chosen so that
# the mission is physically sensible and feasible:
# - The paper scenario's road, UAV limits and coordination gains (diagrams/paper_3uav.yaml).
# - Δ = 35 s, t_f = 140 s (chosen): four fly-overs, the last one at t_f.
# - Slow-down (chosen): 15 % (1 → 0.85 m/s) over a 20 s ramp from t = 50 s, within
#   γ̇_d,max = 0.25 so that the pace law can follow it (Remark 4); the slow ramp keeps γ̈_d and
#   γ̈_i inside (5) and (18) while the pace drops.
# - Start poses (chosen): in line abreast 4 m apart behind the target's start, heading along
#   the road. Final poses (chosen) for the three vehicles that fly over before t_f: spread
#   ahead of and beside the target's final nominal position (98.9, 71.9), heading on along
#   the road (0.65 rad), at least 10 m apart, so that their straight continuations beyond t_f
#   stay apart; the last vehicle (a leader) ends over the target, free.
# - Leaders (chosen): uav2 and uav4, so that a leader sees the target early and late.
# - Network (chosen): the complete graph with 20 % packet loss, as in the paper scenario.
name: slow_target
description: 4 UAVs, 2 leaders, Δ = 35 s, the target slows by 15 % from 50 s; the last intercept falls after t_f.
t_f: 140.0            # (chosen)
delta: 35.0           # (chosen)
d_safe: 1.5           # (paper)
random_seed: 5        # (chosen) seeds θ_i, the sensor noise and the network
vehicles:
  - name: uav1
    initial_position: [-12.0, 6.0]
    initial_heading: 0.0
    final_position: [112.0, 100.0]
    final_heading: 0.65
    initial_gamma: 0.01
    initial_pose_offset: [-0.5, 0.5, 0.05]
  - name: uav2
    leader: true
    initial_position: [-12.0, 2.0]
    initial_heading: 0.0
    final_position: [125.0, 85.0]
    final_heading: 0.65
    initial_gamma: 0.0
    initial_pose_offset: [0.5, -0.5, 0.0]
  - name: uav3
    initial_position: [-12.0, -2.0]
    initial_heading: 0.0
    final_position: [120.0, 60.0]
    final_heading: 0.65
    initial_gamma: -0.01
    initial_pose_offset: [1.0, 0.0, -0.05]
  - name: uav4
    leader: true
    initial_position: [-12.0, -6.0]
    initial_heading: 0.0
    initial_gamma: 0.0
    initial_pose_offset: [0.5, 0.5, 0.0]
limits:                # (chosen) as in the paper scenario
  v_min: 0.8
  v_max: 3.0
  omega_max: 0.6
target:
  path:                # (chosen) the paper scenario's road
    start: [0.0, 0.0]
    heading: 0.0
    segments:
      - {length: 40.0, curvature: 0.0}
      - {length: 50.0, curvature: 0.025}
      - {length: 30.0, curvature: 0.0}
      - {length: 40.0, curvature: -0.03}
      - {length: 120.0, curvature: 0.0}
  nominal_speed: 1.0   # (chosen) m/s
  speed_changes:
    - {time: 50.0, speed: 0.85, ramp: 20.0}  # (chosen) slows by 15 %
  sensor_noise: 0.05   # (chosen) m
  sensor_rate: 10.0    # (chosen) Hz
  sensor_smoothing: 0.95  # (chosen) as in the paper scenario
  estimator: alpha_beta   # (chosen) as its figures were measured (default: kalman)
planner:               # (chosen) the intercepts every 35 s fall on the breaks of 4 segments
  degree: 7
  segments: 4
  elevation: 2         # (chosen) as in diagrams/five_uav_two_leaders.yaml
  epsilon: 0.5         # m
network:
  rate: 10.0           # (chosen) Hz
  topology: schedule
  schedule: []         # the complete graph ...
  dropout_probability: 0.2   # (chosen) ... with 20 % packet loss
coordination:
  a: 1.75              # (paper)
  b: 4.25              # (paper)
  k: 0.6               # (paper)
  kp: 0.2              # (chosen) as in the paper scenario
  ki: 0.05             # (chosen)
  pace_law: rate_limited  # (chosen) as in the paper scenario: the printed law's γ̇_d jumps at
  pace_bandwidth: 2.0     # every sensor sample, outside (18)
  gamma_dot_max: 0.3   # (paper)
  gamma_ddot_max: 0.1  # (paper)
  gamma_dot_d_max: 0.25   # (paper)
  gamma_ddot_d_max: 0.1   # (paper)
tracker:               # (chosen) Kanayama gains
  k_x: 0.5
  k_y: 0.05
  k_theta: 0.6
log_rate: 20.0
simulator:             # (chosen) as in the paper scenario: RK2 at the 20 Hz log step
  integration_scheme: runge_kutta2
  max_step_size: 0.05
  use_error_control: false
