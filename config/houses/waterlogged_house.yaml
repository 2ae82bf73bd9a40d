# Waterlogged house for the paper's Table I waterlogged row: the default house with aisle 1
# widened to 2.2 m (the paper's robot drifted 0.325 m at most, more than a 1.3 m aisle leaves
# a Jackal; doc/CALIBRATION.md).
name: waterlogged_house
description: 36 x 12.4 m layer house, 4 cage rows, 3 aisles (aisle 1 2.2 m wide), windows on the south wall
length: 36.0
width: 12.4
ceiling_height: 3.0

row_defaults: {x_min: 2.0, x_max: 34.0, height: 1.9}
rows:                       # south to north
  - {name: row0, y_min: 0.9, y_max: 2.4}
  - {name: row1, y_min: 3.6, y_max: 5.1}
  - {name: row2, y_min: 7.3, y_max: 8.8}
  - {name: row3, y_min: 10.0, y_max: 11.5}
# aisle 0: y 2.4-3.6 (w 1.2, beside the windows), aisle 1: 5.1-7.3 (w 2.2), aisle 2: 8.8-10.0 (w 1.2)
cross_aisles:
  - {x_min: 17.0, x_max: 19.0}

windows:                    # on the south wall (y = 0)
  wall: south
  x_start: 3.5
  x_end: 32.5
  spacing: 3.0
  width: 1.4
  z_min: 1.1
  z_max: 2.5
sun: {elevation_deg: 27.0, azimuth_deg: 25.0}   # azimuth: from the wall normal towards +x

lights:                     # hanging lamps over aisles and passages
  height: 2.7
  spacing: 4.0
  x_start: 2.5
  x_end: 33.5
  length: 1.2
  over: [aisles, passages]

cage:
  base_height: 0.16         # dark base strip / manure belt at the floor junction
  tiers: 3
  tier_height: 0.52
  trough_height: 0.09
  wire_spacing: 0.025
  post_spacing: 1.5
  bird_density: 0.8
  mesh_albedo: 0.5
  interior_albedo: 0.11
  trough_albedo: 0.5
  base_albedo: 0.09
  texture_seed: 11

floor:
  albedo: 0.56
  color_bgr: [0.97, 1.0, 1.03]
  texture_res: 0.02
  mottle: 0.10
  grain: 0.04
  stains: 60
  texture_seed: 7

# Standing water in aisle 1 (drinker leaks along its south cage base, puddles in low spots):
# the default house's a1_* zones, with their inner edge and the puddles 0.3 m further north,
# where the right navigation line of the wider aisle lies (y = 6.2 - 2.2/6 = 5.833 instead of
# 5.533). A scenario switches them on with water.enabled.
water_zones:
  - {name: a1_strip_1, polygon: [[3, 5.1], [7.5, 5.1], [7.3, 5.92], [5, 6.05], [3.2, 5.85]]}
  - {name: a1_strip_2, polygon: [[8.3, 5.1], [12.6, 5.1], [12.4, 6], [10, 6.15], [8.5, 5.9]]}
  - {name: a1_strip_3, polygon: [[13.2, 5.1], [16.5, 5.1], [16.4, 5.8], [14.5, 5.95], [13.4, 5.75]]}
  - {name: a1_puddle_1, polygon: [[5.6, 6], [6.8, 6.05], [7, 6.45], [6.1, 6.6], [5.5, 6.35]]}
  - {name: a1_puddle_2, polygon: [[10.8, 6.2], [11.9, 6.15], [12.2, 6.55], [11.2, 6.68], [10.7, 6.5]]}
