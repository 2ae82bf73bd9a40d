# Localizer settings for long featureless aisles (roslaunch composite_nav localizer.launch
# params:=$(find composite_nav)/config/localizer_aisle.yaml). Measured against amcl with
# make bench (scripts/bench_amcl.sh, doc/LOCALIZER.md "Against amcl"): on every scenario bag
# and prior it is at least as accurate as amcl on every axis. Not the default: the product
# likelihood's sharper posterior is what the state machine and the recovery thresholds were
# set for (with these settings the synthetic-aisle ellipse stays above converged_xy_std and
# the kidnap recovery does not trigger; on the scenario bags the filter stays Initializing, so
# it updates on every scan (1.3-2.2x amcl's CPU per scan) and the fusion does not count its
# match score; see doc/LOCALIZER.md).
laser_cube_sum: true            # amcl's scan weight 1 + sum p^3: along-aisle beams that disagree with the map cannot outvote odometry
low_variance_resampling: true   # with flat weights multinomial resampling random-walks the estimate along the aisle
init_likelihood_power: 0.5
