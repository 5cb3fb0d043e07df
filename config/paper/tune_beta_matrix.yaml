# The paper's forgetting-factor matrix (beta_matrix of compare.yaml: eq 44 on the full matrix as published, with
# only the PD guard, no gate, fixed R0) with its six factors searched in [0, 0.5], for the smallest sum of the
# attitude RMSE (deg) and the position RMSE (m), then scored on seeds the search never saw (README, "Tuning").
# The hand-picked start is compare.yaml's [0.1, 0.1, 0.1, 0, 0, 0.1].
#
#   slvnav tune config/paper/tune_beta_matrix.yaml
include: compare.yaml

tune:
  method: beta_matrix
  parameters:
    - {path: "filter.params.beta[0]", bounds: [0, 0.5]}
    - {path: "filter.params.beta[1]", bounds: [0, 0.5]}
    - {path: "filter.params.beta[2]", bounds: [0, 0.5]}
    - {path: "filter.params.beta[3]", bounds: [0, 0.5]}
    - {path: "filter.params.beta[4]", bounds: [0, 0.5]}
    - {path: "filter.params.beta[5]", bounds: [0, 0.5]}
  objective:
    rmse: {roll: 1, pitch: 1, heading: 1, east: 1, north: 1, height: 1}   # deg and m
    over_seeds: median
  tune_seeds: 5
  held_out_seeds: 5
  optimizer: {algorithm: bobyqa, max_evaluations: 60, tolerance: 0.001}
  landscape_points: 5
