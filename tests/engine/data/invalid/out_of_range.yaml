# expect: out_of_range.yaml:6:23: error: rate_hz = 5000; violated constraint: 1 <= rate_hz <= 1000
schema_version: 1
scenario:
  truth:
    type: test_truth
    params: {rate_hz: 5000}
reference: truth
methods:
  m: {pose_channel: truth}
