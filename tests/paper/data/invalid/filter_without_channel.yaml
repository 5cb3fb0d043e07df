# expect: error: method 'lonely': the filter has no measurement channel
include: ../../../../config/paper/compare.yaml
methods:
  lonely:
    inherits: ins_only
    filter: {type: kalman_filter}
