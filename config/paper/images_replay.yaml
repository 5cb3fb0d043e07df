# config/paper/images.yaml with recorded camera images in place of the renderer: image_folder reads a folder in
# EuRoC's camera layout (data.csv '#timestamp [ns],filename', data/<t>.png) and feeds the same detector, solver and
# filters. The folder shipped here (tests/cross_light_image/data/images_1s, 11 frames, 0.6 MB) is the first 1 s of
# images.yaml's renderer with noise_sigma: 0 (noise makes each PNG 200 KB), written by its write_folder; replaying
# a recording gives byte-identical outputs to rendering (tests/cross_light_image/test_image_folder.cpp). The
# paper's flight stands still for its first seconds, so this 1 s shows the pipeline, not the navigation. Record a
# longer one with
#   an include of images.yaml that sets scenario.camera.params.write_folder (plugins/cross_light_image/README.md)
# and point `path` at it (the camera folder, its mav0 or the sequence folder).
#
#   slvnav compare config/paper/images_replay.yaml --out /tmp/images_replay
schema_version: 1
seed: 2019
duration_s: 1
output: {rate_hz: 10}

definitions:
  earth: &earth {latitude_deg: 20, longitude_deg: 110, reference_height_m: 0, earth_rate: true, gravity: normal}
  # Sensor A of docs/math.md §3, as in images.yaml (the recording's sensor.yaml has its intrinsics).
  sensor: &sensor
    hfov_deg: 60
    projector_exit_m: [0.2, 0, 0]
    plane_1: [0.70710678, -0.70710678, 0, -0.14142136]
    plane_2: [0.70710678, 0.70710678, 0, -0.14142136]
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
    type: image_folder
    params:
      path: ../../tests/cross_light_image/data/images_1s
      image_width_px: 640
      image_height_px: 480
  detector:
    type: cross_light_detector
    inputs: {images: camera}
    params: *sensor
  slv_images:
    type: cross_light_solver
    inputs: {observations: detector}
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
