# Which loss can the fleet survive, and when? diagrams/lost_uav.yaml (3 UAVs watching a target
# that stops for 40 s at t ≈ 205 s) with one vehicle lost: each of the three in turn (uav3
# is the only leader: uav1, sensor: true, then takes its role), at eight times from the first
# intercept to the stop's end. The summary figure gives the share of runs that met every
# instant left, against the time of the loss.
#
#   drake-mon sweep diagrams/campaign_faults.yaml -o out/faults
#
# The fault is an online field (Problem 1 does not read it): the 24 runs share one plan.
name: faults
description: lost_uav.yaml over the lost vehicle and the time of its loss.
base: lost_uav.yaml
parameters:
  - field: faults[0].vehicle                 # the vehicle lost (a text grid)
    choices: [uav1, uav2, uav3]
  - field: faults[0].at                      # when it is lost [s clock]
    linspace: [60.0, 250.0, 8]
runs: 1                                      # deterministic given the seed: one run each
master_seed: 20261224
plot:
  x: faults[0].at
