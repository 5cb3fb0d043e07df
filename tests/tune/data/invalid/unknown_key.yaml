include: ../base.yaml
tune:
  methd: fused
  parameters: [{path: "aiding[0].model.params.sigma_m", bounds: [0.01, 1]}]
  objective: {rmse: {east: 1}}
# expect: unknown_key.yaml:3:3: error: unknown key 'methd' in tune; did you mean 'method'?
# expect: unknown_key.yaml:3:3: error: missing required parameter 'method' of type 'tune'
# problems: 2
