# Benchmark scenario: 50 UAVs fly over the target of the paper's scene every Δ = 5 s.
# Written by benchmarks/scenarios/make_fifty_uav.py from twenty_uav.yaml (chosen, for the
# planner benchmark, benchmarks/bench_planner.py):
# - twenty_uav's road (its last straight 150 m instead of 120 m: the target stays on it to
#   t_f), target and limits; t_f = 250 s, Δ = 5 s (the first intercept 10 m from the nearest
#   start: 2 m/s, under the pace-margin speed limit 2.3 m/s);
# - starts 4 m apart abreast just behind the target's start, the vehicles nearest the road
#   first, alternating sides (uav1 at y = +2, uav2 at −2, …, uav50 at −98), heading along the
#   road: the fleet crosses itself to line up on the road; each intercept heading is the
#   road's heading at the target's nominal position then (a fly-over along the road);
# - final poses free (after its fly-over a vehicle flies on); uav50 is the leader;
# - 25 segments of 10 s: the intercepts fall on every break and in the middle of every
#   segment (20 segments of twenty_uav's 7.5 s would not divide 250 s).
name: fifty_uav
description: planner benchmark — 50 UAVs, 1 leader, Δ = 5 s.
t_f: 250.0
delta: 5.0
d_safe: 1.5
random_seed: 3
vehicles:
- name: uav1
  leader: false
  initial_position:
  - -5.0
  - 2.0
  initial_heading: 0.0
  intercept_heading: 0.0
- name: uav2
  leader: false
  initial_position:
  - -5.0
  - -2.0
  initial_heading: 0.0
  intercept_heading: 0.0
- name: uav3
  leader: false
  initial_position:
  - -5.0
  - 6.0
  initial_heading: 0.0
  intercept_heading: 0.0
- name: uav4
  leader: false
  initial_position:
  - -5.0
  - -6.0
  initial_heading: 0.0
  intercept_heading: 0.0
- name: uav5
  leader: false
  initial_position:
  - -5.0
  - 10.0
  initial_heading: 0.0
  intercept_heading: 0.0
- name: uav6
  leader: false
  initial_position:
  - -5.0
  - -10.0
  initial_heading: 0.0
  intercept_heading: 0.0
- name: uav7
  leader: false
  initial_position:
  - -5.0
  - 14.0
  initial_heading: 0.0
  intercept_heading: 0.0
- name: uav8
  leader: false
  initial_position:
  - -5.0
  - -14.0
  initial_heading: 0.0
  intercept_heading: 0.0
- name: uav9
  leader: false
  initial_position:
  - -5.0
  - 18.0
  initial_heading: 0.0
  intercept_heading: 0.125
- name: uav10
  leader: false
  initial_position:
  - -5.0
  - -18.0
  initial_heading: 0.0
  intercept_heading: 0.25
- name: uav11
  leader: false
  initial_position:
  - -5.0
  - 22.0
  initial_heading: 0.0
  intercept_heading: 0.375
- name: uav12
  leader: false
  initial_position:
  - -5.0
  - -22.0
  initial_heading: 0.0
  intercept_heading: 0.5
- name: uav13
  leader: false
  initial_position:
  - -5.0
  - 26.0
  initial_heading: 0.0
  intercept_heading: 0.625
- name: uav14
  leader: false
  initial_position:
  - -5.0
  - -26.0
  initial_heading: 0.0
  intercept_heading: 0.75
- name: uav15
  leader: false
  initial_position:
  - -5.0
  - 30.0
  initial_heading: 0.0
  intercept_heading: 0.875
- name: uav16
  leader: false
  initial_position:
  - -5.0
  - -30.0
  initial_heading: 0.0
  intercept_heading: 1.0
- name: uav17
  leader: false
  initial_position:
  - -5.0
  - 34.0
  initial_heading: 0.0
  intercept_heading: 1.125
- name: uav18
  leader: false
  initial_position:
  - -5.0
  - -34.0
  initial_heading: 0.0
  intercept_heading: 1.25
- name: uav19
  leader: false
  initial_position:
  - -5.0
  - 38.0
  initial_heading: 0.0
  intercept_heading: 1.25
- name: uav20
  leader: false
  initial_position:
  - -5.0
  - -38.0
  initial_heading: 0.0
  intercept_heading: 1.25
- name: uav21
  leader: false
  initial_position:
  - -5.0
  - 42.0
  initial_heading: 0.0
  intercept_heading: 1.25
- name: uav22
  leader: false
  initial_position:
  - -5.0
  - -42.0
  initial_heading: 0.0
  intercept_heading: 1.25
- name: uav23
  leader: false
  initial_position:
  - -5.0
  - 46.0
  initial_heading: 0.0
  intercept_heading: 1.25
- name: uav24
  leader: false
  initial_position:
  - -5.0
  - -46.0
  initial_heading: 0.0
  intercept_heading: 1.25
- name: uav25
  leader: false
  initial_position:
  - -5.0
  - 50.0
  initial_heading: 0.0
  intercept_heading: 1.1
- name: uav26
  leader: false
  initial_position:
  - -5.0
  - -50.0
  initial_heading: 0.0
  intercept_heading: 0.95
- name: uav27
  leader: false
  initial_position:
  - -5.0
  - 54.0
  initial_heading: 0.0
  intercept_heading: 0.8
- name: uav28
  leader: false
  initial_position:
  - -5.0
  - -54.0
  initial_heading: 0.0
  intercept_heading: 0.65
- name: uav29
  leader: false
  initial_position:
  - -5.0
  - 58.0
  initial_heading: 0.0
  intercept_heading: 0.5
- name: uav30
  leader: false
  initial_position:
  - -5.0
  - -58.0
  initial_heading: 0.0
  intercept_heading: 0.35
- name: uav31
  leader: false
  initial_position:
  - -5.0
  - 62.0
  initial_heading: 0.0
  intercept_heading: 0.2
- name: uav32
  leader: false
  initial_position:
  - -5.0
  - -62.0
  initial_heading: 0.0
  intercept_heading: 0.05
- name: uav33
  leader: false
  initial_position:
  - -5.0
  - 66.0
  initial_heading: 0.0
  intercept_heading: 0.05
- name: uav34
  leader: false
  initial_position:
  - -5.0
  - -66.0
  initial_heading: 0.0
  intercept_heading: 0.05
- name: uav35
  leader: false
  initial_position:
  - -5.0
  - 70.0
  initial_heading: 0.0
  intercept_heading: 0.05
- name: uav36
  leader: false
  initial_position:
  - -5.0
  - -70.0
  initial_heading: 0.0
  intercept_heading: 0.05
- name: uav37
  leader: false
  initial_position:
  - -5.0
  - 74.0
  initial_heading: 0.0
  intercept_heading: 0.05
- name: uav38
  leader: false
  initial_position:
  - -5.0
  - -74.0
  initial_heading: 0.0
  intercept_heading: 0.05
- name: uav39
  leader: false
  initial_position:
  - -5.0
  - 78.0
  initial_heading: 0.0
  intercept_heading: 0.05
- name: uav40
  leader: false
  initial_position:
  - -5.0
  - -78.0
  initial_heading: 0.0
  intercept_heading: 0.05
- name: uav41
  leader: false
  initial_position:
  - -5.0
  - 82.0
  initial_heading: 0.0
  intercept_heading: 0.05
- name: uav42
  leader: false
  initial_position:
  - -5.0
  - -82.0
  initial_heading: 0.0
  intercept_heading: 0.05
- name: uav43
  leader: false
  initial_position:
  - -5.0
  - 86.0
  initial_heading: 0.0
  intercept_heading: 0.05
- name: uav44
  leader: false
  initial_position:
  - -5.0
  - -86.0
  initial_heading: 0.0
  intercept_heading: 0.05
- name: uav45
  leader: false
  initial_position:
  - -5.0
  - 90.0
  initial_heading: 0.0
  intercept_heading: 0.05
- name: uav46
  leader: false
  initial_position:
  - -5.0
  - -90.0
  initial_heading: 0.0
  intercept_heading: 0.05
- name: uav47
  leader: false
  initial_position:
  - -5.0
  - 94.0
  initial_heading: 0.0
  intercept_heading: 0.05
- name: uav48
  leader: false
  initial_position:
  - -5.0
  - -94.0
  initial_heading: 0.0
  intercept_heading: 0.05
- name: uav49
  leader: false
  initial_position:
  - -5.0
  - 98.0
  initial_heading: 0.0
  intercept_heading: 0.05
- name: uav50
  leader: true
  initial_position:
  - -5.0
  - -98.0
  initial_heading: 0.0
  intercept_heading: 0.05
limits:
  v_min: 0.8
  v_max: 3.0
  omega_max: 0.6
target:
  path:
    start:
    - 0.0
    - 0.0
    heading: 0.0
    segments:
    - length: 40.0
      curvature: 0.0
    - length: 50.0
      curvature: 0.025
    - length: 30.0
      curvature: 0.0
    - length: 40.0
      curvature: -0.03
    - length: 150.0
      curvature: 0.0
  nominal_speed: 1.0
  speed_changes:
  - time: 70.0
    speed: 1.2
    ramp: 10.0
  sensor_noise: 0.05
  sensor_rate: 10.0
  sensor_smoothing: 0.9
  estimator: alpha_beta
  estimator_acceleration: 0.1
planner:
  degree: 7
  segments: 25
  elevation: 2
  epsilon: 0.5
  intercept_aim: 0.05
  intercept_weight: 0.0
  separation_margin: 0.5
  pace_margin: true
  solver: sqp
  max_iterations: 3000
  tolerance: 1.0e-06
  optimality_tolerance: 0.001
  ipopt_memory: 20
  dense_samples: 20000
network:
  rate: 10.0
  topology: schedule
  schedule: []
  edge_probability: 0.5
  dropout_probability: 0.2
  delivery: sampled
  delay:
    seconds: 0.0
    max: null
    distribution: null
    mean: null
coordination:
  a: 1.75
  b: 4.25
  k: 0.6
  kp: 0.3
  ki: 0.03
  gamma_dot_max: 0.3
  gamma_ddot_max: 0.1
  gamma_dot_d_max: 0.25
  gamma_ddot_d_max: 0.1
  pace_law: paper
  pace_bandwidth: 2.0
tracker:
  k_x: 0.5
  k_y: 0.05
  k_theta: 0.6
simulator:
  integration_scheme: runge_kutta2
  max_step_size: 0.05
  accuracy: 0.0001
  use_error_control: false
  start_time: 0.0
  target_realtime_rate: 0.0
t_final: null
log_rate: 20.0
monitoring: null
faults: []
