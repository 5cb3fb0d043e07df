# expect: beta_vector_length.yaml:5:62: error: beta: expected 6 numbers, found 5
include: ../../../../config/paper/compare.yaml
methods:
  beta_matrix:
    filter: {type: adaptive_sage_husa_filter, params: {beta: [0.1, 0.1, 0.1, 0, 0.1]}}
