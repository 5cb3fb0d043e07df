# expect: inherit.yaml:9:17: error: inherits: no method 'bsae'; did you mean 'base'?
# expect: error: inheritance cycle: x -> y -> x
schema_version: 1
scenario:
  truth: {type: test_truth}
reference: truth
methods:
  base: {pose_channel: truth}
  m: {inherits: bsae}
  x: {inherits: y}
  y: {inherits: x}
