# Default poultry house for composite_nav.sim (all lengths in metres, map frame).
# x along the aisles (0 = west end wall), y across (0 = south side wall, the one with
# the windows), z up.  4 layered-cage rows -> 3 aisles (1.2, 1.3, 1.2 m wide), a
# 0.9 m service passage along each side wall, 2 m end aisles and a 2 m cross aisle.
name: default_house
description: 36 x 11.5 m layer house, 4 cage rows, 3 aisles, windows on the south wall
length: 36.0
width: 11.5
ceiling_height: 3.0

row_defaults: {x_min: 2.0, x_max: 34.0, height: 1.9}
rows:                       # south to north
  - {name: row0, y_min: 0.9, y_max: 2.4}
  - {name: row1, y_min: 3.6, y_max: 5.1}
  - {name: row2, y_min: 6.4, y_max: 7.9}
  - {name: row3, y_min: 9.1, y_max: 10.6}
# aisle 0: y 2.4-3.6 (w 1.2, beside the windows), aisle 1: 5.1-6.4 (w 1.3), aisle 2: 7.9-9.1 (w 1.2)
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

# Standing water (drinker leaks along the cage bases, puddles in low spots).
# A scenario switches them on with water.enabled and picks zones by name prefix.
water_zones:
  # aisle 1 (y 5.1-6.4), first half: along the right (south, y = 5.1) cage base + puddles
  - {name: a1_strip_1, polygon: [[3.0, 5.1], [7.5, 5.1], [7.3, 5.62], [5.0, 5.75], [3.2, 5.55]]}
  - {name: a1_strip_2, polygon: [[8.3, 5.1], [12.6, 5.1], [12.4, 5.7], [10.0, 5.85], [8.5, 5.6]]}
  - {name: a1_strip_3, polygon: [[13.2, 5.1], [16.5, 5.1], [16.4, 5.5], [14.5, 5.65], [13.4, 5.45]]}
  - {name: a1_puddle_1, polygon: [[5.6, 5.7], [6.8, 5.75], [7.0, 6.15], [6.1, 6.3], [5.5, 6.05]]}
  - {name: a1_puddle_2, polygon: [[10.8, 5.9], [11.9, 5.85], [12.2, 6.25], [11.2, 6.38], [10.7, 6.2]]}
  # aisle 2 (y 7.9-9.1), second half (x 19-34)
  - {name: a2_strip_1, polygon: [[20.0, 7.9], [24.5, 7.9], [24.3, 8.45], [22.0, 8.55], [20.2, 8.3]]}
  - {name: a2_strip_2, polygon: [[25.2, 7.9], [29.8, 7.9], [29.6, 8.5], [27.0, 8.65], [25.4, 8.35]]}
  - {name: a2_puddle_1, polygon: [[27.5, 8.6], [28.8, 8.55], [29.0, 8.95], [28.0, 9.05], [27.4, 8.85]]}
  - {name: a2_strip_3, polygon: [[30.4, 7.9], [33.5, 7.9], [33.3, 8.35], [31.5, 8.5], [30.6, 8.3]]}
