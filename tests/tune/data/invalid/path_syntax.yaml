include: ../base.yaml
tune:
  method: fused
  parameters:
    - {path: "aiding[x].model", bounds: [0.01, 1]}
    - {path: "filter..params", bounds: [0.01, 1]}
  objective: {rmse: {east: 1}}
# expect: path_syntax.yaml:5:14: error: tune.parameters[0].path: 'aiding[x].model': expected [index] at character 7
# expect: path_syntax.yaml:6:14: error: tune.parameters[1].path: 'filter..params': expected a key at character 8
# problems: 2
