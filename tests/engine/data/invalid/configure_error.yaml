# A cross-parameter check inside the plugin's configure() is a configuration error too, with the node's position.
# expect: configure_error.yaml:7:3: error: scenario node 'bad' (test_failing): mode_key: refused on purpose
# expect: configure_error.yaml:8:3: error: scenario node 'worse' (test_failing): configure failed: boom in configure
schema_version: 1
scenario:
  truth: {type: test_truth}
  bad: {type: test_failing, params: {mode: configure_error}}
  worse: {type: test_failing, params: {mode: configure_throws}}
reference: truth
methods:
  m: {pose_channel: truth}
