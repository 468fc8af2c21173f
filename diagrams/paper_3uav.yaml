# The mission of Section VI of Tabasso, Kielas-Jensen, Cichella et al.: 3 UAVs, vehicle 3 the
# leader, t_f = 150 s, Δ = 50 s, d_safe = 1.5 m, the target speeding up at t = 70 s.
#
# Values given by the paper are marked (paper). Everything marked (chosen) the paper does not
# give; it is chosen so that the mission is physically sensible and feasible:
# - The scene is a scaled-down small-UAV scene (speeds of a few m/s, a few hundred metres) so
#   that the paper's d_safe = 1.5 m is a constraint that matters near the start, where the
#   UAVs fly close together.
# - The target drives along a road (lines and arcs) at 1 m/s and speeds up by 20 % at t = 70 s:
#   within γ̇_d,max = 0.25, so the speed-up is one the coordination can absorb (Remark 4).
# - UAV limits: v ∈ [0.8, 3] m/s, |ω| ≤ 0.6 rad/s; the planner shrinks them by (1 ± γ̇_i,max)
#   so that the plan stays flyable at any pace allowed by (4).
name: paper_3uav
description: Section VI of the paper — 3 UAVs, vehicle 3 the leader, target speeds up at 70 s.
t_f: 150.0            # (paper)
delta: 50.0           # (paper)
d_safe: 1.5           # (paper)
random_seed: 7        # (chosen) seeds θ_i, the sensor noise and the network
vehicles:
  # (chosen) start poses: in line abreast 4 m apart behind the target's start, heading along
  # the road; final poses for UAVs 1 and 2 ahead of the target's final nominal position.
  # initial_gamma and initial_pose_offset give the initial coordination and tracking errors
  # of Figs. 5 and 7 (chosen values, small enough for bound (4), as Theorem 1's (20) asks).
  - name: uav1
    initial_position: [-12.0, 4.0]
    initial_heading: 0.0
    final_position: [170.0, 60.0]
    final_heading: 1.2
    initial_gamma: 0.25
    initial_pose_offset: [-1.0, 1.0, 0.1]
  - name: uav2
    initial_position: [-12.0, 0.0]
    initial_heading: 0.0
    final_position: [175.0, 40.0]
    final_heading: 1.2
    initial_gamma: -0.15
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
    - {time: 70.0, speed: 1.2, ramp: 10.0}  # (paper: speeds up at 70 s; size and ramp chosen)
  sensor_noise: 0.05   # (chosen) m, a good ground-target tracker
  sensor_rate: 10.0    # (chosen) Hz
  sensor_smoothing: 0.9   # (chosen) α-β tracker: keeps sensor noise out of γ̈_d (bound 18)
planner:               # (chosen)
  degree: 7
  segments: 6
  elevation: 4
  epsilon: 0.5         # m: inside a small sensor footprint
  solver: snopt        # (chosen) SNOPT plans this in ~1.5 s, IPOPT (the package default,
                       # L-BFGS without Hessian in Drake) in ~30 s: benchmarks/RESULTS.md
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
  kp: 0.3              # (chosen) pace law Eq. 23, stabilizing sign: γ_i locks onto γ_t in
  ki: 0.03             # (chosen)   ~10 s without saturating γ̇_d for long (bound 17)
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
