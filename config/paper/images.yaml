# The paper's flight (Section 4.1) with the image pipeline of Section 5 in place of the geometric simulator:
# truth -> cross_light_renderer (640x480 camera images at 10 Hz) -> cross_light_detector (Canny + Hough, laser
# cross, largest-triangle segment, image-tracked identity) -> cross_light_solver -> the Sage-Husa filter with
# beta = 0.1 as published (method beta_0_1 of compare.yaml, copied: eq 44 with only the PD guard, no gate, fixed
# R0). beta_0_1_geometric is the same method on the geometric simulator of compare.yaml (pixel noise U(-0.5, 0.5)
# px), for comparison; beta_0_1_safeguarded is the same filter on the images with our safeguards (gate 0.999,
# robust estimator, ceiling from the sensor's noise; beta_0_1_safeguarded of compare_all.yaml). kf_floor_images and
# kf_clone_images are the consistent pixel-space models (plugins/slv_models) on the detector's features, with R from
# +-0.5 px: conservative, as the detector is more precise on these renders (their mean NIS is ~0.14 on 8 rows, and
# fitting R to that scatter, a = 0.07 px, makes them overconfident, NEES position ~6: the detector's errors are
# correlated between features, not white per pixel).
#
#   slvnav compare config/paper/images.yaml --out /tmp/images
schema_version: 1
seed: 2019
duration_s: 300
output: {rate_hz: 10}

definitions:
  earth: &earth {latitude_deg: 20, longitude_deg: 110, reference_height_m: 0, earth_rate: true, gravity: normal}
  # Sensor A of docs/math.md §3, shared by the renderer, the detector, the simulator and both solvers.
  sensor: &sensor
    hfov_deg: 60
    projector_exit_m: [0.2, 0, 0]
    plane_1: [0.70710678, -0.70710678, 0, -0.14142136]
    plane_2: [0.70710678, 0.70710678, 0, -0.14142136]
  noise_ceiling: &noise_ceiling [0.35, 0.35, 0.35, 3.5, 3.5, 2.0]
  initial_error: &initial_error
    attitude_error_deg: [0.1, -0.1, 0.5]
    velocity_error_m_s: [0.05, -0.05, 0.0]
    position_error_m: [0.1, -0.1, 0.05]

scenario:
  truth:
    type: paper_trajectory
    params:
      <<: *earth
      rate_hz: 50
  imu:
    type: imu_simulator
    inputs: {truth: truth}
  camera:
    type: cross_light_renderer
    inputs: {truth: truth}
    params:
      <<: *sensor
      rate_hz: 10
      timestamp_jitter_s: 0.005
      blur_sigma_px: 0.8
      noise_sigma: 4
  detector:
    type: cross_light_detector
    inputs: {images: camera}
    params: *sensor
  slv_images:
    type: cross_light_solver
    inputs: {observations: detector}
    params: *sensor
  slv_sim:
    type: cross_light_simulator
    inputs: {truth: truth}
    params:
      <<: *sensor
      rate_hz: 10
      timestamp_jitter_s: 0.005
      pixel_noise_px: 0.5
  slv:
    type: cross_light_solver
    inputs: {observations: slv_sim}
    params: *sensor

reference: truth

methods:
  beta_0_1:
    propagator:
      type: ins_error_model
      params:
        <<: *earth
    imu: imu
    initial_state: *initial_error
    filter: {type: sage_husa_filter, params: {beta: 0.1, estimator: paper, gate_probability: 1}}
    aiding:
      - channel: slv_images
        model: {type: relative_pose_paper}

  beta_0_1_safeguarded:   # ours, not the paper's
    inherits: beta_0_1
    filter: {type: sage_husa_filter, params: {beta: 0.1, estimator: robust, gate_probability: 0.999, noise_ceiling_sigma: *noise_ceiling}}

  beta_0_1_geometric:
    inherits: beta_0_1
    aiding:
      - channel: slv
        model: {type: relative_pose_paper}

  kf_floor_images:
    propagator:
      type: ins_error_model
      params:
        <<: *earth
    imu: imu
    initial_state: *initial_error
    filter: {type: kalman_filter}
    aiding:
      - channel: slv_images
        model: {type: floor_pattern_pose, params: {<<: *sensor, pattern: grid, grid_spacing_m: 1, pixel_noise_px: 0.5}}

  kf_clone_images:
    inherits: kf_floor_images
    aiding:
      - channel: slv_images
        model: {type: relative_pose_clone, params: {<<: *sensor, pixel_noise_px: 0.5}}
