# Scenario nominal: aisle 1 of the default house (centre 5.75, 1.3 m wide), driven east on
# the right navigation line, x 3 -> 16. Format: doc/ROUTES.md.
route:
  - {kind: aisle, start: [3.0, 5.75], end: [16.0, 5.75], width: 1.3, line: right}
