include: ../base.yaml
tune: {method: fused, parameters: []}
# expect: missing.yaml:2:7: error: tune: missing 'objective' (e.g. {rmse: {roll: 1, pitch: 1, heading: 1}})
# expect: missing.yaml:2:35: error: tune.parameters: expected a list of 1 to 8 entries {path, bounds}, found 0 entries
# problems: 2
