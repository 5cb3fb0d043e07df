include: ../base.yaml
tune:
  method: fused
  parameters:
    - {path: "initial_state.position_error_m[0]", bounds: [0, 0.1]}
  objective: {rmse: {east: 1}}
# expect: method_value_outside.yaml:5:59: error: tune.parameters[0].path: the method's value 0.5 lies outside the bounds [0, 0.1]; widen them or give a start
# problems: 1
