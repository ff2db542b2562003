# Monte-Carlo validation of risk-bounded planning (issue 20), closed loop: the vehicle flies
# missions/risk/ridge_crossing.yaml over drawn true bottoms, under four planner settings.
#
#   mtvsim campaign missions/campaigns/risk_mc.yaml -o /tmp/risk_mc --jobs 2
#   python bench/risk_campaign.py --from-campaign /tmp/risk_mc      # the grounding table
#
# Each run's truth is drawn around the chart from the planner's own depth sigma
# (true_depth_draw: 1 m, correlation length 25 m); only the world sees it. Run i flies bound
# i mod 4 on drawn bottom i // 4: true_depth_draw.seed is a paired_seed, one per replicate,
# the same under every bound, so the four settings meet the same 200 bottoms (paired).
# A bound of 0 is the distance-only plan. The grounding rate of bound P must be at most 1 - P
# within its binomial 95 % (Clopper-Pearson) interval.

campaign: risk-mc
mission: ../risk/ridge_crossing.yaml
runs: 800                 # 4 bounds x 200 drawn bottoms
seed: 20261215
timeout_s: 300            # wall-clock limit per run [s]

parameters:
  draw:                   # the true bottom: one seed per replicate (run // 4)
    path: true_depth_draw.seed
    distribution: paired_seed
  bound:                  # planner.risk.min_success_probability (0 = distance-only)
    path: planner.risk.min_success_probability
    distribution: grid
    values: [0.0, 0.9, 0.99, 0.999]

metrics:
  - sim_time_s
  - path_length_m
  - min_water_under_keel_m
  - cross_track_rms_m
  - predicted_success_probability
