# Target motion analysis on a crossing: a contact is heard on passive bearings long before the
# active sonar can see it; the vehicle flies one TMA leg to range it, then returns to its route.
#
# The vehicle crosses the lower bay eastward along y = 600 m. The contact comes down from the
# middle channel (3200, 3000) on course 200 deg at 3 knots, towards the vehicle's track: first
# heard at about 3.4 km, beyond the 400 m active sonar by far. On a straight course its range
# cannot be found from bearings (bearings-only observability); after `min_hold_s` the TMA
# policy turns the vehicle `turn_deg` to the side that costs the route least (here port: the
# starboard point would be off the map), holds that course `leg_duration_s`, and returns to the
# route. The log's /passive/bearings, /tma/estimates and /tma/legs record the bearings, the
# estimate with its covariance (and the true range beside it) and the TMA leg.
# Run it with `mtvsim run missions/tma_crossing.yaml`.
#
# Measured (seed 1), TMA on vs the same mission with `tma.enabled: false`:
#   first heard at 540 s (the island hides the contact before); TMA leg 660-960 s, port
#   range error / range sigma:   t = 800 s   3.3 % / 14 %   vs  4.9 % / 21 %
#                                t = 1000 s  0.6 % / 3.4 %  vs  5.2 % / 18 %
#                                t = 1500 s  0.2 % / 0.5 %  vs  5.4 % / 9.6 %
#   time to the leg 1845 s vs 1612 s (+233 s); path 4749 m vs 4149 m (+600 m);
#   minimum separation 369 m vs 1047 m (the only feasible side turns towards the contact).
# The route without TMA is not straight (it jogs round the island's tip), which is why its
# range is partly observable too; on a straight route it is not (tests/test_sensing_bearings_only.py).

mission: tma-crossing
bathymetry: narragansett

vehicle:
  model: mtv
  speed_knots: 5
  depth_ft: 20

start: {east_m: 600, north_m: 600, heading_deg: 90}

legs:
  - {name: east, east_m: 4600, north_m: 600, heading_deg: 90}

contacts:
  - {name: crosser, east_m: 3200, north_m: 3000, course_deg: 200, speed_knots: 3,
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

planner: {algorithm: dstar-lite, min_depth_m: 8, predicted_motion: true}

time_limit_s: 3000
seed: 1
