# Paper Figs. 4-6: one contact crossing the planned path.
#
# The vehicle runs east along y = 3600 m through the upper bay; a contact heads north across
# its path at x = 1875 m (cell column 37, as in the paper's Fig. 5, where cells X = 37,
# Y = 70..72 become invalid). At first the contact is beyond the sonar's 400 m range: no
# re-plan (Fig. 4). Once detected and blocking the path, one simple re-plan, whose new path
# passes in front of the contact (Fig. 5). The contact keeps moving north and blocks that path
# too, so the strategy plans an alternate path to a point behind it, and from there a final
# plan to the goal (Fig. 6).
# Run it with `mtvsim run missions/obstacle_replan.yaml`; plot with `mtvsim plot <log>`.

mission: obstacle-replan
bathymetry: narragansett          # bundled 5 km x 5 km grid, 50 m cells

vehicle:
  model: mtv
  speed_knots: 5
  depth_ft: 20

start: {east_m: 700, north_m: 3600, heading_deg: 90}

legs:
  - {name: east, east_m: 2600, north_m: 3600, heading_deg: 90}

contacts:                         # truth; the planner learns of it only through the sonar
  # It waits in the water off the shore until 145.8 s, then is where a contact that left
  # (1875, 3200) at t = 0 would be (that point is land: a contact keeps to its draft's water).
  - {name: crosser, east_m: 1875, north_m: 3350, course_deg: 0, speed_knots: 2, radius_m: 50,
     start_time_s: 145.8}

sonar:
  range_m: 400                    # forward-looking, 400 m, 120 degrees, 1 Hz
  fov_deg: 120
  rate_hz: 1
  inflate_m: 50                   # belief-map margin around detected cells [m]

planner:
  algorithm: dstar-lite
  min_depth_m: 8
  predicted_motion: true          # also block the cells the tracked contact will sweep before
                                  # the vehicle gets there (beyond the paper; with `false` the
                                  # coarse velocity estimate often puts the point "behind" on
                                  # the wrong side and the run is a sequence of re-plans)
  alternate_behind_m: 150         # the alternate plan's goal: this far behind the contact [m]

time_limit_s: 2000
seed: 1
