# Verification scenario (drake_mon.analysis): the parts that matter to `drake-mon verify` are
# the network schedule and the coordination gains; the rest follows paper_3uav.yaml (chosen).
# 5 vehicles, uav1 the leader; the network alternates every second between the chain
# uav1-...-uav5 and the star around uav1 (both connected). Paper gains.
name: verify_5uav
description: 5 vehicles, chain/star switching every 1 s.
t_f: 150.0
delta: 30.0
d_safe: 1.5
random_seed: 7
vehicles:
  - name: uav1
    leader: true
    initial_position: [-12.0, 10.0]
    initial_heading: 0.0
    initial_gamma: 0.0
  - name: uav2
    leader: false
    initial_position: [-12.0, 6.0]
    initial_heading: 0.0
    initial_gamma: -1.0
  - name: uav3
    leader: false
    initial_position: [-12.0, 2.0]
    initial_heading: 0.0
    initial_gamma: 1.5
  - name: uav4
    leader: false
    initial_position: [-12.0, -2.0]
    initial_heading: 0.0
    initial_gamma: -0.5
  - name: uav5
    leader: false
    initial_position: [-12.0, -6.0]
    initial_heading: 0.0
    initial_gamma: 1.0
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
    - {time: 70.0, speed: 1.2, ramp: 10.0}  # (paper: speeds up at 70 s; size and ramp chosen)
  sensor_noise: 0.05   # (chosen) m, a good ground-target tracker
  sensor_rate: 10.0    # (chosen) Hz
  sensor_smoothing: 0.9   # (chosen) α-β tracker: keeps sensor noise out of γ̈_d (bound 18)
  estimator: alpha_beta   # (chosen) as its figures were measured (default: kalman)
planner:               # (chosen)
  degree: 7
  segments: 6
  elevation: 4
  epsilon: 0.5         # m: inside a small sensor footprint
tracker:               # (chosen) Kanayama gains
  k_x: 0.5
  k_y: 0.05
  k_theta: 0.6
log_rate: 20.0
simulator:             # (chosen) the 20 Hz log and the 10 Hz network and sensor put a step
  integration_scheme: runge_kutta2   # boundary every 0.05 s anyway: fixed-step RK2 at that
  max_step_size: 0.05                # step agrees with error-controlled RK3 (accuracy 1e-4)
  use_error_control: false           # to ~1e-4 m and costs a third fewer evaluations
network:
  rate: 10.0
  topology: schedule
  schedule:
    - duration: 1.0
      edges: [[uav1, uav2], [uav2, uav3], [uav3, uav4], [uav4, uav5]]
    - duration: 1.0
      edges: [[uav1, uav2], [uav1, uav3], [uav1, uav4], [uav1, uav5]]
  dropout_probability: 0.0
coordination:
  a: 1.75
  b: 4.25
  k: 0.6
  kp: 0.5
  ki: 0.05
  gamma_dot_max: 0.3
  gamma_ddot_max: 0.1
  gamma_dot_d_max: 0.25
  gamma_ddot_d_max: 0.1
  pace_law: paper   # (chosen) the law its figures were measured with (default: feedforward)
