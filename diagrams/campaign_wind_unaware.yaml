# How much wind can the paper's mission take, planned as in still air (the ablation of diagrams/campaign_wind.yaml)?
# The fixed-wing paper mission in a steady wind of 0 … 1 v_min (v_min = 0.8 m/s) from a random
# direction, with gusts (σ = 0.1 m/s, L = 50 m), one still-air plan for every run.
#
#   drake-mon sweep diagrams/campaign_wind_unaware.yaml -o out/wind_unaware
#
# The share of intercepts met against wind.speed / v_min is summary.csv's, per speed;
# benchmarks/RESULTS.md ("Issue 38") compares the two campaigns. A run whose wind makes an
# intercept or final position unreachable over the air fails to plan (counted as raised).
name: wind_unaware
description: The fixed-wing paper mission over wind speed (0–1 v_min) and direction, still-air plans.
base: paper_3uav_wind.yaml
fixed_choices:
  wind.planning: unaware
parameters:
  - field: wind.speed                  # [m/s]: 0, 0.2, 0.4, 0.6, 0.8, 1.0 × v_min
    values: [0.0, 0.16, 0.32, 0.48, 0.64, 0.8]
  - field: wind.direction              # [rad] toward which it blows, uniform
    distribution: uniform
    low: -3.141592653589793
    high: 3.141592653589793
runs: 10                               # per speed: 60 missions
master_seed: 20261224
common_seeds: true
save_logs: false
plot:
  x: wind.speed
