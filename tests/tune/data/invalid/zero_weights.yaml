include: ../base.yaml
tune:
  method: fused
  parameters: [{path: "aiding[0].model.params.sigma_m", bounds: [0.01, 1]}]
  objective: {rmse: {east: 0}}
# expect: zero_weights.yaml:5:14: error: tune.objective: every weight is 0; give at least one (rmse, max_abs or nees)
# problems: 1
