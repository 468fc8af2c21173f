# How robust is continuous monitoring to how the target changes speed, and to the initial
# coordination errors and gains? The paper's mission over the size of the target's speed
# change (a grid), with the time of the change, every vehicle's initial γ offset and the
# coordination gain a drawn at random in each run.
#
#   drake-mon sweep diagrams/campaign_speed_change.yaml -o out/speed_change
#
# Every varied field is an online one, so the 150 runs share one plan.
name: speed_change
description: The paper scenario over the target's speed change (size, time), initial γ and the gain a.
base: paper_3uav.yaml
parameters:
  - field: target.speed_changes[0].speed      # the speed after the change [m/s] (nominal 1)
    values: [0.8, 0.9, 1.1, 1.2, 1.3]
  - field: target.speed_changes[0].time       # when the ramp starts [s]
    distribution: uniform
    low: 50.0
    high: 90.0
  - field: vehicles[*].initial_gamma          # γ_i(0) [s], one draw per vehicle
    distribution: normal
    mean: 0.0
    std: 1.0
  - field: coordination.a                     # coupling gain of Eq. 13 [1/s²]
    distribution: loguniform
    low: 0.9
    high: 3.5
runs: 30                                      # per speed: 150 missions
master_seed: 20210602
plot:
  x: target.speed_changes[0].speed
