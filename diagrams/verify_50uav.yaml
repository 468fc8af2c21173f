# Generated from verify_20uav.yaml (same pattern, 50 vehicles, 4 m apart) for the scale goal of
# `drake-mon verify` (benchmarks/bench_verify.py); everything but the fleet is as there.
# Verification scenario (drake_mon.analysis): the parts that matter to `drake-mon verify` are
# the network schedule and the coordination gains; the rest follows paper_3uav.yaml (chosen).
# 50 vehicles, uav1 the leader; the network alternates every second between the chain
# uav1-...-uav50 and the star around uav1 (both connected). Paper gains.
name: verify_50uav
description: 50 vehicles, chain/star switching every 1 s.
t_f: 150.0
delta: 3.0            # (chosen) t_f/n: the last intercept at t_f
d_safe: 1.5
random_seed: 7
vehicles:
  - name: uav1
    leader: true
    initial_position: [-12.0, 40.0]
    initial_heading: 0.0
    initial_gamma: 0.0
  - name: uav2
    leader: false
    initial_position: [-12.0, 36.0]
    initial_heading: 0.0
    initial_gamma: -1.0
  - name: uav3
    leader: false
    initial_position: [-12.0, 32.0]
    initial_heading: 0.0
    initial_gamma: 1.5
  - name: uav4
    leader: false
    initial_position: [-12.0, 28.0]
    initial_heading: 0.0
    initial_gamma: -0.5
  - name: uav5
    leader: false
    initial_position: [-12.0, 24.0]
    initial_heading: 0.0
    initial_gamma: 1.0
  - name: uav6
    leader: false
    initial_position: [-12.0, 20.0]
    initial_heading: 0.0
    initial_gamma: -1.5
  - name: uav7
    leader: false
    initial_position: [-12.0, 16.0]
    initial_heading: 0.0
    initial_gamma: 0.5
  - name: uav8
    leader: false
    initial_position: [-12.0, 12.0]
    initial_heading: 0.0
    initial_gamma: 0.0
  - name: uav9
    leader: false
    initial_position: [-12.0, 8.0]
    initial_heading: 0.0
    initial_gamma: -1.0
  - name: uav10
    leader: false
    initial_position: [-12.0, 4.0]
    initial_heading: 0.0
    initial_gamma: 1.5
  - name: uav11
    leader: false
    initial_position: [-12.0, 0.0]
    initial_heading: 0.0
    initial_gamma: -0.5
  - name: uav12
    leader: false
    initial_position: [-12.0, -4.0]
    initial_heading: 0.0
    initial_gamma: 1.0
  - name: uav13
    leader: false
    initial_position: [-12.0, -8.0]
    initial_heading: 0.0
    initial_gamma: -1.5
  - name: uav14
    leader: false
    initial_position: [-12.0, -12.0]
    initial_heading: 0.0
    initial_gamma: 0.5
  - name: uav15
    leader: false
    initial_position: [-12.0, -16.0]
    initial_heading: 0.0
    initial_gamma: 0.0
  - name: uav16
    leader: false
    initial_position: [-12.0, -20.0]
    initial_heading: 0.0
    initial_gamma: -1.0
  - name: uav17
    leader: false
    initial_position: [-12.0, -24.0]
    initial_heading: 0.0
    initial_gamma: 1.5
  - name: uav18
    leader: false
    initial_position: [-12.0, -28.0]
    initial_heading: 0.0
    initial_gamma: -0.5
  - name: uav19
    leader: false
    initial_position: [-12.0, -32.0]
    initial_heading: 0.0
    initial_gamma: 1.0
  - name: uav20
    leader: false
    initial_position: [-12.0, -36.0]
    initial_heading: 0.0
    initial_gamma: -1.5
  - name: uav21
    leader: false
    initial_position: [-12.0, -40.0]
    initial_heading: 0.0
    initial_gamma: 0.5
  - name: uav22
    leader: false
    initial_position: [-12.0, -44.0]
    initial_heading: 0.0
    initial_gamma: 0.0
  - name: uav23
    leader: false
    initial_position: [-12.0, -48.0]
    initial_heading: 0.0
    initial_gamma: -1.0
  - name: uav24
    leader: false
    initial_position: [-12.0, -52.0]
    initial_heading: 0.0
    initial_gamma: 1.5
  - name: uav25
    leader: false
    initial_position: [-12.0, -56.0]
    initial_heading: 0.0
    initial_gamma: -0.5
  - name: uav26
    leader: false
    initial_position: [-12.0, -60.0]
    initial_heading: 0.0
    initial_gamma: 1.0
  - name: uav27
    leader: false
    initial_position: [-12.0, -64.0]
    initial_heading: 0.0
    initial_gamma: -1.5
  - name: uav28
    leader: false
    initial_position: [-12.0, -68.0]
    initial_heading: 0.0
    initial_gamma: 0.5
  - name: uav29
    leader: false
    initial_position: [-12.0, -72.0]
    initial_heading: 0.0
    initial_gamma: 0.0
  - name: uav30
    leader: false
    initial_position: [-12.0, -76.0]
    initial_heading: 0.0
    initial_gamma: -1.0
  - name: uav31
    leader: false
    initial_position: [-12.0, -80.0]
    initial_heading: 0.0
    initial_gamma: 1.5
  - name: uav32
    leader: false
    initial_position: [-12.0, -84.0]
    initial_heading: 0.0
    initial_gamma: -0.5
  - name: uav33
    leader: false
    initial_position: [-12.0, -88.0]
    initial_heading: 0.0
    initial_gamma: 1.0
  - name: uav34
    leader: false
    initial_position: [-12.0, -92.0]
    initial_heading: 0.0
    initial_gamma: -1.5
  - name: uav35
    leader: false
    initial_position: [-12.0, -96.0]
    initial_heading: 0.0
    initial_gamma: 0.5
  - name: uav36
    leader: false
    initial_position: [-12.0, -100.0]
    initial_heading: 0.0
    initial_gamma: 0.0
  - name: uav37
    leader: false
    initial_position: [-12.0, -104.0]
    initial_heading: 0.0
    initial_gamma: -1.0
  - name: uav38
    leader: false
    initial_position: [-12.0, -108.0]
    initial_heading: 0.0
    initial_gamma: 1.5
  - name: uav39
    leader: false
    initial_position: [-12.0, -112.0]
    initial_heading: 0.0
    initial_gamma: -0.5
  - name: uav40
    leader: false
    initial_position: [-12.0, -116.0]
    initial_heading: 0.0
    initial_gamma: 1.0
  - name: uav41
    leader: false
    initial_position: [-12.0, -120.0]
    initial_heading: 0.0
    initial_gamma: -1.5
  - name: uav42
    leader: false
    initial_position: [-12.0, -124.0]
    initial_heading: 0.0
    initial_gamma: 0.5
  - name: uav43
    leader: false
    initial_position: [-12.0, -128.0]
    initial_heading: 0.0
    initial_gamma: 0.0
  - name: uav44
    leader: false
    initial_position: [-12.0, -132.0]
    initial_heading: 0.0
    initial_gamma: -1.0
  - name: uav45
    leader: false
    initial_position: [-12.0, -136.0]
    initial_heading: 0.0
    initial_gamma: 1.5
  - name: uav46
    leader: false
    initial_position: [-12.0, -140.0]
    initial_heading: 0.0
    initial_gamma: -0.5
  - name: uav47
    leader: false
    initial_position: [-12.0, -144.0]
    initial_heading: 0.0
    initial_gamma: 1.0
  - name: uav48
    leader: false
    initial_position: [-12.0, -148.0]
    initial_heading: 0.0
    initial_gamma: -1.5
  - name: uav49
    leader: false
    initial_position: [-12.0, -152.0]
    initial_heading: 0.0
    initial_gamma: 0.5
  - name: uav50
    leader: false
    initial_position: [-12.0, -156.0]
    initial_heading: 0.0
    initial_gamma: 0.0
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
      edges: [[uav1, uav2], [uav2, uav3], [uav3, uav4], [uav4, uav5], [uav5, uav6], [uav6, uav7], [uav7, uav8], [uav8, uav9], [uav9, uav10], [uav10, uav11], [uav11, uav12], [uav12, uav13], [uav13, uav14], [uav14, uav15], [uav15, uav16], [uav16, uav17], [uav17, uav18], [uav18, uav19], [uav19, uav20], [uav20, uav21], [uav21, uav22], [uav22, uav23], [uav23, uav24], [uav24, uav25], [uav25, uav26], [uav26, uav27], [uav27, uav28], [uav28, uav29], [uav29, uav30], [uav30, uav31], [uav31, uav32], [uav32, uav33], [uav33, uav34], [uav34, uav35], [uav35, uav36], [uav36, uav37], [uav37, uav38], [uav38, uav39], [uav39, uav40], [uav40, uav41], [uav41, uav42], [uav42, uav43], [uav43, uav44], [uav44, uav45], [uav45, uav46], [uav46, uav47], [uav47, uav48], [uav48, uav49], [uav49, uav50]]
    - duration: 1.0
      edges: [[uav1, uav2], [uav1, uav3], [uav1, uav4], [uav1, uav5], [uav1, uav6], [uav1, uav7], [uav1, uav8], [uav1, uav9], [uav1, uav10], [uav1, uav11], [uav1, uav12], [uav1, uav13], [uav1, uav14], [uav1, uav15], [uav1, uav16], [uav1, uav17], [uav1, uav18], [uav1, uav19], [uav1, uav20], [uav1, uav21], [uav1, uav22], [uav1, uav23], [uav1, uav24], [uav1, uav25], [uav1, uav26], [uav1, uav27], [uav1, uav28], [uav1, uav29], [uav1, uav30], [uav1, uav31], [uav1, uav32], [uav1, uav33], [uav1, uav34], [uav1, uav35], [uav1, uav36], [uav1, uav37], [uav1, uav38], [uav1, uav39], [uav1, uav40], [uav1, uav41], [uav1, uav42], [uav1, uav43], [uav1, uav44], [uav1, uav45], [uav1, uav46], [uav1, uav47], [uav1, uav48], [uav1, uav49], [uav1, uav50]]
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
