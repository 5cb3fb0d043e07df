include: ../base.yaml
tune:
  method: fused
  parameters:
    - {path: "aiding[0].model.params.sigma_m", bounds: [1, 0.1]}
    - {path: "initial_state.position_error_m[0]", bounds: [0, 1], scale: log}
    - {path: "initial_state.position_error_m[1]", bounds: [0, 1, 2]}
    - {path: "initial_state.position_error_m[2]", bounds: [0, 1], scale: cubic}
  objective: {rmse: {east: 1}}
# expect: bounds.yaml:5:56: error: tune.parameters[0].bounds: lo < hi needed, got [1, 0.1]
# expect: bounds.yaml:6:74: error: tune.parameters[1].scale: log needs bounds above 0, got lo = 0
# expect: bounds.yaml:7:59: error: bounds: expected 2 numbers, found 3
# expect: bounds.yaml:8:74: error: scale: 'cubic' is not one of linear, log
# problems: 4
