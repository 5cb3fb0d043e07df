# The paper chooses its forgetting factors "by optimising the selected method" without saying how. This is one
# way, for the scalar one: the Sage-Husa filter of compare.yaml (beta_0_1, eq 44 as published) with beta searched
# in [0, 0.5] (beta = 0 is the KF, docs/math.md §6) for the smallest attitude RMSE, then checked on seeds the search
# never saw (README, "Tuning").
#
#   slvnav tune config/paper/tune_beta.yaml
#
# writes results/tune_beta_tune/: tuned.yaml (beta_0_1_tuned, inheriting beta_0_1; `slvnav compare` on it runs it
# beside the five methods), tune.json (every evaluation), landscape.csv (the objective along beta). Few seeds and
# a short search, so that it runs in about 6 s on two cores (39 runs); for a result to quote, raise tune_seeds and
# held_out_seeds (the cost is linear in both).
include: compare.yaml

tune:
  method: beta_0_1
  parameters:
    - {path: filter.params.beta, bounds: [0, 0.5]}   # start: the method's own 0.1
  objective:
    rmse: {roll: 1, pitch: 1, heading: 1}            # deg; the paper's Figure 5 compares attitude
    over_seeds: median
  tune_seeds: 3
  held_out_seeds: 3
  optimizer: {algorithm: bobyqa, max_evaluations: 10, tolerance: 0.01}
  landscape_points: 5
