include: ../base.yaml
tune:
  method: fused
  parameters:
    - {path: "aiding[0].model.params.sigma_m", bounds: [0.01, 1], start: 5}
  objective: {rmse: {east: 1}}
# expect: start_outside.yaml:5:74: error: tune.parameters[0].start: 5 lies outside the bounds [0.01, 1]
# problems: 1
