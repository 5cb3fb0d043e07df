include: ../base.yaml
tune:
  method: fused
  parameters: [{path: "aiding[0].model.params.sigma_m", bounds: [0.01, 1]}]
  objective: {rmse: {east: 1}}
  tune_seeds: 0
  held_out_seeds: 1.5
  landscape_points: 1
  optimizer: {algorithm: bobyqaa, max_evaluations: 0, tolerance: 0, grid_point: 3}
# expect: optimizer.yaml:6:15: error: tune_seeds = 0; violated constraint: 1 <= tune_seeds <= 100000
# expect: optimizer.yaml:7:19: error: held_out_seeds: expected an integer, found '1.5'
# expect: optimizer.yaml:8:21: error: tune.landscape_points: 0 (none) or at least 2, got 1
# expect: optimizer.yaml:9:26: error: algorithm: 'bobyqaa' is not one of bobyqa, neldermead, grid; did you mean 'bobyqa'?
# expect: optimizer.yaml:9:52: error: max_evaluations = 0; violated constraint: 1 <= max_evaluations <= 100000
# expect: optimizer.yaml:9:69: error: unknown parameter 'grid_point' for type 'tune.optimizer'; did you mean 'grid_points'?
# problems: 6
