# expect: vector_length.yaml:11:39: error: position_error_m: expected 3 numbers, found 2
schema_version: 1
scenario:
  truth: {type: test_truth}
  imu: {type: test_imu, inputs: {truth: truth}}
reference: truth
methods:
  m:
    propagator: {type: test_propagator}
    imu: imu
    initial_state: {position_error_m: [1, 2]}
