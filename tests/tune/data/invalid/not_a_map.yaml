include: ../base.yaml
tune: [fused]
# expect: not_a_map.yaml:2:7: error: tune: expected a map (method, parameters, objective, ...), found a list
# problems: 1
