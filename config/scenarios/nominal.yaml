# Nominal: overcast day (no sun patches), dry floor, aisle 1 (y 5.1-6.4, w 1.3 m).
# Every disturbance parameter is listed explicitly (defaults in src/composite_nav/sim/params.py,
# meaning in doc/SIMULATOR.md).
name: nominal
description: dry floor, diffuse lamp light only, middle aisle, right navigation line
world: default_house
route_file: nominal.yaml   # config/routes/nominal.yaml (doc/ROUTES.md)
trajectory: {speed: 0.4, lateral_amplitude: 0.05, wavelength: 6.0, max_heading_deg: 3.0, random_fraction: 0.5}
lighting: {ambient: 0.22, lamp_intensity: 1.0, lamp_radiance: 6.0}
glare: {intensity: 0.0, cage_transmittance: 0.45, dapple: 0.3, penumbra: 0.05, sky_radiance: 1.5}
water: {enabled: false, dropout_prob: 0.0, phantom_prob: 0.0}
laser: {rate: 25.0, noise_std: 0.012, bias_max: 0.03, mesh_pass_prob: 0.12, mesh_depth_mean: 0.35}
odom: {v_scale_std: 0.01, w_scale_std: 0.03, yaw_drift_std: 0.002, v_noise: 0.01, w_noise: 0.01,
       wet_slip_scale: 4.0, wet_v_slip: 0.03}
camera: {rate: 30.0, noise_std: 2.0, shot_noise: 0.08, ae_target: 105.0, ae_tau: 0.6,
         bloom_threshold: 230.0, bloom_strength: 0.7}
