# expect: bad_fov.yaml:5:24: error: hfov_deg = 190; violated constraint: 0 < hfov_deg < 180
include: ../../../../config/paper/compare.yaml
scenario:
  slv:
    params: {hfov_deg: 190}
