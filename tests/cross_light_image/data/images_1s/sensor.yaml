%YAML:1.0
sensor_type: camera
comment: slvnav cross_light_renderer (T_BS: camera -> slvnav body frame FLU; pixel centres integer)
T_BS:
  cols: 4
  rows: 4
  data: [0, -1, 0, 0, -1, 0, 0, 0, 0, 0, -1, 0, 0, 0, 0, 1]
rate_hz: 10
resolution: [640, 480]
camera_model: pinhole
intrinsics: [554.2562584220408, 554.2562584220408, 320, 240]
distortion_model: radial-tangential
distortion_coefficients: [0, 0, 0, 0]
