include: ../base.yaml
tune:
  method: fixes_only
  parameters: [{path: "aiding[0].model.params.sigma_m", bounds: [0.01, 1]}]
  objective: {rmse: {east: 1}}
# expect: pose_channel_method.yaml:3:11: error: tune.method: 'fixes_only' scores a pose channel; it has no parameters of its own to tune
# problems: 1
