# The paper's five methods as published (copied from config/paper/compare.yaml: INS only, SLV only, KF, Sage-Husa
# beta = 0.1, adaptive Sage-Husa with the beta matrix, all with relative_pose_paper; no gate, eq 44, fixed R), the
# same three filters with our safeguards (kf_gated, beta_0_1_safeguarded, beta_matrix_safeguarded), and the
# consistent SLV models of docs/math.md §5.4 in the same three filters: stochastic cloning (relative_pose_clone,
# §5.4 a) and absolute localisation on the known 1 m grid (floor_pattern_pose, §5.4 b). Both derive R from the
# pixel noise.
#
#   slvnav compare config/consistent/compare_all.yaml [--seeds 20]
#
# The scenario runs once; its streams are replayed bit-identically into every method. Every filtered method
# inherits `ins_only` (same INS, same initial error) and changes only what the paper changes.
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
  # (Ours, not the paper's: used by the *_safeguarded variants only.) Ceiling of the adapted noise from the
  # sensor's own noise, not from the paper's R (docs/math.md §10.7): about 3x the worst relative-measurement sigma of
  # this flight (heights up to 10 m, docs/math.md §2.9 and §10.2): rotation half-angle ~0.12 rad, horizontal translation
  # ~1.2 m (tilt sigma x range to the node x sqrt 2), height ~0.66 m. (rot x, rot y, rot z in rad; trans x, y, z
  # in m.) The floor stays the filters' default, 0.25 x the paper's R.
  noise_ceiling: &noise_ceiling [0.35, 0.35, 0.35, 3.5, 3.5, 2.0]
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

  # ---- our safeguards on the paper's filters and model (NOT in the paper): the same three filters with the
  # ---- chi-square innovation gate (0.999, after the adaptation, docs/math.md §10.1) and, for Sage-Husa, the robust
  # ---- per-channel estimator (floor 0.25 x R0, ceiling from the sensor's noise, §10.7, warm-up, §6.3)
  kf_gated:
    inherits: kf
    filter: {type: kalman_filter, params: {gate_probability: 0.999}}

  beta_0_1_safeguarded:
    inherits: kf
    filter: {type: sage_husa_filter, params: {beta: 0.1, estimator: robust, gate_probability: 0.999, noise_ceiling_sigma: *noise_ceiling}}

  beta_matrix_safeguarded:
    inherits: kf
    filter: {type: adaptive_sage_husa_filter, params: {beta: [0.1, 0.1, 0.1, 0, 0, 0.1], estimator: robust, gate_probability: 0.999, noise_ceiling_sigma: *noise_ceiling}}

  # ---- consistent models (not in the paper): R from the sensor's pixel noise, so the filters take U0 = R; the
  # ---- filters' defaults, i.e. with our gate (0.999) and the robust estimator ----
  kf_clone:
    inherits: ins_only
    filter: {type: kalman_filter}
    aiding:
      - channel: slv
        model: {type: relative_pose_clone, params: {<<: *sensor, pixel_noise_px: 0.5}}

  beta_0_1_clone:
    inherits: kf_clone
    filter: {type: sage_husa_filter, params: {beta: 0.1}}

  beta_matrix_clone:
    inherits: kf_clone
    filter: {type: adaptive_sage_husa_filter, params: {beta: [0.1, 0.1, 0.1, 0, 0, 0.1]}}

  kf_floor:
    inherits: ins_only
    filter: {type: kalman_filter}
    aiding:
      - channel: slv
        model: {type: floor_pattern_pose, params: {<<: *sensor, pattern: grid, grid_spacing_m: 1, pixel_noise_px: 0.5}}

  beta_0_1_floor:
    inherits: kf_floor
    filter: {type: sage_husa_filter, params: {beta: 0.1}}

  beta_matrix_floor:
    inherits: kf_floor
    filter: {type: adaptive_sage_husa_filter, params: {beta: [0.1, 0.1, 0.1, 0, 0, 0.1]}}
