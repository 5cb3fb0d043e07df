# expect: wrong_channel.yaml:6:18: error: method 'kf': aiding channel: channel 'imu' carries imu samples, expected slv
include: ../../../../config/paper/compare.yaml
methods:
  kf:
    aiding:
      - channel: imu
        model: {type: relative_pose_paper}
