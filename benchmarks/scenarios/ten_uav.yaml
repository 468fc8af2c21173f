# Benchmark scenario: 10 UAVs fly over the target of the paper's scene every Δ = 15 s.
# Everything here is (chosen) for the planner benchmark (benchmarks/bench_planner.py):
# - the paper scenario's road, target and limits; t_f = 150 s, Δ = 15 s;
# - starts (chosen) 4 m apart abreast just behind the target's start, the vehicles nearest the
#   road first, heading along the road; each intercept heading (chosen) is the road's heading
#   there (a fly-over along the road), so every early intercept is reachable;
# - final poses free (chosen): after its fly-over a vehicle flies on;
# - 10 segments of 15 s: every intercept falls on a segment break.
name: ten_uav
description: planner benchmark — 10 UAVs, 1 leader, Δ = 15 s.
t_f: 150.0
delta: 15.0
d_safe: 1.5
random_seed: 3
vehicles:
  - name: uav1
    leader: false
    initial_position: [-5.0, 2.0]
    initial_heading: 0.0
    intercept_heading: 0.0000
  - name: uav2
    leader: false
    initial_position: [-5.0, -2.0]
    initial_heading: 0.0
    intercept_heading: 0.0000
  - name: uav3
    leader: false
    initial_position: [-5.0, 6.0]
    initial_heading: 0.0
    intercept_heading: 0.1250
  - name: uav4
    leader: false
    initial_position: [-5.0, -6.0]
    initial_heading: 0.0
    intercept_heading: 0.5000
  - name: uav5
    leader: false
    initial_position: [-5.0, 10.0]
    initial_heading: 0.0
    intercept_heading: 0.8750
  - name: uav6
    leader: false
    initial_position: [-5.0, -10.0]
    initial_heading: 0.0
    intercept_heading: 1.2500
  - name: uav7
    leader: false
    initial_position: [-5.0, 14.0]
    initial_heading: 0.0
    intercept_heading: 1.2500
  - name: uav8
    leader: false
    initial_position: [-5.0, -14.0]
    initial_heading: 0.0
    intercept_heading: 1.2500
  - name: uav9
    leader: false
    initial_position: [-5.0, 18.0]
    initial_heading: 0.0
    intercept_heading: 0.8000
  - name: uav10
    leader: true
    initial_position: [-5.0, -18.0]
    initial_heading: 0.0
    intercept_heading: 0.3500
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
  segments: 10
  elevation: 2
  epsilon: 0.5         # m: inside a small sensor footprint
network:
  rate: 10.0           # (chosen) Hz
  topology: schedule
  schedule: []         # the complete graph ...
  dropout_probability: 0.2   # (chosen) ... with 20 % packet loss
coordination:
  a: 1.75              # (paper)
  b: 4.25              # (paper)
  k: 0.6               # (paper)
  kp: 0.3              # (chosen) pace law Eq. 23, stabilizing sign: γ_i locks onto γ_t in
  ki: 0.03             # (chosen)   ~10 s without saturating γ̇_d for long (bound 17)
  gamma_dot_max: 0.3   # (paper) γ̇_i,max
  gamma_ddot_max: 0.1  # (paper) γ̈_i,max
  gamma_dot_d_max: 0.25   # (paper) γ̇_d,max
  gamma_ddot_d_max: 0.1   # (paper) γ̈_d,max
  pace_law: paper   # (chosen) the law its figures were measured with (default: feedforward)
tracker:               # (chosen) Kanayama gains
  k_x: 0.5
  k_y: 0.05
  k_theta: 0.6
log_rate: 20.0
simulator:             # (chosen) the 20 Hz log and the 10 Hz network and sensor put a step
  integration_scheme: runge_kutta2   # boundary every 0.05 s anyway: fixed-step RK2 at that
  max_step_size: 0.05                # step agrees with error-controlled RK3 (accuracy 1e-4)
  use_error_control: false           # to ~1e-4 m and costs a third fewer evaluations
