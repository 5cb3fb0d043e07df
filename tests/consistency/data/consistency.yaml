# Consistency check (tests/consistency): the paper's KF with relative_pose_paper against the KF with the consistent
# models of docs/math.md §5.4, on the first 120 s of the simulated flight (hover at 10 m, descent, start of the 2-4 m
# flight). Scenario and methods copied from config/consistent/compare_all.yaml, shortened.
schema_version: 1
seed: 2019
duration_s: 120
output: {rate_hz: 10}

definitions:   # shared through YAML anchors; the engine ignores this key
  # One Earth model for the simulator and the INS (docs/math.md §4: both include Earth rate, or both omit it).
  # The floor is at ellipsoid height 0; the flight starts 10 m above it.
  earth: &earth {latitude_deg: 20, longitude_deg: 110, reference_height_m: 0, earth_rate: true, gravity: normal}
  # Sensor A of docs/math.md §3: 640x480, HFOV 60 deg, projector 200 mm along camera x, cross at 45 deg. The simulator
  # and the solver must share these (no calibration error, as in the paper).
  sensor: &sensor
    hfov_deg: 60
    projector_exit_m: [0.2, 0, 0]
    plane_1: [0.70710678, -0.70710678, 0, -0.14142136]
    plane_2: [0.70710678, 0.70710678, 0, -0.14142136]
  # The same initial state error for every method (about 1 sigma of docs/math.md §4's P0).
  # Ceiling of the adapted noise from the sensor's own noise, not from the paper's R (docs/math.md §10.7): about 3x the
  # worst relative-measurement sigma of this flight (heights up to 10 m, docs/math.md §2.9 and §10.2): rotation
  # half-angle ~0.12 rad, horizontal translation ~1.2 m (tilt sigma x range to the node x sqrt 2), height ~0.66 m.
  # (rot x, rot y, rot z in rad; trans x, y, z in m.) The floor stays the filters' default, 0.25 x the paper's R.
  noise_ceiling: &noise_ceiling [0.35, 0.35, 0.35, 3.5, 3.5, 2.0]
  initial_error: &initial_error
    attitude_error_deg: [0.1, -0.1, 0.5]
    velocity_error_m_s: [0.05, -0.05, 0.0]
    position_error_m: [0.1, -0.1, 0.05]

scenario:
  truth:
    type: paper_trajectory          # the default waypoints are the flight of docs/math.md §3/§10.3 (plugins/paper_sim)
    params:
      <<: *earth
      rate_hz: 50
  imu:
    type: imu_simulator             # defaults: the paper's accuracy (plugins/paper_sim/README.md)
    inputs: {truth: truth}
  slv_sim:
    type: cross_light_simulator
    inputs: {truth: truth}
    params:
      <<: *sensor
      rate_hz: 10
      timestamp_jitter_s: 0.005
      pixel_noise_px: 0.5
  slv:
    type: cross_light_solver
    inputs: {observations: slv_sim}
    params: *sensor
  slv_chain:                        # the paper's "SLV only": relative motions chained from the initial pose
    type: slv_chain
    inputs: {slv: slv, initial: truth}
    params:
      initial_attitude_error_deg: [0.1, -0.1, 0.5]
      initial_position_error_m: [0.1, -0.1, 0.05]

reference: truth

methods:
  ins_only:
    propagator:
      type: ins_error_model
      params:
        <<: *earth
    imu: imu
    initial_state: *initial_error

  kf:
    inherits: ins_only
    filter: {type: kalman_filter}
    aiding:
      - channel: slv
        model: {type: relative_pose_paper}

  kf_clone:
    inherits: ins_only
    filter: {type: kalman_filter}
    aiding:
      - channel: slv
        model: {type: relative_pose_clone, params: {<<: *sensor, pixel_noise_px: 0.5}}

  kf_floor:
    inherits: ins_only
    filter: {type: kalman_filter}
    aiding:
      - channel: slv
        model: {type: floor_pattern_pose, params: {<<: *sensor, pattern: grid, grid_spacing_m: 1, pixel_noise_px: 0.5}}

  # Recovery: 0.4 m horizontal and 20 deg heading initial error, with P0 sigmas that cover it: 0.15 m per axis
  # (the error is 2 sigma on each) and 15 deg (20 deg is 1.3 sigma; a 20 deg sigma would leave the grid's 90 deg
  # turns within the ratio the association demands).
  kf_floor_recovery:
    inherits: kf_floor
    propagator:
      type: ins_error_model
      params:
        <<: *earth
        initial_attitude_sigma_deg: [0.1, 0.1, 15]
        initial_position_sigma_m: 0.15
    initial_state:
      attitude_error_deg: [0.1, -0.1, 20]
      velocity_error_m_s: [0.05, -0.05, 0.0]
      position_error_m: [0.3, -0.264575, 0.05]

  # The same error with a prior of 0.4 m per axis: no data can tell a 1 m cell then (the INS error may be a cell
  # off with a probability far above 1/commit_ratio); the model declines to commit and says so, while the
  # cell-independent rows still correct the heading.
  kf_floor_wide_prior:
    inherits: kf_floor_recovery
    propagator: {params: {initial_position_sigma_m: 0.4}}
