# expect: error: cycle in the scenario graph: a -> b -> a
schema_version: 1
scenario:
  a:
    type: test_fix
    inputs: {truth: b}
  b:
    type: test_fix
    inputs: {truth: a}
reference: a
methods:
  m: {pose_channel: a}
