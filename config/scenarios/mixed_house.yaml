# Mixed house: sun patches in aisle 0 (first half), then through the cross aisle
# (x 17-19) into aisle 2 (second half), which has standing water (zones a2_*).
name: mixed_house
description: strong light in aisle 0, cross-aisle change, waterlogged aisle 2
world: default_house
route_file: mixed_house.yaml   # config/routes/mixed_house.yaml (doc/ROUTES.md)
trajectory: {speed: 0.4, lateral_amplitude: 0.05, wavelength: 6.0, max_heading_deg: 3.0, random_fraction: 0.5}
lighting: {ambient: 0.22, lamp_intensity: 1.0, lamp_radiance: 6.0}
glare: {intensity: 10.25, cage_transmittance: 0.45, dapple: 0.3, penumbra: 0.05, sky_radiance: 6.0}
water:
  enabled: true
  zones: [a2_]
  dropout_prob: 0.25
  phantom_prob: 0.45
  phantom_extra_mean: 0.3
  phantom_extra_std: 0.08
  footprint_length: 0.8
  footprint_min: 0.3
  max_affect_range: 10.0
  reflectance_scale: 0.3   # same calibration as waterlogged.yaml
  wet_albedo_scale: 0.9
laser: {rate: 25.0, noise_std: 0.012, bias_max: 0.03, mesh_pass_prob: 0.12, mesh_depth_mean: 0.35}
odom: {v_scale_std: 0.01, w_scale_std: 0.03, yaw_drift_std: 0.002, v_noise: 0.01, w_noise: 0.01,
       wet_slip_scale: 4.0, wet_v_slip: 0.03}
robot: {wet_yaw_disturbance: 0.01}
camera: {rate: 30.0, noise_std: 2.0, shot_noise: 0.08, ae_target: 105.0, ae_tau: 0.6,
         bloom_threshold: 230.0, bloom_strength: 0.7}
