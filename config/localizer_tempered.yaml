# Localizer tempered while tracking (roslaunch composite_nav localizer.launch
# params:=$(find composite_nav)/config/localizer_tempered.yaml). While Tracking, an update over
# one normal odometry step weighs the scan by likelihood^0.3: successive scans 4 cm apart see
# the same beams against the same map errors, and counted in full at every update a few beams
# that disagree with the map pull the estimate along an aisle. Measured (doc/LOCALIZER.md,
# "Tempering while tracking"): on the scenario bags lower along-track error in 7 of 8 bag x
# prior cases and lower cross-track error in all, 20-30 % more particles; in closed loop on
# the waterlogged floor, whose wheel slip the odometry does not see, the runs end farther from
# the aisle's end (the scan corrects the slipping odometry less). Not the default.
likelihood_power: 0.3
