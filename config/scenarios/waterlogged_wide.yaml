# Waterlogged, wide aisle: standing water along the right cage base of aisle 1 (2.2 m wide,
# config/houses/waterlogged_house.yaml) and puddles in it
# (world zones a1_*).  Laser: dropouts and longer mirrored phantom returns for beams
# whose ground track crosses water; odometry slips on water; camera: puddles mirror
# the lamps and the cages.
name: waterlogged_wide
description: standing water along a 2.2 m aisle, overcast
world: waterlogged_house
route_file: waterlogged_wide.yaml   # config/routes/waterlogged_wide.yaml (doc/ROUTES.md)
trajectory: {speed: 0.4, lateral_amplitude: 0.05, wavelength: 6.0, max_heading_deg: 3.0, random_fraction: 0.5}
lighting: {ambient: 0.22, lamp_intensity: 1.0, lamp_radiance: 6.0}
glare: {intensity: 0.0, cage_transmittance: 0.45, dapple: 0.3, penumbra: 0.05, sky_radiance: 1.5}
water:
  enabled: true
  zones: [a1_]
  dropout_prob: 0.25          # P(no return) for a beam whose ground track crosses water
  phantom_prob: 0.45          # P(longer mirrored return) for such a beam
  phantom_extra_mean: 0.3     # m, mirrored returns form a ghost surface behind the real one
  phantom_extra_std: 0.08     # m
  footprint_length: 0.8       # m of floor in front of the hit where water causes multipath
  footprint_min: 0.3          # m
  max_affect_range: 10.0      # m
  # Calibrated once (doc/CALIBRATION.md): the paper reports the vision as reliable on
  # the wet floor (R_vision 0.84), i.e. low visual contrast of its puddles; the sim's
  # first setting (reflectance 1.0, albedo 0.65) made every puddle rim an edge.
  reflectance_scale: 0.3
  wet_albedo_scale: 0.9
laser: {rate: 25.0, noise_std: 0.012, bias_max: 0.03, mesh_pass_prob: 0.12, mesh_depth_mean: 0.35}
odom: {v_scale_std: 0.01, w_scale_std: 0.03, yaw_drift_std: 0.002, v_noise: 0.01, w_noise: 0.01,
       wet_slip_scale: 4.0, wet_v_slip: 0.03}
# Wet-floor yaw slip that the wheel odometry does not see (the robot turns, the wheels do
# not report it): calibrated once so that the paper variant's laser-only run lands on the
# paper's row (0.1983 m): 0.2 rad/s gives a median of 0.165 m over seeds 0-7 (-17 %),
# doc/CALIBRATION.md.
robot: {wet_yaw_disturbance: 0.2}
camera: {rate: 30.0, noise_std: 2.0, shot_noise: 0.08, ae_target: 105.0, ae_tau: 0.6,
         bloom_threshold: 230.0, bloom_strength: 0.7}
