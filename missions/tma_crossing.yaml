mission: tma-crossing
bathymetry: narragansett

vehicle:
  model: mtv
  speed_knots: 5
  depth_ft: 20

start: {east_m: 3400, north_m: 4200, heading_deg: 270}

legs:
  - {name: west, east_m: 600, north_m: 4200, heading_deg: 270}

contacts:
  - {name: crosser, east_m: 1018, north_m: 4782, course_deg: 135, speed_knots: 2,
     radius_m: 40}

sonar: {range_m: 400, fov_deg: 120, rate_hz: 1, inflate_m: 50}

passive_sonar:
  enabled: true
  range_m: 6000           # [m], heard at most this far
  rate_hz: 0.5            # one bearing per contact every 2 s
  bearing_sigma_deg: 1.0  # bearing noise, one standard deviation
  p50_range_m: 4000       # heard half the time at 4 km
  p_spread_m: 500

tma:
  enabled: true
  range_sigma_fraction: 0.2   # range sigma above 20 % of range: range it
  min_hold_s: 120             # first leg: hold the bearing this long
  turn_deg: 60                # course change of the TMA leg
  leg_duration_s: 200         # second leg's length
  max_legs_per_contact: 1
  min_contact_clearance_m: 500  # no TMA leg within 500 m of the estimate's track (+2 sigma)
  keep_out: true
  keep_out_radius_m: 50
  keep_out_sigma: 2
  keep_out_max_sigma_fraction: 0.15

planner: {algorithm: dstar-lite, min_depth_m: 8, predicted_motion: true}

time_limit_s: 2400
seed: 1
