# Fusion nodelet parameters (loaded into the nodelet's private namespace by launch/fusion.launch).
# Names, ranges and meaning: include/composite_nav/params/navigation.def (the only home of the
# defaults; cfg/Fusion.cfg is generated from it). List here only what a deployment changes:
# a tunable set here overrides the variant's preset (~variant), so the fusion's model
# (reliability_model, gating, smoothing_tau, min_reliability) is left to the variant.
max_vel_x: 0.4
max_vel_theta: 1.0
acc_lim_x: 0.5
acc_lim_theta: 2.0
control_rate: 20.0
