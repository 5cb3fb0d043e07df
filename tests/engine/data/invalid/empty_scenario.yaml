# expect: empty_scenario.yaml:3:11: error: 'scenario' must be a non-empty map
schema_version: 1
scenario: {}
reference: truth
methods:
  m: {pose_channel: truth}
