# The mission of Section VI of Tabasso, Kielas-Jensen, Cichella et al.: 3 UAVs, vehicle 3 the
# leader, t_f = 150 s, Δ = 50 s, d_safe = 1.5 m, the target speeding up at t = 70 s.
#
# Values given by the paper are marked (paper). Everything marked (chosen) the paper does not
# give; it is chosen so that the mission is physically sensible and feasible:
# - The scene is a scaled-down small-UAV scene (speeds of a few m/s, a few hundred metres) so
#   that the paper's d_safe = 1.5 m is a constraint that matters near the start, where the
#   UAVs fly close together.
# - The target drives along a road (lines and arcs) at 1 m/s and speeds up by 15 % over 30 s
#   from t = 70 s: within γ̇_d,max = 0.25, so the speed-up is one the coordination can absorb
#   (Remark 4).
# - UAV limits: v ∈ [0.8, 3] m/s, |ω| ≤ 0.6 rad/s; the planner shrinks them by (1 ± γ̇_i,max)
#   so that the plan stays flyable at any pace allowed by (4).
#
# Theorem 1. The online values marked (chosen, Theorem 1) — initial virtual times, pace-law
# gains, sensor smoothing, size and ramp of the speed-up — are chosen so that the flown mission
# stays inside the bounds the theorem speaks of: (4) |γ̇_i − 1| ≤ 0.3, (5) |γ̈_i| ≤ 0.1,
# (17) |γ̇_d − 1| ≤ 0.25, (18) |γ̈_d| ≤ 0.1, for this seed and for seeds 0–9 (worst |γ̈_i| 0.094,
# |γ̈_d| 0.068), while Figs. 3–8 still show what the paper describes. What this costs:
# - The initial coordination error is 0.03 s, not a visible fraction of a second: at t = 0
#   (γ̇ = χ_I = 1) Eq. 13 gives |γ̈_i(0)| = a|Σ_j (γ_i − γ_j)|, so with a = 1.75 bound (5) allows
#   Σ_j |γ_i − γ_j| ≤ 0.057 s. (The previous values, 0.25/−0.15/0 s, gave |γ̈| = 1.06 at t = 0.)
# - A 20 % speed-up, or the previous 10 s ramp, kp = 0.3, ki = 0.03, smoothing 0.9, gave
#   |γ̈_i| ≈ 0.19 after the speed change: the graph switches (20 % loss) move the coupling term
#   by a|γ_i − γ_j| while the fleet is spread by the acceleration; the slower ramp keeps the
#   spread small, and ki = 0.05 keeps the leaders' lag γ̈_t/ki behind the accelerating target
#   (hence the intercept miss) small.
# What cannot be chosen inside Theorem 1 with the paper's own values: (32) is infeasible for
# a = 1.75, b = 4.25, k = 0.6 on every network (M₁₁ ≥ 0 needs bk/a < γ̄_λ ≤ (a/b)nμ, i.e.
# k < (a/b)²nμ ≤ 0.51), and (20) fails for every gain (κ₁ ≥ 1, so it needs γ̈_d,max = 0.1 <
# γ̇_i,max − γ̇_d,max = 0.05). `drake-mon run` reports both in its verdict.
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
