%YAML:1.0
sensor_type: vicon
comment: Vicon pose sensor (a made-up T_BS for the tests)

# Sensor extrinsics wrt. the body-frame.
T_BS:
  cols: 4
  rows: 4
  data: [-0.217894822600, 0.529356662260, 0.819941077398, 0.06901,
         0.173274966163, 0.847763147175, -0.501271814880, -0.02781,
         -0.960467403083, 0.032850729265, -0.276447458302, -0.12395,
         0.0, 0.0, 0.0, 1.0]
