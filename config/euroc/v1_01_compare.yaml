# EuRoC V1_01_easy, the real flight: the real 200 Hz IMU (ADIS16448) and the real motion capture (vicon2gt), with
# the structured light synthesised at the motion-capture poses, exactly on its samples (every second 20 Hz sample:
# 10 Hz frames, no attitude interpolation). The paper's five methods in the paper's sensor layout, the
# motion-capture-aided filter, and our consistent models in the paper's layout and in a layout made for 1-2 m
# (a 0.5 m grid, a 90 deg lens, a +-60 deg cross), each with and without a sensor mounting error the filter does
# not know.
#
#   slvnav compare config/euroc/v1_01_compare.yaml [--seeds 3]
#
# HONESTY NOTE. The structured light is synthesised from the same vicon2gt poses that score every method. The
# results measure the pixel noise, the IMU modelling and the data association on a real flight's motion and a
# real IMU's errors; they cannot measure the reference's own error (in the frames and in the scoring alike), nor a
# real detector's. mocap_aided fuses degraded copies of the reference and says so (score_against_aiding_source).
schema_version: 1
seed: 1
output: {rate_hz: 20, frame: imu}   # trajectory files: the pose of the IMU frame, as the ground-truth file gives it

definitions:   # values shared below through YAML anchors; the engine ignores this key
  # The vehicle frame v (forward-left-up, level at rest): the IMU's x axis points up, 22.4 deg from vertical at
  # rest (the sensor head looks forward-down). Row-major C_sv = R_y(22.4 deg) applied to the FLU axes (body z = S x,
  # body y = -S y, body x = S z); at rest the vehicle's roll and pitch are then -0.20 and 0.03 deg. The same
  # rotation for the IMU and the motion capture keeps their vehicle frames equal.
  imu_to_vehicle: &imu_to_vehicle [0.381070, 0, 0.924546,  0, -1, 0,  0.924546, 0, -0.381070]
  # The INS on this IMU. The Vicon world frame's heading is unknown (no Earth rate: 15 deg/h is far below this
  # IMU's bias). vicon2gt's gravity leans 0.224 deg towards +x_w from the motion-capture z axis (the rest segment's
  # specific force rotated by vicon2gt's attitude and accelerometer bias): gravity_tilt_deg.
  # Noise: the white-noise densities come from the rest segment (initial_state.imu_noise: rest below: on V1_01
  # about 7.2 deg/sqrt(h) and 3140 ug/sqrt(Hz), 12x and 15x the datasheet's 0.583 and 204 in
  # V1_01_easy/imu0_sensor.yaml: the rotors' vibration); with the datasheet's values every filter trusts the INS
  # too much between frames and locks itself out. Bias drives as in the datasheet, as first-order Markov
  # processes (T = 300 s, sigma = random walk x sqrt(T/2)).
  ins: &ins
    latitude_deg: 47.3769
    reference_height_m: 450
    earth_rate: false
    gravity: normal
    gravity_tilt_deg: [0.224, -0.005]
    # The error model linearised once per 20 ms (four 200 Hz steps; the mechanization still runs every step): the
    # transition's accuracy of a 50 Hz IMU, as the paper's, at 40 % less CPU for the 14 methods
    # (plugins/ins_error_model/README.md "Transition").
    linearization_interval_s: 0.02
    gyro_bias_sigma_deg_h: 20
    gyro_markov_sigma_deg_h: 49
    accel_markov_sigma_mg: 3.75
    initial_attitude_sigma_deg: [0.1, 0.1, 0.3]
    initial_velocity_sigma_m_s: 0.05
    initial_position_sigma_m: 0.02
  # The declared initial state: the motion capture's first pose with this error (about 1 sigma of P0 above); the
  # IMU biases and white-noise densities from the rest segment at the start (the first 4.7 s, rotors running:
  # README "Initial state from a rest segment"); roll and pitch stay the pose's (levelling would take the
  # accelerometer's horizontal bias for a tilt).
  initial_error: &initial_error
    from: mocap
    bias: rest
    imu_noise: rest
    attitude_error_deg: [0.05, -0.05, 0.2]
    velocity_error_m_s: [0.02, -0.02, 0.0]
    position_error_m: [0.01, -0.01, 0.005]
  # The paper's layout (sensor A, docs/math.md §3): 60 deg lens, +-45 deg cross, 200 mm baseline, over a 1 m grid.
  paper_sensor: &paper_sensor
    hfov_deg: 60
    projector_exit_m: [0.2, 0, 0]
    plane_1: [0.70710678, -0.70710678, 0, -0.14142136]
    plane_2: [0.70710678, 0.70710678, 0, -0.14142136]
  # The 1-2 m layout (ours): 90 deg lens, +-60 deg cross (planes 60 deg from the camera's x axis), same baseline,
  # over a 0.5 m grid.
  wide_sensor: &wide_sensor
    hfov_deg: 90
    projector_exit_m: [0.2, 0, 0]
    plane_1: [0.8660254, -0.5, 0, -0.17320508]
    plane_2: [0.8660254, 0.5, 0, -0.17320508]
  # The camera-and-projector head turned by 0.14 deg (0.1 deg about each level axis) against the C_cb the models
  # are given: an uncalibrated mounting error.
  mounting_error: &mounting_error [0.1, 0.1, 0]
  mocap_attitude_noise: &mocap_attitude_noise_deg [0.1, 0.1, 0.1]
  mocap_position_noise: &mocap_position_noise_mm [1, 1, 1]
  mocap_latency: &mocap_latency_s 0.02

scenario:
  imu: {type: imu_csv, params: {path: V1_01_easy/imu0.csv, format: euroc, sensor_to_body: *imu_to_vehicle}}
  mocap:
    type: mocap_csv
    params: {path: V1_01_easy/groundtruth_vicon2gt.csv, format: vicon2gt, sensor_to_body: *imu_to_vehicle}
  # Structured light at the motion-capture poses (frames: samples, decimation 2: 10 Hz on vicon2gt's own samples),
  # over the floor z_w = 0 of the Vicon room, pixel noise uniform in [-0.5, 0.5] px.
  sim_paper:
    type: cross_light_simulator
    inputs: {truth: mocap}
    params: {<<: *paper_sensor, grid_spacing_m: 1, frames: samples, decimation: 2, pixel_noise_px: 0.5, floor_features: true}
  sim_paper_mount:
    type: cross_light_simulator
    inputs: {truth: mocap}
    params: {<<: *paper_sensor, grid_spacing_m: 1, frames: samples, decimation: 2, pixel_noise_px: 0.5, floor_features: true,
             mounting_error_deg: *mounting_error}
  sim_wide:
    type: cross_light_simulator
    inputs: {truth: mocap}
    params: {<<: *wide_sensor, grid_spacing_m: 0.5, frames: samples, decimation: 2, pixel_noise_px: 0.5, floor_features: true}
  sim_wide_mount:
    type: cross_light_simulator
    inputs: {truth: mocap}
    params: {<<: *wide_sensor, grid_spacing_m: 0.5, frames: samples, decimation: 2, pixel_noise_px: 0.5, floor_features: true,
             mounting_error_deg: *mounting_error}
  slv_paper: {type: cross_light_solver, inputs: {observations: sim_paper}, params: *paper_sensor}
  slv_paper_mount: {type: cross_light_solver, inputs: {observations: sim_paper_mount}, params: *paper_sensor}
  slv_wide: {type: cross_light_solver, inputs: {observations: sim_wide}, params: *wide_sensor}
  slv_wide_mount: {type: cross_light_solver, inputs: {observations: sim_wide_mount}, params: *wide_sensor}
  slv_chain:                        # the paper's "SLV only": relative motions chained from the initial pose
    type: slv_chain
    inputs: {slv: slv_paper, initial: mocap}
    params: {initial_attitude_error_deg: [0.05, -0.05, 0.2], initial_position_error_m: [0.01, -0.01, 0.005]}
  # What a motion-capture link would deliver (plugins/pose_aiding): 10 Hz, noise, dropouts, 20 ms late.
  mocap_link:
    type: pose_degrader
    inputs: {pose: mocap}
    params:
      decimation: 2
      attitude_noise_deg: *mocap_attitude_noise_deg
      position_noise_mm: *mocap_position_noise_mm
      dropout_probability: 0.05
      dropout_windows_s: [30, 31, 75, 75.5, 110, 112]
      latency_s: *mocap_latency_s

reference: mocap

methods:
  ins_only:
    propagator: {type: ins_error_model, params: *ins}
    imu: imu
    initial_state: *initial_error

  slv_only:
    pose_channel: slv_chain

  # ---- the paper's methods as published (as in config/paper/compare.yaml): relative_pose_paper, fixed R = the
  # ---- paper's, no gate, eq 44 for the Sage-Husa filters
  kf:
    inherits: ins_only
    filter: {type: kalman_filter, params: {gate_probability: 1}}
    aiding:
      - channel: slv_paper
        model: {type: relative_pose_paper}
  beta_0_1:
    inherits: kf
    filter: {type: sage_husa_filter, params: {beta: 0.1, estimator: paper, gate_probability: 1}}
  beta_matrix:
    inherits: kf
    filter: {type: adaptive_sage_husa_filter, params: {beta: [0.1, 0.1, 0.1, 0, 0, 0.1], estimator: paper, gate_probability: 1}}

  # ---- motion capture as an aiding source (scored against the samples it fuses, knowingly: see the note above)
  mocap_aided:
    inherits: ins_only
    filter: {type: kalman_filter, params: {gate_probability: 0.99999}}
    score_against_aiding_source: true
    aiding:
      - channel: mocap_link
        model: {type: absolute_pose, params: {attitude_sigma_deg: *mocap_attitude_noise_deg, position_sigma_mm: *mocap_position_noise_mm}}
        latency_s: *mocap_latency_s

  # ---- our consistent models (not in the paper), Kalman filter with its default gate: the paper's one segment in
  # ---- pixel space (floor_pattern_pose), and every grid feature in view (floor_features_pose)
  segment_paper:
    inherits: ins_only
    filter: {type: kalman_filter}
    aiding:
      - channel: slv_paper
        model: {type: floor_pattern_pose, params: {<<: *paper_sensor, grid_spacing_m: 1, pixel_noise_px: 0.5}}
  segment_paper_mount:
    inherits: segment_paper
    aiding:
      - channel: slv_paper_mount
        model: {type: floor_pattern_pose, params: {<<: *paper_sensor, grid_spacing_m: 1, pixel_noise_px: 0.5}}
  features_paper:
    inherits: ins_only
    filter: {type: kalman_filter}
    aiding:
      - channel: sim_paper
        model: {type: floor_features_pose, params: {<<: *paper_sensor, grid_spacing_m: 1, pixel_noise_px: 0.5}}
  features_paper_mount:
    inherits: features_paper
    aiding:
      - channel: sim_paper_mount
        model: {type: floor_features_pose, params: {<<: *paper_sensor, grid_spacing_m: 1, pixel_noise_px: 0.5}}
  segment_wide:
    inherits: ins_only
    filter: {type: kalman_filter}
    aiding:
      - channel: slv_wide
        model: {type: floor_pattern_pose, params: {<<: *wide_sensor, grid_spacing_m: 0.5, pixel_noise_px: 0.5}}
  segment_wide_mount:
    inherits: segment_wide
    aiding:
      - channel: slv_wide_mount
        model: {type: floor_pattern_pose, params: {<<: *wide_sensor, grid_spacing_m: 0.5, pixel_noise_px: 0.5}}
  features_wide:
    inherits: ins_only
    filter: {type: kalman_filter}
    aiding:
      - channel: sim_wide
        model: {type: floor_features_pose, params: {<<: *wide_sensor, grid_spacing_m: 0.5, pixel_noise_px: 0.5}}
  features_wide_mount:
    inherits: features_wide
    aiding:
      - channel: sim_wide_mount
        model: {type: floor_features_pose, params: {<<: *wide_sensor, grid_spacing_m: 0.5, pixel_noise_px: 0.5}}
