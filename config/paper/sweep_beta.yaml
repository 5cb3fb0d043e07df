# The paper's Figure 5: the Sage-Husa filter with forgetting factors 0 (= the KF), 0.1, 0.2 and 0.3 on the same
# simulated flight (the paper hides beta > 0.3 "because of their huge errors").
#
#   slvnav compare config/paper/sweep_beta.yaml --seeds 20 --figures
#
# It includes the five-method comparison; each further beta is one line and, like beta_0_1, is the paper's method
# as published (eq 44 on the full matrix with only the PD guard, no innovation gate, fixed R0; see compare.yaml).
include: compare.yaml

methods:
  beta_0_2: {inherits: beta_0_1, filter: {params: {beta: 0.2}}}
  beta_0_3: {inherits: beta_0_1, filter: {params: {beta: 0.3}}}
