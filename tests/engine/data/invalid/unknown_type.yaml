# expect: unknown_type.yaml:5:11: error: unknown plugin type 'test_truht' in scenario node 'truth'; did you mean 'test_truth'? (available source types: test_failing, test_fix, test_imu, test_throwing_ctor, test_truth)
schema_version: 1
scenario:
  truth:
    type: test_truht
reference: truth
methods:
  m: {pose_channel: truth}
