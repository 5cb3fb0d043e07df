# expect: wrong_type.yaml:6:23: error: rate_hz: expected a number, found 'fast'
# expect: wrong_type.yaml:9:7: error: seed must be a whole number from 0 to 18446744073709551615, got 'abc'
schema_version: 1
scenario:
  truth:
    params: {rate_hz: fast}
    type: test_truth
reference: truth
seed: abc
methods:
  m: {pose_channel: truth}
