# Paper Fig. 10: re-planning around a contact moving north along the 2500 m east meridian.
#
# The vehicle crosses the upper bay eastward along y = 4000 m; the contact comes up the
# x = 2500 m meridian (open water from y = 500 to 4400 m) at 2 knots, on a collision course.
# Several plans follow one another: first a path in front of the contact, then, as the
# contact keeps closing it, a path behind it, and a final plan to the goal. With
# `predicted_motion` the planner also blocks the cells the tracked contact will sweep before
# the vehicle gets there (beyond the paper).
# Run it with `mtvsim run missions/moving_obstacle.yaml`; plot with `mtvsim plot <log>`.

mission: moving-obstacle
bathymetry: narragansett

vehicle:
  model: mtv
  speed_knots: 5
  depth_ft: 20

start: {east_m: 1300, north_m: 4000, heading_deg: 90}

legs:
  - {name: east, east_m: 3300, north_m: 4000, heading_deg: 90}

contacts:
  - {name: northbound, east_m: 2500, north_m: 3550, course_deg: 0, speed_knots: 2,
     radius_m: 50}

sonar:
  range_m: 400
  fov_deg: 120
  rate_hz: 1
  inflate_m: 50
  track_velocity: edges     # the centroid fit runs with the partial view: 0.66 m/s east here

planner:
  algorithm: dstar-lite
  min_depth_m: 8
  predicted_motion: true
  alternate_behind_m: 100
  alternate_pick: soonest   # the nearest cell 100 m behind the contact: reached without a loop

time_limit_s: 2000
seed: 1
