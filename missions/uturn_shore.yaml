# The tightest reversal the planner allows, next to the west shore of the West Passage.
# The vehicle heads north 350 m off the shore and must come back south along it, 100 m off.
# With the default turn model (planner.turn_model: radius) each 45° heading change is held
# for as long as the MTV's turn radius at this speed needs (R = V / r_max, about 98 m at
# 5 kn), so the U-turn is flown on the planned curve; with turn_model: paper (one 45°
# change per 50 m cell) the same U-turn overshoots the return leg by about 60 m at 5 kn.
# tests/test_sim_turns.py flies it at 2.5, 5 and 7 kn, moving the start to the tightest
# reversal of each speed.
mission: uturn-shore
bathymetry: narragansett
vehicle: {model: mtv, speed_knots: 5, depth_ft: 20}
start: {east_m: 725, north_m: 725, heading_deg: 0}
legs:
  - {name: back, east_m: 425, north_m: 625, heading_deg: 180}
planner: {min_depth_m: 8}
time_limit_s: 1500
seed: 1
