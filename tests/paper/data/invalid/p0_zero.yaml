# expect: p0_zero.yaml:6:42: error: initial_position_sigma_m = 0; violated constraint: 0 < initial_position_sigma_m <= 1000000
include: ../../../../config/paper/compare.yaml
methods:
  ins_only:
    propagator:
      params: {initial_position_sigma_m: 0}
