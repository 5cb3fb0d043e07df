# The paper's five-method comparison (Wang et al. 2019, Section 4.2, Figures 5-7): INS only, SLV only, KF,
# Sage-Husa with a scalar forgetting factor beta = 0.1, and adaptive Sage-Husa with the forgetting-factor matrix,
# all on one simulated flight (Section 4.1, Figure 4).
#
#   slvnav compare config/paper/compare.yaml
#
# The scenario runs once; its streams are replayed bit-identically into every method. Every filtered method
# inherits `ins_only` (same INS, same initial error) and changes only what the paper changes. The methods are the
# paper's as published (no innovation gate, eq 44 as printed, fixed R); our safeguarded variants of the same
# filters run beside them in config/consistent/compare_all.yaml.
# The Figure 5 sweep over beta is sweep_beta.yaml (it includes this file).
schema_version: 1
seed: 2019
duration_s: 300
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
    label: INS only
    propagator:
      type: ins_error_model
      params:
        <<: *earth
    imu: imu
    initial_state: *initial_error

  slv_only:
    label: SLV only
    pose_channel: slv_chain

  # The three filters as published: no innovation gate (gate_probability: 1; the filters' default gate is our
  # safeguard, not the paper's), fixed R0 = the paper's R, and for the Sage-Husa filters eq 44 itself on the full
  # matrix (estimator: paper): no floor, ceiling or warm-up. The one addition is the PD guard (docs/math.md §6.1: eq 44
  # can make U indefinite, and then the update is impossible): only when eq 44's U is not positive definite, its
  # non-positive eigenvalues are raised to 1e-9 x its largest |eigenvalue|; counted in summary.json as
  # noise_eq44_pd_guard (plugins/filters/README.md).
  kf:
    label: KF
    inherits: ins_only
    filter: {type: kalman_filter, params: {gate_probability: 1}}   # fixed R: the paper's diag[0.3 deg, 1.5 deg, 1.5 deg, 3 mm, 3 mm, 7 mm]^2
    aiding:
      - channel: slv
        model: {type: relative_pose_paper}   # eqs 31-41 with the errata of docs/math.md §5

  beta_0_1:
    label: "beta = 0.1"
    inherits: kf
    filter: {type: sage_husa_filter, params: {beta: 0.1, estimator: paper, gate_probability: 1}}

  beta_matrix:
    label: beta matrix
    inherits: kf
    filter: {type: adaptive_sage_husa_filter, params: {beta: [0.1, 0.1, 0.1, 0, 0, 0.1], estimator: paper, gate_probability: 1}}
