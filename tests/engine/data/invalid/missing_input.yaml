# expect: missing_input.yaml:7:5: error: missing input 'truth' of node 'imu' (type test_imu needs a pose channel)
schema_version: 1
scenario:
  truth:
    type: test_truth
  imu:
    type: test_imu
reference: truth
methods:
  m: {pose_channel: truth}
