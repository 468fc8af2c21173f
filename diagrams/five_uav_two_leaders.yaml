# Five UAVs, two of them leaders, monitor the target of the paper's scene once every Δ = 30 s
# (t = 30, 60, 90, 120, 150 s) over a lossy switching network.
#
# Values taken from the paper are marked (paper); everything marked (chosen) is chosen so that
# the mission is physically sensible and feasible:
# - Same road, target, UAV limits and coordination gains as diagrams/paper_3uav.yaml.
# - Δ = 30 s and t_f = 150 s (chosen): five fly-overs in the paper's mission time.
# - Start poses (chosen): a column abreast 4 m apart behind the target's start, heading along
#   the road, so d_safe matters at the start. Final poses (chosen) for the four vehicles that
#   fly over before t_f: spread ahead of the target, each reachable within the speed range of
#   the plan from its intercept; the last vehicle (a leader) ends over the target, free.
# - Leaders (chosen): uav2 and uav5, so a leader sees the target early and late.
# - Network (chosen): two graphs alternating every 2 s (each disconnected, their union
#   connected: the PE condition (9) holds, the instantaneous graph is never connected), with
#   30 % packet loss.
name: five_uav_two_leaders
description: 5 UAVs, 2 leaders, Δ = 30 s, lossy switching network (30 % dropouts).
t_f: 150.0            # (chosen)
delta: 30.0           # (chosen)
d_safe: 1.5           # (paper)
random_seed: 11       # (chosen) seeds θ_i, the sensor noise and the network
vehicles:
  - name: uav1
    initial_position: [-12.0, 8.0]
    initial_heading: 0.0
    final_position: [140.0, 100.0]
    final_heading: 0.8
    initial_gamma: 0.05
    initial_pose_offset: [-0.5, 0.5, 0.05]
  - name: uav2
    leader: true
    initial_position: [-12.0, 4.0]
    initial_heading: 0.0
    final_position: [150.0, 88.0]
    final_heading: 0.8
    initial_gamma: 0.0
    initial_pose_offset: [0.5, -0.5, 0.0]
  - name: uav3
    initial_position: [-12.0, 0.0]
    initial_heading: 0.0
    final_position: [160.0, 75.0]
    final_heading: 0.6
    initial_gamma: -0.1
    initial_pose_offset: [1.0, 0.0, -0.05]
  - name: uav4
    initial_position: [-12.0, -4.0]
    initial_heading: 0.0
    final_position: [130.0, 45.0]
    final_heading: 0.0
    initial_gamma: 0.05
    initial_pose_offset: [0.0, 0.5, 0.0]
  - name: uav5
    leader: true
    initial_position: [-12.0, -8.0]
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
    - {time: 70.0, speed: 1.15, ramp: 10.0}  # (chosen) 15 %: with 20 % the followers of this
                                             # sparse network overshoot bound (4) by 0.03
  sensor_noise: 0.05   # (chosen) m
  sensor_rate: 10.0    # (chosen) Hz
  sensor_smoothing: 0.9   # (chosen) as in the paper scenario
  estimator: alpha_beta   # (chosen) as its figures were measured (default: kalman)
planner:               # (chosen) intercepts every 30 s fall on the breaks of 5 segments
  degree: 7
  segments: 5
  elevation: 2
  epsilon: 0.5         # m
network:
  rate: 10.0           # (chosen) Hz
  topology: schedule
  schedule:            # (chosen) alternating graphs, union connected
    - duration: 2.0
      edges: [[uav1, uav2], [uav3, uav4], [uav2, uav5]]
    - duration: 2.0
      edges: [[uav2, uav3], [uav4, uav5], [uav1, uav5]]
  dropout_probability: 0.3   # (chosen) 30 % packet loss
coordination:
  a: 1.75              # (paper)
  b: 4.25              # (paper)
  k: 0.6               # (paper)
  kp: 0.3              # (chosen) as in the paper scenario
  ki: 0.03             # (chosen)
  gamma_dot_max: 0.3   # (paper)
  gamma_ddot_max: 0.1  # (paper)
  gamma_dot_d_max: 0.25   # (paper)
  gamma_ddot_d_max: 0.1   # (paper)
  pace_law: paper   # (chosen) the law its figures were measured with (default: feedforward)
tracker:               # (chosen) Kanayama gains
  k_x: 0.5
  k_y: 0.05
  k_theta: 0.6
log_rate: 20.0
simulator:             # (chosen) as in the paper scenario: RK2 at the 20 Hz log step
  integration_scheme: runge_kutta2
  max_step_size: 0.05
  use_error_control: false
