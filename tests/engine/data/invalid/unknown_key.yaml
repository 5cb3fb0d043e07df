# expect: unknown_key.yaml:3:1: error: unknown key 'seeed' in the top level; did you mean 'seed'?
schema_version: 1
seeed: 3
scenario:
  truth: {type: test_truth}
reference: truth
methods:
  m: {pose_channel: truth}
