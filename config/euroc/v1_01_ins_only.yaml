# EuRoC V1_01_easy: the real 200 Hz IMU integrated by the INS alone (no aiding), scored against motion capture.
# This shows how fast a MEMS-grade IMU drifts without the structured-light sensor.
#
#   slvnav compare config/euroc/v1_01_ins_only.yaml
#
# Initial pose, velocity and IMU biases come from the ground truth at the first IMU sample, so the drift is the
# IMU's own (bias changes, noise, scale and misalignment errors), not an initialisation error.
schema_version: 1
seed: 1
output: {rate_hz: 20, frame: imu}   # trajectory files: the pose of the IMU frame, as the ground-truth file gives it

definitions:   # values shared below through YAML anchors; the engine ignores this key
  # The IMU frame S has x up; the body frame is forward-left-up: body z = S x, body y = -S y, body x = S z.
  # Row-major C_sb (v_b = C_sb v_s). The same rotation for IMU and ground truth keeps their body frames equal.
  imu_to_body: &imu_to_body [0, 0, 1,  0, -1, 0,  1, 0, 0]

scenario:
  imu:
    type: imu_csv
    params:
      path: V1_01_easy/imu0.csv
      format: euroc
      sensor_to_body: *imu_to_body
  mocap:
    type: mocap_csv
    params:
      path: V1_01_easy/groundtruth_vicon2gt.csv
      format: vicon2gt
      sensor_to_body: *imu_to_body

reference: mocap            # motion capture is the reference here, not an aiding source

methods:
  ins_only:
    propagator:
      type: ins_error_model
      params:
        latitude_deg: 47.3769   # Zurich
        reference_height_m: 450
        earth_rate: false       # the Vicon world frame's heading is not known; 15 deg/h is far below this IMU's bias
        gravity: normal
    imu: imu
    initial_state:
      from: mocap
      bias: reference           # start with the ground truth's gyro and accelerometer bias estimates
