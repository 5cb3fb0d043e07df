# expect: filter_without_channel.yaml:10:13: error: method 'm': the filter has no measurement channel
# expect: filter_without_channel.yaml:15:13: error: method 'n': aiding channels need a filter to fuse them
schema_version: 1
scenario:
  truth: {type: test_truth}
  imu: {type: test_imu, inputs: {truth: truth}}
reference: truth
methods:
  m:
    filter: {type: test_kf}
    propagator: {type: test_propagator}
    imu: imu
  n:
    propagator: {type: test_propagator}
    aiding: [{channel: truth, model: {type: test_position_model}}]
    imu: imu
