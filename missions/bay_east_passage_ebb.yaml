# The East Passage mission (bay_east_passage.yaml) flown against the ebb: NOAA's CATS tidal
# current pattern for the bay, scaled to the harmonic prediction of the Quonset Point current
# station, for a start 50 min before the peak ebb of 2026-06-01 (0.47 kn at Quonset Point).
# Run it with `mtvsim run missions/bay_east_passage_ebb.yaml`. NOT FOR NAVIGATION.

mission: bay-east-passage-ebb
bathymetry: narragansett-noaa   # the real lower bay, 50 m cells (tools/make_narragansett_noaa.py)

vehicle:
  model: mtv
  speed_knots: 5
  depth_ft: 20

start: {lat: "41 26.64 N", lon: "71 22.67 W", heading_deg: 0}   # the mouth, Beavertail abeam

legs:                              # mid-channel points; headings are grid (≈ true) north based
  - {name: castle-hill, lat: "41 27.88 N", lon: "71 22.09 W", heading_deg: 45}    # off Castle Hill
  - {name: fort-adams, lat: "41 28.80 N", lon: "71 21.09 W", heading_deg: 0}      # off Fort Adams
  - {name: newport-bridge, lat: "41 30.31 N", lon: "71 20.98 W", heading_deg: 0}  # under the bridge

planner:
  algorithm: dstar-lite
  min_depth_m: 8
  shore_penalty: 1

current: {model: tidal, start_utc: "2026-06-01T23:00:00Z"}   # tide phase: ebb

time_limit_s: 4500
seed: 1
