include: ../base.yaml
tune:
  method: fusd
  parameters: [{path: "aiding[0].model.params.sigma_m", bounds: [0.01, 1]}]
  objective: {rmse: {east: 1}}
# expect: no_method.yaml:3:11: error: tune.method: no method 'fusd'; did you mean 'fused'?
# problems: 1
