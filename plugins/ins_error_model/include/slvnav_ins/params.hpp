// Declared parameters of `ins_error_model` (YAML key = name + "_" + unit). Used by register.cpp for the manifest
// and by read_config(); the engine checks everything declared here (type, length, bounds, choices, rules) and
// converts to SI before configure(), so read_config() re-checks none of it.
#pragma once

#include <slvnav/params.hpp>

namespace slvnav::ins {

/// Words of the kChoice parameters, in the order of the enums they map to (checked in ins_propagator.cpp).
inline constexpr const char* kGravityChoices = "normal|constant";
inline constexpr const char* kQdMethodChoices = "van_loan|paper";

inline constexpr ParamSpec kInsErrorModelParams[] = {
    {"latitude", ParamType::kReal, "deg", "20", -90.0, 90.0, 0, nullptr,
     "latitude of the world origin: sets Earth rate in ENU and normal gravity"},
    {"longitude", ParamType::kReal, "deg", "110", -180.0, 360.0, 0, nullptr,
     "longitude of the world origin; informative (the local ENU model does not use it)"},
    {"reference_height", ParamType::kReal, "m", "10", -1000.0, 20000.0, 0, nullptr,
     "ellipsoid height of the world origin (z_w = 0), for normal gravity"},
    {"earth_rate", ParamType::kBool, "", "true", 0, 0, 0, nullptr,
     "include Earth rotation in mechanization and F; must match the IMU simulator"},
    {"gravity", ParamType::kChoice, "", "normal", 0, 0, 0, kGravityChoices,
     "normal: WGS-84 normal gravity at reference_height + z_w; constant: gravity_constant"},
    {"gravity_constant", ParamType::kReal, "m_s2", "9.80665", 0.0, 30.0, 0, nullptr,
     "gravity magnitude when gravity = constant", kMinExclusive},
    {"gravity_tilt", ParamType::kRealVector, "deg", "[0, 0]", -5.0, 5.0, 2, nullptr,
     "angles of the up direction (-g) from z_w towards +x_w and +y_w, for a world frame not levelled with gravity "
     "(a motion-capture room's: V1_01's vicon frame, about [0.22, 0])"},
    {"gravity_height_coupling", ParamType::kBool, "", "false", 0, 0, 0, nullptr,
     "add the delta-g/height term d g_z/d z to F (the paper omits it)", 0,
     "when true: gravity = normal"},
    {"gyro_arw", ParamType::kReal, "deg_sqrt_h", "0.05", 0.0, 1.0e3, 0, nullptr,
     "gyro angle random walk (white rate noise), body; q_g = ARW^2"},
    {"gyro_bias_sigma", ParamType::kReal, "deg_h", "1", 0.0, 1.0e6, 0, nullptr,
     "1-sigma of the random-constant gyro bias eps_b (initial covariance)", kMinExclusive},
    {"gyro_markov_sigma", ParamType::kReal, "deg_h", "1", 0.0, 1.0e6, 0, nullptr,
     "steady-state 1-sigma of the gyro Markov bias eps_r; q_r = 2 sigma^2 / tau; also its P0", kMinExclusive},
    {"gyro_markov_tau", ParamType::kReal, "s", "300", 1.0e-3, 1.0e9, 0, nullptr,
     "correlation time T_g of the gyro Markov bias"},
    {"accel_markov_sigma", ParamType::kReal, "mg", "1", 0.0, 1.0e6, 0, nullptr,
     "steady-state 1-sigma of the accelerometer Markov bias nabla; q_a = 2 sigma^2 / tau; also its P0",
     kMinExclusive},
    {"accel_markov_tau", ParamType::kReal, "s", "300", 1.0e-3, 1.0e9, 0, nullptr,
     "correlation time T_a of the accelerometer Markov bias"},
    {"accel_white", ParamType::kReal, "ug_sqrt_hz", "0", 0.0, 1.0e7, 0, nullptr,
     "accelerometer white noise density into dv (not in the paper; 0 reproduces it)"},
    {"qd_method", ParamType::kChoice, "", "van_loan", 0, 0, 0, kQdMethodChoices,
     "van_loan: per-step Simpson/Van Loan accumulation; paper: Gamma (q/T) Gamma^T over the interval"},
    {"linearization_interval", ParamType::kReal, "s", "0", 0.0, 1.0, 0, nullptr,
     "van_loan: 0 linearises the error model at every IMU step; > 0 (ours) once per group of consecutive steps "
     "this long (a 200 Hz IMU at 0.02: the accuracy of a 50 Hz one, a quarter of the transition cost)"},
    {"initial_attitude_sigma", ParamType::kRealVector, "deg", "[0.1, 0.1, 0.5]", 0.0, 180.0, 3, nullptr,
     "1-sigma of phi in world E, N, U (about roll/pitch/heading) for P0", kMinExclusive},
    {"initial_velocity_sigma", ParamType::kReal, "m_s", "0.05", 0.0, 1.0e4, 0, nullptr,
     "1-sigma of dv per world axis for P0", kMinExclusive},
    {"initial_position_sigma", ParamType::kReal, "m", "0.1", 0.0, 1.0e6, 0, nullptr,
     "1-sigma of dP per world axis for P0", kMinExclusive},
    {"orthonormalize_every", ParamType::kInt, "", "100", 1.0, 1.0e9, 0, nullptr,
     "IMU steps between re-orthonormalisations of C_bw"},
};

}  // namespace slvnav::ins
