# Simulator default house (config/houses/default_house.yaml), scenario nominal: aisle 1
# (y 5.1-6.4, centre 5.75, width 1.3 m), driven +x on the right navigation line
# (y = 5.75 - 1.3/6 = 5.533), from x 3 to 16 (the cross aisle starts at x 17), with two
# monitoring points. Format: doc/ROUTES.md.
route:
  - kind: aisle
    start: [3.0, 5.75]
    end: [16.0, 5.75]
    width: 1.3
    line: right
    stops: [[4.0, 2.0], [9.0, 2.0]]   # [along m, dwell s]
