# A measurement noise that is not positive definite (a zero sigma) is refused by the model's declaration (sigmas > 0),
# at the value itself.
# expect: r_not_positive.yaml:9:79: error: translation_sigma_mm[1] = 0; violated constraint: translation_sigma_mm[1] > 0
include: ../../../../config/paper/compare.yaml
methods:
  kf:
    aiding:
      - channel: slv
        model: {type: relative_pose_paper, params: {translation_sigma_mm: [3, 0, 7]}}
