# How much communication delay does the time coordination tolerate? The paper's mission
# (Section VI, paper_3uav.yaml) with every message delayed by τ, 0 to 1.4 s, 4 runs each.
#
#   drake-mon sweep diagrams/campaign_delay.yaml -o out/delay [--workers N]
#
# Beyond the paper (its assumption 2 is no delay). The runs use continuous delivery — each
# vehicle hears its neighbours' γ_j(t − τ), the delay system whose exact margin τ* and
# Lyapunov–Krasovskii margin τ_cert `drake-mon verify` computes (drake_mon.analysis.delay);
# both are marked on the summary figure, with ‖x_TC‖ against τ in a third panel. No packet
# loss (chosen), so that every run flies the complete graph whose margin is marked:
# τ* = 1.08 s at the paper's gains. τ = 1.3 s is 1.2 τ*. The paper's sampled delivery
# dead-reckons each message from its stamp and is not the system of these margins.
# Runs differ by their seed (sensor noise); common_seeds gives run r of every delay the
# same seed.
name: delay
description: The paper scenario over a communication delay of 0–1.4 s (continuous delivery).
base: paper_3uav.yaml
fixed:
  network.dropout_probability: 0.0
fixed_choices:
  network.delivery: continuous
parameters:
  - field: network.delay.seconds
    linspace: [0.0, 1.4, 15]     # 0, 0.1, ..., 1.4 s
runs: 4                          # per delay: 60 missions
master_seed: 20260026
common_seeds: true
save_logs: false
plot:
  x: network.delay.seconds
