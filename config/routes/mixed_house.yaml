# Scenario mixed_house: aisle 0 east on its left line (y 3.2, sun patches), through the
# cross aisle (x 17-19, way points on its middle x = 18) into aisle 2 (centre 8.5, standing
# water), east on its right line (y = 8.5 - 1.2/6 = 8.3). Format: doc/ROUTES.md.
route:
  - {kind: aisle, start: [3.0, 3.0], end: [16.0, 3.0], width: 1.2, line: left}
  - {kind: transit, via: [[18.0, 3.2], [18.0, 8.3]]}
  - {kind: aisle, start: [20.0, 8.5], end: [33.0, 8.5], width: 1.2, line: right}
