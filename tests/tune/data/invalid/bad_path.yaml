include: ../base.yaml
tune:
  method: fused
  parameters:
    - {path: "aiding[0].model.params.sigm", bounds: [0.01, 1]}
    - {path: "aiding[1].model.params.sigma_m", bounds: [0.01, 1]}
    - {path: "aiding", bounds: [0.01, 1]}
    - {path: "filter.type", bounds: [0.01, 1]}
  objective: {rmse: {east: 1}}
# expect: bad_path.yaml:5:14: error: tune.parameters[0].path: 'aiding[0].model.params.sigm' is not in method 'fused': aiding[0].model.params has no key 'sigm' (it has: sigma_m) (see `slvnav config` for its keys)
# expect: bad_path.yaml:6:14: error: tune.parameters[1].path: 'aiding[1].model.params.sigma_m' is not in method 'fused': aiding has 1 elements, no [1] (see `slvnav config` for its keys)
# expect: bad_path.yaml:7:14: error: tune.parameters[2].path: 'aiding' is a list of 1 values; tune one element as aiding[i]
# expect: bad_path.yaml:8:14: error: tune.parameters[3].path: 'filter.type' is 'test_kf', not a number
# problems: 4
