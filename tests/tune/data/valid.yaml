# The fused method's fix sigma tuned on the test plugins (test_tune.cpp).
include: base.yaml
tune:
  method: fused
  parameters:
    - {path: "aiding[0].model.params.sigma_m", bounds: [0.001, 1], scale: log}
  objective:
    rmse: {east: 1}
  tune_seeds: 2
  held_out_seeds: 2
  optimizer: {algorithm: bobyqa, max_evaluations: 20}
  landscape_points: 4
