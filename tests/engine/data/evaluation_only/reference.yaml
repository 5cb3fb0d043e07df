# expect: reference.yaml:9:12: error: reference: channel 'slv_sim.feature_truth' carries feature_truth samples, which are for evaluation only
# problems: 1
# The evaluation reference is a pose channel: not even the scoring reads the frame truth through the graph.
schema_version: 1
duration_s: 5
scenario:
  truth: {type: paper_trajectory}
  slv_sim: {type: cross_light_simulator, inputs: {truth: truth}}
reference: slv_sim.feature_truth
methods:
  truth_itself: {pose_channel: truth}
