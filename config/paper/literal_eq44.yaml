# The two adaptive methods with the literal eq 44 (the base methods of compare.yaml, as published: estimator:
# paper, the full-matrix Sage-Husa update with only the PD guard when its U is not positive definite, no gate;
# docs/math.md §6.1, plugins/filters/README.md) beside the same filters with one of our two safeguards each, so that
# the effect of each can be seen alone (both together: the *_safeguarded methods of
# config/consistent/compare_all.yaml):
#   *_robust      our robust estimator instead of eq 44 (per channel, floor 0.25 x R0, ceiling from the sensor's
#                 noise, docs/math.md §10.7, warm-up, §6.3), still without a gate;
#   *_eq44_gated  eq 44 as published plus our chi-square gate (0.999, after the adaptation, docs/math.md §10.1).
#
#   slvnav compare config/paper/literal_eq44.yaml --seeds 20
include: compare.yaml

definitions:
  # (Ours.) The robust estimator's ceiling from the sensor's noise; the same as in compare_all.yaml (anchors cannot
  # cross an include): rotation half-angle, rad; translation, m.
  noise_ceiling: &noise_ceiling [0.35, 0.35, 0.35, 3.5, 3.5, 2.0]

methods:
  beta_0_1_robust: {inherits: beta_0_1, filter: {params: {estimator: robust, noise_ceiling_sigma: *noise_ceiling}}}
  beta_matrix_robust: {inherits: beta_matrix, filter: {params: {estimator: robust, noise_ceiling_sigma: *noise_ceiling}}}
  beta_0_1_eq44_gated: {inherits: beta_0_1, filter: {params: {gate_probability: 0.999}}}
  beta_matrix_eq44_gated: {inherits: beta_matrix, filter: {params: {gate_probability: 0.999}}}
