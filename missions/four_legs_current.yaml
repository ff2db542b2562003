# Fig. 11 of the paper: a mission with four objectives in a 3-knot current.
# From the upper bay down the East Passage to A (arrive heading south), B (west), C
# (south-west), D (south) and End (north-east). C lies north-east of B, so arriving there
# heading south-west takes a circuit; that circle comes from the planning lattice's required
# arrival heading, not from this file. A perfect measurement of the current is used in the
# MPC, as in the paper (mpc.current_model: measured). The planner knows the current
# (planner.cost: time): each lattice move costs its time at the ground speed the vehicle makes
# along it, and the turns are sized for the turn radius over the ground, so the first turn
# and C's circuit are ones the vehicle can fly in the 3 kn (with cost: distance C takes two
# circuits and the first minute leaves 35 m of cross-track).
# The time plan is flown any-angle (planner.smoothing: auto, the time cost's default):
# End reached at 5204 s (5520 s with smoothing: none), C still with one circuit.
mission: four-legs-in-a-current
bathymetry: narragansett
vehicle: {model: mtv, speed_knots: 5, depth_ft: 20}
start: {east_m: 1200, north_m: 4000, heading_deg: 90}
legs:
  - {name: A, east_m: 2700, north_m: 3000, heading_deg: 180}
  - {name: B, east_m: 2500, north_m: 1200, heading_deg: 270}
  - {name: C, east_m: 2900, north_m: 1700, heading_deg: 225}
  - {name: D, east_m: 2700, north_m: 500, heading_deg: 180}
  - {name: End, east_m: 3200, north_m: 2600, heading_deg: 45}
current: {speed_knots: 3, toward_deg: 45}   # uniform, flowing toward the north-east
planner: {min_depth_m: 8, shore_penalty: 1, cost: time}
mpc: {current_model: measured}
time_limit_s: 7000
seed: 1
