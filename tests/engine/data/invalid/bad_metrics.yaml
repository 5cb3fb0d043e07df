# expect: bad_metrics.yaml:11:21: error: metrics.alignment: unknown alignment 'se4'; did you mean 'se3'? (none, first_pose, posyaw, se3, sim3)
# expect: bad_metrics.yaml:11:26: error: metrics.alignment: 'none' is listed twice
# expect: bad_metrics.yaml:12:3: error: unknown parameter 'align_first' for type 'metrics'; 'align_first' is given in s: write align_first_s
# expect: bad_metrics.yaml:13:23: error: rpe_lengths_m[1] = 0; violated constraint: 0 < rpe_lengths_m[1] <= 1000000000
# problems: 4
schema_version: 1
scenario:
  truth: {type: test_truth}
reference: truth
metrics:
  alignment: [none, se4, none]
  align_first: 3
  rpe_lengths_m: [10, 0]
methods:
  m: {pose_channel: truth}
