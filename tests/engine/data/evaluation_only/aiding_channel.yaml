# expect: aiding_channel.yaml:20:18: error: method 'kf': aiding channel: channel 'slv_sim.feature_truth' carries feature_truth samples, which are for evaluation only
# problems: 1
# A measurement model wired to the simulator's truth of each frame (real plugins: tests/engine/test_graph.cpp).
schema_version: 1
duration_s: 5
scenario:
  truth: {type: paper_trajectory}
  imu: {type: imu_simulator, inputs: {truth: truth}}
  slv_sim: {type: cross_light_simulator, inputs: {truth: truth}}
  slv: {type: cross_light_solver, inputs: {observations: slv_sim}}
reference: truth
methods:
  kf:
    propagator: {type: ins_error_model}
    imu: imu
    filter: {type: kalman_filter}
    aiding:
      - channel: slv
        model: {type: relative_pose_paper}
      - channel: slv_sim.feature_truth
        model: {type: relative_pose_paper}
