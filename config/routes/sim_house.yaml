# Whole-house inspection of the default house: aisle 1 eastwards on its right line
# (y = 5.75 - 1.3/6 = 5.533), through the east end aisle (x 34-36, way points at x = 35, the
# laser alone steers there), aisle 2 westwards (centre 8.5; driving -x its right line is
# the north one, y = 8.5 + 1.2/6 = 8.7), monitoring points every 8 m. The robot turns in
# place at each corner (turn_in_place_yaw). Format: doc/ROUTES.md.
route:
  - {kind: aisle, start: [3.0, 5.75], end: [33.0, 5.75], width: 1.3, line: right,
     stops: [[6.0, 3.0], [14.0, 3.0], [22.0, 3.0]]}
  - {kind: transit, via: [[35.0, 5.533333333333333], [35.0, 8.7]]}
  - {kind: aisle, start: [33.0, 8.5], end: [3.0, 8.5], width: 1.2, line: right,
     stops: [[8.0, 3.0], [16.0, 3.0], [24.0, 3.0]]}
