# A light plane through the camera centre (d = 0) cannot triangulate: a configuration error naming the key.
# expect: bad_plane.yaml:5:3: error: scenario node 'slv_sim' (cross_light_simulator): plane_1
include: ../../../../config/paper/compare.yaml
scenario:
  slv_sim:
    params: {plane_1: [0.70710678, -0.70710678, 0, 0]}
