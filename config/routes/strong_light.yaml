# Table I "strong light" route (scenario strong_light): aisle 0 of the default house
# (y 2.4-3.6, centre 3.0, 1.2 m wide, beside the south windows), driven east on the robot's
# left navigation line (y = 3.0 + 1.2/6 = 3.2), x 3 -> 16. Format: doc/ROUTES.md.
route:
  - {kind: aisle, start: [3.0, 3.0], end: [16.0, 3.0], width: 1.2, line: left}
