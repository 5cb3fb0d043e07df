# expect: beta_out_of_range.yaml:5:53: error: beta = 1.3; violated constraint: 0 <= beta <= 1
include: ../../../../config/paper/compare.yaml
methods:
  beta_0_1:
    filter: {type: sage_husa_filter, params: {beta: 1.3}}
