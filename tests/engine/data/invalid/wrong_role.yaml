# expect: wrong_role.yaml:9:24: error: method 'm' propagator: 'test_kf' is a filter, expected a propagator (test_propagator)
schema_version: 1
scenario:
  truth: {type: test_truth}
  imu: {type: test_imu, inputs: {truth: truth}}
reference: truth
methods:
  m:
    propagator: {type: test_kf}
    imu: imu
