# Fusion nodelet parameters (loaded into the nodelet's private namespace by launch/fusion.launch).
# Names, ranges and meaning: cfg/Fusion.cfg (the only home of the defaults); list here only
# what a deployment changes. Values below are the defaults, written out for reference.
mode: 0                 # 0 fusion, 1 vision_only, 2 laser_only
reliability_model: 1    # 0 paper, 1 improved
stale_timeout: 0.5
gating: true
smoothing_tau: 0.15
max_vel_x: 0.4
max_vel_theta: 1.0
acc_lim_x: 0.5
acc_lim_theta: 2.0
control_rate: 20.0
