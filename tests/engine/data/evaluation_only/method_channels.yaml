# expect: method_channels.yaml:15:10: error: method 'ins': imu: channel 'slv_sim.feature_truth' carries feature_truth samples, which are for evaluation only
# expect: method_channels.yaml:16:27: error: method 'ins': initial_state.from: channel 'slv_sim.feature_truth' carries feature_truth samples, which are for evaluation only
# expect: method_channels.yaml:18:19: error: method 'pose': pose_channel: channel 'slv_sim.feature_truth' carries feature_truth samples, which are for evaluation only
# problems: 3
# Every other consumer of a channel: a method's imu, its initial state's source and a pose-channel method.
schema_version: 1
duration_s: 5
scenario:
  truth: {type: paper_trajectory}
  slv_sim: {type: cross_light_simulator, inputs: {truth: truth}}
reference: truth
methods:
  ins:
    propagator: {type: ins_error_model}
    imu: slv_sim.feature_truth
    initial_state: {from: slv_sim.feature_truth}
  pose:
    pose_channel: slv_sim.feature_truth
