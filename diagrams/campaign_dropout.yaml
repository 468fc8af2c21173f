# How robust is continuous monitoring to packet loss? The paper's mission (Section VI,
# paper_3uav.yaml) over the dropout probability of every link, 0 to 0.9, 20 runs each.
#
#   drake-mon sweep diagrams/campaign_dropout.yaml -o out/dropout [--workers N]
#
# The runs vary only online parameters (the network), so they share one plan, computed once
# (and cached in OUT/plans/). Each run draws its own seed for the sensor noise and the network
# from SeedSequence(master_seed); common_seeds gives run r of every dropout level the same
# seed, so the levels differ only in the dropout probability (common random numbers).
name: dropout
description: The paper scenario over the packet dropout probability 0–0.9.
base: paper_3uav.yaml
parameters:
  - field: network.dropout_probability
    linspace: [0.0, 0.9, 10]     # 0, 0.1, ..., 0.9
runs: 20                         # per dropout level: 200 missions
master_seed: 20210601
common_seeds: true
save_logs: false
plot:
  x: network.dropout_probability
  mu_window: 5.0                 # T [s] of the PE condition (9) on the figure's second axis
