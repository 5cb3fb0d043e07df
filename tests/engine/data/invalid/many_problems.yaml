# Every problem is reported at once, not only the first.
# expect: error: unknown key 'sed' in the top level; did you mean 'seed'?
# expect: error: unknown parameter 'rate' for type 'test_truth'; 'rate' is given in hz: write rate_hz
# expect: many_problems.yaml:11:12: error: reference: no scenario node 'truht'; did you mean 'truth'?
# expect: error: schema_version = 2; violated constraint: 1 <= schema_version <= 1
# problems: 4
schema_version: 2
sed: 1
scenario:
  truth: {type: test_truth, params: {rate: 100}}
reference: truht
methods:
  m: {pose_channel: truth}
