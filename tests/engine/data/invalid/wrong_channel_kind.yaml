# expect: wrong_channel_kind.yaml:11:10: error: method 'm': imu: channel 'truth' carries pose samples, expected imu
# expect: wrong_channel_kind.yaml:13:24: error: method 'm': aiding channel: channel 'imu' carries imu samples, expected pose
schema_version: 1
scenario:
  truth: {type: test_truth}
  imu: {type: test_imu, inputs: {truth: truth}}
reference: truth
methods:
  m:
    propagator: {type: test_propagator}
    imu: truth
    filter: {type: test_kf}
    aiding: [{channel: imu, model: {type: test_position_model}}]
