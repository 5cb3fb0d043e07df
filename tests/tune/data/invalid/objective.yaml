include: ../base.yaml
tune:
  method: fused
  parameters: [{path: "aiding[0].model.params.sigma_m", bounds: [0.01, 1]}]
  objective: {rmse: {headin: 1, east: -1}, over_seeds: mode, nees: {attitud: 1, position: x}, weights: 1}
# expect: objective.yaml:5:95: error: unknown key 'weights' in tune.objective (allowed: rmse, max_abs, nees, over_seeds)
# expect: objective.yaml:5:56: error: over_seeds: 'mode' is not one of median, mean
# expect: objective.yaml:5:69: error: unknown parameter 'attitud' for type 'tune.objective.nees'; did you mean 'attitude'?
# expect: objective.yaml:5:91: error: position: expected a number, found 'x'
# expect: objective.yaml:5:22: error: unknown parameter 'headin' for type 'tune.objective.rmse'; did you mean 'heading'?
# expect: objective.yaml:5:39: error: east = -1; violated constraint: 0 <= east <= 1e+12
# problems: 6
