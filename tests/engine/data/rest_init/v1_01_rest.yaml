# The shipped EuRoC V1_01 INS-only replay (config/euroc/v1_01_ins_only.yaml: method ins_only, initial biases from
# vicon2gt, `bias: reference`) beside the same INS initialised from the rest segment of the first ~4.7 s.
# Used by tests/engine/test_rest_init.cpp.
include: ../../../../config/euroc/v1_01_ins_only.yaml
methods:
  ins_rest:           # gyro and full accelerometer bias from the rest, with vicon2gt's attitude
    inherits: ins_only
    initial_state: {bias: rest}
  ins_rest_level:     # biases, roll and pitch from the rest (the accelerometer bias along gravity only)
    inherits: ins_only
    initial_state: {bias: rest, roll_pitch: rest, imu_noise: rest}
