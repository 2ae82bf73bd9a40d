# Table I "waterlogged" route in the waterlogged house (scenario waterlogged_wide): aisle 1
# (y 5.1-7.3, centre 6.2, 2.2 m wide), driven east on the right navigation line
# (y = 6.2 - 2.2/6 = 5.833), x 3 -> 16. Format: doc/ROUTES.md.
route:
  - {kind: aisle, start: [3.0, 6.2], end: [16.0, 6.2], width: 2.2, line: right}
