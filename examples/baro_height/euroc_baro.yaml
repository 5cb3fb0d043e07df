# The EuRoC V1_01 INS replay plus a third-party sensor: a barometric height synthesised from motion capture
# (noise 0.1 m at 10 Hz), fused by the Kalman filter through the example's own measurement model.
#
#   slvnav compare examples/baro_height/euroc_baro.yaml --plugin-path <folder with slvnav_baro_height.so>
include: ../../config/euroc/v1_01_ins_only.yaml

scenario:
  baro:
    type: baro_height
    inputs: {truth: mocap}
    params: {rate_hz: 10, noise_m: 0.1}

methods:
  ins_baro:
    inherits: ins_only
    filter: {type: kalman_filter}
    aiding:
      - channel: baro
        model: {type: baro_height_model}
