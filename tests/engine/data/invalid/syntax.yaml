# expect: syntax.yaml:5:10: error: YAML syntax: end of map flow not found
schema_version: 1
scenario:
  truth: {type: test_truth
reference: truth
methods: {}
