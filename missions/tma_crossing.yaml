# Target motion analysis on a collision-course crossing: a contact is heard on passive
# bearings long before the active sonar can see it; the vehicle flies one TMA leg to range it,
# and plans past the contact's estimate before the active sonar detects it.
#
# The vehicle crosses the open water north of the islands westward along y = 4200 m. The
# contact comes down from the north-west (1018, 4782) on course 135 deg at 2 knots, on a
# collision course (its bearing barely moves): heard at once at 2.5 km, far beyond the 400 m
# active sonar. On a straight course its range cannot be found from bearings (bearings-only
# observability). After `min_hold_s` the TMA policy looks for a leg of `turn_deg` for
# `leg_duration_s` to the side that costs the route least among the sides that keep
# `min_contact_clearance_m` from the contact's estimated track inflated by 2 sigma towards
# own-ship (or, when the estimate is that uncertain already, do not close on it). Here the
# starboard point is on the land to the north and the port leg closes on the vague estimate,
# so the leg is skipped (tma:skipped) until the port leg stops closing on it. Once the range
# sigma is within `keep_out_max_sigma_fraction` of the range, the estimate joins the contact
# picture (tma:keep-out): a disc of `keep_out_radius_m` + `keep_out_sigma` position sigmas,
# which the planner sees as the contact's predicted sweep (after the TMA leg) and the MPC as
# a keep-out contact, until the active sonar tracks the contact (tma:keep-out-end). The log's
# /passive/bearings, /tma/estimates and /tma/legs record the bearings, the estimate with its
# covariance (and the true range beside it) and the TMA leg; `mtvsim plot` draws them on the
# map and in tma.png. Run it with `mtvsim run missions/tma_crossing.yaml`; the table below is
# `python bench/tma_campaign.py crossing`.
#
# Measured (seed 1), TMA on vs the same mission with `tma.enabled: false` (keep-out on in both):
#   heard at 0 s; on: tma:skipped 120 s, port TMA leg to 210 deg at 526 s (+329 m), keep-out
#   at 562 s (range 500 m +- 74 m, disc 198 m), final plan with it at 726 s, first active
#   detection 766 s. Off: first active detection 600 s, keep-out only at 672 s (266 m away).
#   range error / range sigma [% of range]:   on              off
#     t = 300 s                               55.5 / 38.1     55.5 / 38.1   (same bearings)
#     t = 550 s                                7.9 / 27.9     22.9 / 35.5
#     t = 600 s                                0.2 /  3.6     19.6 / 32.1
#     t = 650 s                                1.4 /  1.9      0.9 /  9.1
#   heard -> range within 20 % for good:  556 s vs 628 s
#   arrival 1269 s vs 1191 s (+79 s); path 3269 m vs 3065 m (+204 m); largest distance from
#   the route 402 m vs 304 m; minimum separation 314 m vs 186 m.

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
