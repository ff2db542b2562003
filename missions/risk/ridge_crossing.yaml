# The base mission of the risk Monte Carlo (missions/campaigns/risk_mc.yaml, issue 20): cross
# an uncertain ridge. Chart: missions/risk/risk_ridge.npz (tools/make_risk_ridge.py): 20 m
# water, 25 m cells, a 100 m wide north-south ridge at east 750-850 m, charted 8.6 m deep on
# the line north = 600 m and 2 m deeper per 100 m off it. The vehicle needs 8.0 m (6.1 m
# operating depth + 1.9 m keel clearance). The chart's depth sigma is 1 m everywhere.
#
# true_depth_draw makes the world's bottom chart + 1 m x a Gaussian field (correlation length
# 25 m, one cell); the vehicle's chart stays the file. The shortest route runs straight over
# the crest; with planner.risk.min_success_probability the plan crosses farther north or south.
# The sonar does not report shoals (report_shoals: false), so the plan alone decides where the
# vehicle crosses (no re-plan around a drawn shoal it sees); with nothing else to see it scans
# at 0.1 Hz, to keep a run cheap.
#
#   mtvsim run missions/risk/ridge_crossing.yaml -o /tmp/ridge.h5

mission: ridge-crossing
bathymetry: risk_ridge.npz
true_depth_draw: {seed: 0, correlation_m: 25}
vehicle: {model: mtv, speed_knots: 5, depth_ft: 20, keel_clearance_m: 1.904}
start: {east_m: 450, north_m: 600, heading_deg: 90}
legs:
  - {name: east, east_m: 1150, north_m: 600, heading_deg: 90}
arrival_radius_m: 100     # done well past the ridge (a run is cheap: ~1 s of CPU)
planner:
  min_depth_m: 8
  rate_hz: 0.05           # periodic re-plans every 20 s
  risk: {min_success_probability: 0.99, model: constant, depth_sigma_m: 1.0}
sonar: {report_shoals: false, rate_hz: 0.1}
time_limit_s: 600
