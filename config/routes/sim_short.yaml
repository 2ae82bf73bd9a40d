# Short run for the live-loop rostest (test/rostest/sim_loop.test): aisle 1 of the default
# house, right navigation line (y = 5.533), x 3 -> 9, no stops.
route:
  - kind: aisle
    start: [3.0, 5.75]
    end: [9.0, 5.75]
    width: 1.3
    line: right
