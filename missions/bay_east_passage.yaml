# Up the East Passage of the real Narragansett Bay, past Newport, to the Newport (Pell) Bridge.
# Run it with `mtvsim run missions/bay_east_passage.yaml`; `mtvsim validate` prints every
# point in both forms (lat/lon and map metres).
# The map `narragansett-noaa` is georeferenced, so points are written as latitude and
# longitude ("41 26.7 N" text or decimal degrees); east_m/north_m work too. It is built from
# NOAA's coarse tidal-model mesh (nodes 0.5-1 km apart): NOT FOR NAVIGATION.

mission: bay-east-passage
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

time_limit_s: 4500
seed: 1
