# Up the West Passage of the real Narragansett Bay to Dutch Island, meeting a boat coming
# down the passage. Run it with `mtvsim run missions/bay_west_passage.yaml`.
# Points are decimal degrees here (the East Passage example writes "41 26.64 N" text); both
# read the same way. The map `narragansett-noaa` is built from NOAA's coarse tidal-model
# mesh (nodes 0.5-1 km apart): NOT FOR NAVIGATION.

mission: bay-west-passage
bathymetry: narragansett-noaa

vehicle:
  model: mtv
  speed_knots: 5
  depth_ft: 20

start: {lat: 41.44576, lon: -71.41846, heading_deg: 0}            # West Passage mouth

legs:
  - {name: west-passage, lat: 41.46196, lon: -71.41728, heading_deg: 0}    # off Bonnet Point
  - {name: dutch-island, lat: 41.52049, lon: -71.40175, heading_deg: 0}    # north of Dutch Island

contacts:                        # a boat coming down the West Passage at 2 kn
  - {name: boat, lat: "41 31.77 N", lon: "71 24.105 W", course_deg: 190, speed_knots: 2,
     radius_m: 40}

planner:
  algorithm: dstar-lite
  min_depth_m: 8
  shore_penalty: 1

time_limit_s: 4000
seed: 1
