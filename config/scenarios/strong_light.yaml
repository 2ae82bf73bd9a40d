# Strong light: low sun through the south windows; aisle 0 (y 2.4-3.6, w 1.2 m) lies
# beside the windows, behind one cage row: sun patches every 3 m along its floor and on
# the lower part of its left cage face, overexposed (saturated) with bloom.
name: strong_light
description: sun patches along the aisle beside the windows, dry floor
world: default_house
route_file: strong_light.yaml   # config/routes/strong_light.yaml (doc/ROUTES.md)
trajectory: {speed: 0.4, lateral_amplitude: 0.05, wavelength: 6.0, max_heading_deg: 3.0, random_fraction: 0.5}
lighting: {ambient: 0.22, lamp_intensity: 1.0, lamp_radiance: 6.0}
glare:
  intensity: 10.25            # sun irradiance / lamp peak floor irradiance; calibrated once (doc/CALIBRATION.md, was 30)
  cage_transmittance: 0.45    # per cage row crossed
  dapple: 0.3
  penumbra: 0.05
  sky_radiance: 6.0
water: {enabled: false, dropout_prob: 0.0, phantom_prob: 0.0}
laser: {rate: 25.0, noise_std: 0.012, bias_max: 0.03, mesh_pass_prob: 0.12, mesh_depth_mean: 0.35}
odom: {v_scale_std: 0.01, w_scale_std: 0.03, yaw_drift_std: 0.002, v_noise: 0.01, w_noise: 0.01,
       wet_slip_scale: 4.0, wet_v_slip: 0.03}
camera: {rate: 30.0, noise_std: 2.0, shot_noise: 0.08, ae_target: 105.0, ae_tau: 0.6,
         bloom_threshold: 230.0, bloom_strength: 0.7}
