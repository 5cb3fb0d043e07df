# The engine's test plugins (tests/engine/plugins/test_plugins.cpp): a body moving at 1 m/s, its IMU with an
# accelerometer bias, position fixes of the truth, and a filter fusing them. Included by the tune tests' files.
schema_version: 1
seed: 11
duration_s: 20
output: {rate_hz: 10}
scenario:
  truth:
    type: test_truth
    params: {rate_hz: 100, speed_m_s: 1.0, duration_s: 30}
  imu:
    type: test_imu
    inputs: {truth: truth}
    params: {accel_bias_m_s2: 0.05}
  fixes:
    type: test_fix
    inputs: {truth: truth.truth}
    params: {every: 10}
reference: truth
methods:
  dead_reckoning:
    propagator: {type: test_propagator}
    imu: imu
    initial_state: {position_error_m: [0.5, 0, 0]}
  fused:
    inherits: dead_reckoning
    filter: {type: test_kf}
    score_against_aiding_source: true
    aiding:
      - channel: fixes
        model: {type: test_position_model, params: {sigma_m: 0.05}}
  fixes_only:
    pose_channel: fixes
