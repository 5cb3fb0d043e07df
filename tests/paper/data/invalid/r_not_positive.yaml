# A measurement noise that is not positive definite (a zero sigma) is refused by the model, naming the key.
# expect: r_not_positive.yaml:8:16: error: method 'kf' aiding[0] model (relative_pose_paper): translation_sigma_mm[1] must be > 0
include: ../../../../config/paper/compare.yaml
methods:
  kf:
    aiding:
      - channel: slv
        model: {type: relative_pose_paper, params: {translation_sigma_mm: [3, 0, 7]}}
