include: ../base.yaml
tune:
  method: fused
  parameters:
    - {path: "aiding[0].model.params.sigma_m", bounds: [0, 1]}
  objective: {rmse: {east: 1}}
# expect: plugin_bound.yaml:5:14: error: tune: with every parameter at its lower bound: sigma_m = 0; violated constraint: 1e-09 <= sigma_m <= 1000
# problems: 1
