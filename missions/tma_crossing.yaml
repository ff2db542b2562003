# Target motion analysis on a crossing: a contact is heard on passive bearings long before the
# active sonar can see it; the vehicle flies one TMA leg to range it, then returns to its route.
#
# The vehicle crosses the lower bay eastward along y = 600 m. The contact comes down from the
# middle channel (3200, 3000) on course 200 deg at 3 knots, towards the vehicle's track: first
# heard at about 3.4 km, beyond the 400 m active sonar by far. On a straight course its range
# cannot be found from bearings (bearings-only observability); after `min_hold_s` the TMA
# policy turns the vehicle `turn_deg` for `leg_duration_s` to the side that costs the route
# least among the sides that keep `min_contact_clearance_m` from the contact's estimated track
# inflated by 2 sigma towards own-ship (or, when the estimate is that uncertain already, do
# not close on it), then returns to the route. Here the port side (towards the contact, the
# cheaper and the better ranging leg) is refused, so the vehicle turns to starboard, into the
# open water south of the route; a leg of 300 s would put the starboard point off the map,
# hence 200 s. The log's /passive/bearings, /tma/estimates and /tma/legs record the bearings,
# the estimate with its covariance (and the true range beside it) and the TMA leg; `mtvsim plot`
# draws them on the map and in tma.png. Run it with `mtvsim run missions/tma_crossing.yaml`.
#
# Measured (seed 1), TMA on vs the same mission with `tma.enabled: false`:
#   first heard at 540 s (the island hides the contact before); at 664 s both sides close on
#   the inflated estimate (port -1445 m, starboard -572 m: tma:skipped); at 674 s starboard
#   to 151 deg for 200 s (+339 m added to the route)
#   range error / range sigma:   t = 1000 s  12.6 % / 12.3 %  vs  2.9 % / 13.8 %
#                                t = 1200 s   2.5 % /  4.7 %  vs  3.6 % / 11.3 %
#                                t = 1500 s   1.0 % /  2.8 %  vs  0.8 % /  9.7 %
#   within 5 % of range for good from 1174 s vs 1184 s
#   time to the leg 1803 s vs 1624 s (+179 s); path 4641 m vs 4178 m (+463 m);
#   minimum separation 941 m vs 1092 m (369 m when the TMA leg turned port, before the rule).
# The opening (starboard) leg changes own-ship's velocity across the line of sight by about a
# quarter of what the port leg would, so it ranges more slowly: the estimator's confidence
# (sigma) improves more than its error, which the route's jog round the island already helps.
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
