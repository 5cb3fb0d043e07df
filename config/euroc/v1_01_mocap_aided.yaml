# EuRoC V1_01_easy: motion capture in both roles. The real 200 Hz IMU integrated by the INS alone (ins_only, as in
# v1_01_ins_only.yaml) beside a Kalman filter that fuses the motion-capture poses as a real motion-capture link
# would deliver them (mocap_aided): 10 Hz, with noise, dropouts and a 20 ms latency, compensated.
#
#   slvnav compare config/euroc/v1_01_mocap_aided.yaml
#
# HONESTY NOTE. Both methods are scored against the vicon2gt poses, and mocap_aided fuses those same poses: the
# graph refuses that unless the method says `score_against_aiding_source: true` (it does, below), and
# summary.json and the table then mark it. The scores are meaningful only because pose_degrader ADDS independent
# noise (1 mm, 0.1 deg per axis) and drops samples: the errors measure how well the filter, with the real IMU,
# removes that added noise and bridges the gaps. They say nothing about the reference's own error (vicon2gt's),
# which is invisible here because it is in both the fused and the scoring samples.
#
# Measured (seed 1): RMSE roll 0.064, pitch 0.045, heading 0.053 deg; east 2.6, north 4.8, height 2.3 mm; mean NEES
# 3.12 (attitude) and 4.58 (position), 3 dof; mean NIS 6.36 on 6 rows; 1326 of 1326 fixes accepted (86 lost at
# random, 35 in the windows). The largest errors (0.30 deg, 76 mm) are at the end of the 2 s occlusion.
schema_version: 1
seed: 1
output: {rate_hz: 20, frame: imu}   # trajectory files: the pose of the IMU frame, as the ground-truth file gives it

definitions:   # values shared below through YAML anchors; the engine ignores this key
  # The IMU frame S has x up; the body frame is forward-left-up: body z = S x, body y = -S y, body x = S z.
  # Row-major C_sb (v_b = C_sb v_s). The same rotation for IMU and ground truth keeps their body frames equal.
  imu_to_body: &imu_to_body [0, 0, 1,  0, -1, 0,  1, 0, 0]
  # The motion-capture link's noise: what pose_degrader adds, and therefore the R that absolute_pose must use.
  mocap_attitude_noise: &mocap_attitude_noise_deg [0.1, 0.1, 0.1]   # 1-sigma, world E, N, U (rotation vector)
  mocap_position_noise: &mocap_position_noise_mm [1, 1, 1]          # 1-sigma, world E, N, U
  mocap_latency: &mocap_latency_s 0.02                              # the link's delay, added and compensated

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
  # What the vehicle receives from the motion-capture system (plugins/pose_aiding/README.md).
  mocap_link:
    type: pose_degrader
    inputs: {pose: mocap}
    params:
      decimation: 2                     # vicon2gt is 20 Hz: every second node, 10 Hz, on vicon2gt's own sample times
      attitude_noise_deg: *mocap_attitude_noise_deg
      position_noise_mm: *mocap_position_noise_mm
      dropout_probability: 0.05         # isolated lost frames
      dropout_windows_s: [30, 31, 75, 75.5, 110, 112]   # occlusions: 1 s, 0.5 s and 2 s without a fix
      latency_s: *mocap_latency_s       # timestamps arrive 20 ms late

reference: mocap            # scored against motion capture (vicon2gt, all 20 Hz samples, without the added noise)

methods:
  ins_only:
    propagator:
      type: ins_error_model
      params:
        latitude_deg: 47.3769   # Zurich
        reference_height_m: 450
        earth_rate: false       # the Vicon world frame's heading is not known; 15 deg/h is far below this IMU's bias
        gravity: normal
        linearization_interval_s: 0.02   # linearised per 20 ms, as v1_01_compare.yaml (README there)
    imu: imu
    initial_state:
      from: mocap
      bias: reference           # start with the ground truth's gyro and accelerometer bias estimates

  mocap_aided:
    inherits: ins_only
    propagator:
      params:
        # The IMU noise as this IMU shows it in flight, not as its datasheet gives it (V1_01_easy/imu0_sensor.yaml:
        # gyro 1.6968e-4 rad/s/sqrt(Hz) = 0.583 deg/sqrt(h), accelerometer 2.0e-3 m/s^2/sqrt(Hz) = 204 ug/sqrt(Hz)).
        # At rest with the rotors running the ADIS16448 scatters about 8x its datasheet white-noise densities
        # (vibration); with the datasheet values the filter trusts the INS too much between fixes and its gate
        # rejects the fixes (it locks itself out). 8x the white noise:
        gyro_arw_deg_sqrt_h: 4.67
        accel_white_ug_sqrt_hz: 1630
        # Bias drives as in the datasheet, as first-order Markov processes with T = 300 s: sigma = rw sqrt(T/2),
        # gyro 1.9393e-5 rad/s^2/sqrt(Hz) -> 49 deg/h, accelerometer 3.0e-3 m/s^3/sqrt(Hz) -> 3.75 mg.
        gyro_markov_sigma_deg_h: 49
        gyro_markov_tau_s: 300
        accel_markov_sigma_mg: 3.75
        accel_markov_tau_s: 300
        # P0: the start is vicon2gt's own pose, velocity and biases (initial_state above), good to its own error.
        gyro_bias_sigma_deg_h: 10
        initial_attitude_sigma_deg: [0.1, 0.1, 0.1]
        initial_velocity_sigma_m_s: 0.05
        initial_position_sigma_m: 0.01
    filter:
      type: kalman_filter       # fixed R = the link's configured noise
      params:
        # The gate is for outliers of the fixes, and this link has none (its noise is Gaussian by construction);
        # what it would reject are the INS's own unmodelled transients: at 15 s the vehicle's vertical velocity
        # reverses (+0.2 to -0.14 m/s in 0.2 s) and the prediction misses the height by 4 sigma. With the default
        # 0.999 the filter rejects the fixes from 15.0 to 16.7 s and its height error reaches 11 cm (roll 0.6 deg)
        # before its covariance has grown enough to take them again; 0.99999 accepts every fix.
        gate_probability: 0.99999
    # Scored against the samples it fuses, knowingly: see the HONESTY NOTE at the top of this file.
    score_against_aiding_source: true
    aiding:
      - channel: mocap_link
        model:
          type: absolute_pose
          params:
            attitude_sigma_deg: *mocap_attitude_noise_deg
            position_sigma_mm: *mocap_position_noise_mm
        # The engine processes every fix at its timestamp minus this, with the INS propagated exactly there: for an
        # offline replay that is exact compensation of the link's delay.
        latency_s: *mocap_latency_s
