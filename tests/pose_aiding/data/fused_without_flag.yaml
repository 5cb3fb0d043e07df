# expect: fused_without_flag.yaml:35:18: error: method 'aided': aiding channel 'link' carries the samples of the reference 'mocap.pose' (it is computed from the reference: 'link.pose' <- 'mocap.pose'), so its errors against the reference would measure only what was added to those samples, not the method's accuracy; set 'score_against_aiding_source: true' in method 'aided' to score it anyway
# A method fusing a degraded copy of the reference and scored against the reference, without saying so: refused
# (tests/pose_aiding/test_mocap_aided.cpp; the same file with `score_against_aiding_source: true` is accepted).
schema_version: 1
duration_s: 10
definitions:
  imu_to_body: &imu_to_body [0, 0, 1,  0, -1, 0,  1, 0, 0]
scenario:
  imu:
    type: imu_csv
    params: {path: ../../../config/euroc/V1_01_easy/imu0.csv, format: euroc, sensor_to_body: *imu_to_body}
  mocap:
    type: mocap_csv
    params:
      path: ../../../config/euroc/V1_01_easy/groundtruth_vicon2gt.csv
      format: vicon2gt
      sensor_to_body: *imu_to_body
  link:
    type: pose_degrader
    inputs: {pose: mocap}
    params: {decimation: 2, attitude_noise_deg: [0.1, 0.1, 0.1], position_noise_mm: [1, 1, 1]}
reference: mocap
methods:
  aided:
    propagator:
      type: ins_error_model
      params: {earth_rate: false, gyro_arw_deg_sqrt_h: 4.67, accel_white_ug_sqrt_hz: 1630}
    imu: imu
    initial_state: {from: mocap, bias: reference}
    filter: {type: kalman_filter}
    aiding:
      - model:
          type: absolute_pose
          params: {attitude_sigma_deg: [0.1, 0.1, 0.1], position_sigma_mm: [1, 1, 1]}
        channel: link
