# The mission of Section VI of Tabasso, Kielas-Jensen, Cichella et al. (diagrams/paper_3uav.yaml,
# whose comments give the reasons for every value below) flown toward real flight: in a steady
# wind with gusts, by the fixed-wing model, planned for the wind.
#
# Values the paper does not give (all chosen):
# - wind: 0.4 m/s = 0.5 v_min toward +y (across the road's first straight), the benchmark's
#   wind speed (benchmarks/RESULTS.md, "Issue 38"); from the -x side (a headwind) the plan
#   cannot reach uav2's final position over the air (drake-mon plan says so).
# - gusts: σ = 0.1 m/s per component, Dryden length scale 50 m (correlation time 50 m / 1.9 m/s
#   ≈ 26 s at the fleet's mean airspeed), sampled at 10 Hz: light turbulence for a small UAV,
#   scaled like the scene's speeds.
# - fixed_wing: a small electric fixed-wing with its autopilot's loops closed (roll 0.4 s,
#   airspeed 1.5 s, bank ≤ 35°); docs/scenarios.md, drake_mon/systems/fixed_wing.py.
name: paper_3uav_wind
description: The paper mission in a 0.4 m/s wind with gusts, flown by the fixed-wing model.
t_f: 150.0            # (paper)
delta: 50.0           # (paper)
d_safe: 1.5           # (paper)
random_seed: 7        # (chosen) seeds θ_i, the sensor noise and the network
vehicles:
  # (chosen) start poses: in line abreast 4 m apart behind the target's start, heading along
  # the road; final poses for UAVs 1 and 2 ahead of the target's final nominal position.
  # initial_gamma and initial_pose_offset give the initial coordination and tracking errors
  # of Figs. 5 and 7 (chosen, Theorem 1: initial_gamma small enough for bound (5) at t = 0).
  - name: uav1
    initial_position: [-12.0, 4.0]
    initial_heading: 0.0
    final_position: [170.0, 60.0]
    final_heading: 1.2
    initial_gamma: 0.02
    initial_pose_offset: [-1.0, 1.0, 0.1]
  - name: uav2
    initial_position: [-12.0, 0.0]
    initial_heading: 0.0
    final_position: [175.0, 40.0]
    final_heading: 1.2
    initial_gamma: -0.01
    initial_pose_offset: [1.0, -0.5, -0.1]
  - name: uav3
    leader: true                 # (paper) vehicle 3 is the leader
    initial_position: [-12.0, -4.0]
    initial_heading: 0.0
    initial_gamma: 0.0
    initial_pose_offset: [0.5, 0.5, 0.0]
limits:                # (chosen)
  v_min: 0.8
  v_max: 3.0
  omega_max: 0.6
target:
  path:                # (chosen) a road: straight, left bend, straight, right bend, straight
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
    - {time: 70.0, speed: 1.15, ramp: 30.0}  # (paper: speeds up at 70 s; size and ramp
                                             # chosen, Theorem 1)
  sensor_noise: 0.05   # (chosen) m, a good ground-target tracker
  sensor_rate: 10.0    # (chosen) Hz
  sensor_smoothing: 0.95  # (chosen, Theorem 1) α-β tracker: keeps sensor noise out of γ̈_d
                          # (bound 18)
  estimator: alpha_beta   # (chosen) as its figures were measured (default: kalman)
planner:               # (chosen)
  degree: 7
  segments: 6
  elevation: 4
  epsilon: 0.5         # m: inside a small sensor footprint
  # solver: the default (exact-Hessian SQP on Clarabel) plans this in ~0.2 s;
  # benchmarks/RESULTS.md compares IPOPT and SNOPT
network:
  rate: 10.0           # (chosen) Hz
  topology: schedule
  schedule: []         # the complete graph ...
  dropout_probability: 0.2   # (chosen) ... with 20 % packet loss
  delivery: sampled    # (chosen) neighbours' (γ_j, γ̇_j) at each update, dead-reckoned between
                       # updates; `continuous` gives Eq. 13/14 exactly
coordination:
  a: 1.75              # (paper)
  b: 4.25              # (paper)
  k: 0.6               # (paper)
  kp: 0.2              # (chosen, Theorem 1) pace law Eq. 23, stabilizing sign
  ki: 0.05             # (chosen, Theorem 1)
  pace_law: rate_limited  # (chosen, Theorem 1) Eq. 23 through a filter whose rate is clipped
  pace_bandwidth: 2.0     # to γ̈_d,max: the printed law's γ̇_d jumps at every 10 Hz sample,
                          # which (18) forbids; 2 1/s follows the PI within 0.5 s
  gamma_dot_max: 0.3   # (paper) γ̇_i,max
  gamma_ddot_max: 0.1  # (paper) γ̈_i,max
  gamma_dot_d_max: 0.25   # (paper) γ̇_d,max
  gamma_ddot_d_max: 0.1   # (paper) γ̈_d,max
tracker:               # (chosen) Kanayama gains
  k_x: 0.5
  k_y: 0.05
  k_theta: 0.6
log_rate: 20.0
simulator:             # (chosen) the 20 Hz log and the 10 Hz network and sensor put a step
  integration_scheme: runge_kutta2   # boundary every 0.05 s anyway: fixed-step RK2 at that
  max_step_size: 0.05                # step agrees with error-controlled RK3 (accuracy 1e-4)
  use_error_control: false           # to ~1e-4 m and costs a third fewer evaluations
wind:
  speed: 0.4                    # (chosen) m/s, 0.5 v_min ...
  direction: 1.5707963267948966 # ... toward +y (rad)
  gust_intensity: 0.1           # (chosen) m/s
  gust_length_scale: 50.0       # (chosen) m
  planning: aware               # Problem 1 bounds the airspeed ‖ṗ − w‖ and the air-relative turn rate
  estimator_time_constant: 2.0  # (chosen) s
vehicle_model: fixed_wing
fixed_wing:                     # (chosen) a small fixed-wing
  bank_max: 0.61                # rad (35°)
  bank_time_constant: 0.4       # s
  airspeed_time_constant: 1.5   # s
