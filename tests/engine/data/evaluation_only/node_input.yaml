# expect: node_input.yaml:10:58: error: input 'observations' of 'slv': channel 'slv_sim.feature_truth' carries feature_truth samples, which are for evaluation only
# problems: 1
# A scenario node (the solver) reading the simulator's truth of each frame instead of its observations.
schema_version: 1
duration_s: 5
scenario:
  truth: {type: paper_trajectory}
  imu: {type: imu_simulator, inputs: {truth: truth}}
  slv_sim: {type: cross_light_simulator, inputs: {truth: truth}}
  slv: {type: cross_light_solver, inputs: {observations: slv_sim.feature_truth}}
reference: truth
methods:
  ins_only:
    propagator: {type: ins_error_model}
    imu: imu
