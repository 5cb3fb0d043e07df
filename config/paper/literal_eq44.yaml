# The two adaptive methods with the literal eq 44 (estimator: paper: the full-matrix Sage-Husa update, with a
# positive-definiteness check that falls back to the robust result for a step when it fails; math.md §6.1, §6.3)
# beside the default robust estimator (diagonal, clamped, warm-up, gated after adapting).
#
#   slvnav compare config/paper/literal_eq44.yaml --seeds 20
include: compare.yaml

methods:
  beta_0_1_eq44: {inherits: beta_0_1, filter: {params: {estimator: paper}}}
  beta_matrix_eq44: {inherits: beta_matrix, filter: {params: {estimator: paper}}}
