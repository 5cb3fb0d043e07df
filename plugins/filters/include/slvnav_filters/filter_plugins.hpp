// slvnav filters: the three registered filter types, thin wrappers around the one ErrorStateFilter.
//
//   kalman_filter              fixed U = r_scale * R (beta = 0 on every channel)
//   sage_husa_filter           eq 44 with one forgetting factor beta for all channels
//   adaptive_sage_husa_filter  eq 44 with the forgetting-factor matrix diag(beta_1..beta_6) (eq 45, 6 entries; the
//                              rows of a longer measurement, e.g. pixel rows, past the sixth take beta_6)
//
// The engine calls configure() once, start(), initialize(P0) with the propagator's P0, then predict()/update() in
// time order from one thread, and stop(). stop() adds the run's counters to the node's summary.json entry.
#pragma once

#include <slvnav_filters/error_state_filter.hpp>

#include <slvnav/plugin.hpp>

namespace slvnav::filters {

/// Words of the kChoice parameters, in the order of GateOrder and EstimatorMode (checked in filter_plugins.cpp).
inline constexpr const char* kGateOrderChoices = "after_adapt|before_adapt";
inline constexpr const char* kEstimatorChoices = "robust|paper";

/// Parameters every type accepts (YAML keys = names; all are unit-less or in the model's channel units).
#define SLVNAV_FILTER_COMMON_PARAMS                                                                              \
  ParamSpec{"gate_probability", ParamType::kReal, "", "0.999", 0.5, 1.0, 0, nullptr,                             \
            "OUR safeguard, not the paper's: chi-square innovation gate probability for the measurement's "      \
            "dimension; 1 = no gate (the paper's methods, config/paper)"},                                       \
      ParamSpec{"r_scale", ParamType::kReal, "", "1", 1e-12, 1e12, 0, nullptr,                                   \
                "multiplies the model's nominal R (variance) to give U0"}

/// Parameters of the noise estimator and its safeguards, which act in the adaptive types. kalman_filter (U = U0)
/// declares them with kInertForThisType (flags F): accepted and checked, so that methods inherit each other's
/// settings across the three types, and listed by `slvnav plugins kalman_filter` apart, as without effect.
#define SLVNAV_FILTER_ADAPTIVE_PARAMS(F)                                                                         \
  ParamSpec{"gate_order", ParamType::kChoice, "", "after_adapt", 0, 0, 0, kGateOrderChoices,                     \
            "with the gate (ours): after_adapt gates with the adapted U (docs/math.md §10.1); before_adapt: §6.3 as first written (can lock out)", F}, \
      ParamSpec{"estimator", ParamType::kChoice, "", "robust", 0, 0, 0, kEstimatorChoices,                       \
                "robust (ours): clamped per-channel Sage-Husa with warm-up; paper: eq 44 on the full matrix, "   \
                "plus only an eigenvalue floor when its result is not positive definite", F},                    \
      ParamSpec{"warmup_updates", ParamType::kInt, "", "20", 0, 1e9, 0, nullptr,                                 \
                "robust only (ours): N_w, epochs during which a channel is not adapted while H P H^T > (1-beta)/beta U", F}, \
      ParamSpec{"u_min_factor", ParamType::kReal, "", "0.25", 1e-12, 1e12, 0, nullptr,                           \
                "robust only (ours): floor of each adapted U_ii as a multiple of the nominal r_scale*R_ii", F,   \
                "<= u_max_factor"},                                                                              \
      ParamSpec{"u_max_factor", ParamType::kReal, "", "10000", 1e-12, 1e16, 0, nullptr,                          \
                "robust only (ours): ceiling of each adapted U_ii as a multiple of r_scale*R_ii; set from the sensor (docs/math.md §10.7)", F}, \
      ParamSpec{"noise_floor_sigma", ParamType::kRealVector, "", "[0, 0, 0, 0, 0, 0]", 0.0, kNoMax, 6, nullptr,  \
                "robust only (ours): absolute std floor per row in the model's units (0 = unused; rows past the sixth: the sixth's)", F}, \
      ParamSpec{"noise_ceiling_sigma", ParamType::kRealVector, "", "[0, 0, 0, 0, 0, 0]", 0.0, kNoMax, 6, nullptr, \
                "robust only (ours): absolute std ceiling per row, model's units (0 = unused; rows past the sixth: the sixth's)", F}

inline constexpr ParamSpec kKalmanFilterParams[] = {SLVNAV_FILTER_COMMON_PARAMS,
                                                    SLVNAV_FILTER_ADAPTIVE_PARAMS(kInertForThisType)};
inline constexpr ParamSpec kSageHusaFilterParams[] = {
    SLVNAV_FILTER_COMMON_PARAMS, SLVNAV_FILTER_ADAPTIVE_PARAMS(0),
    ParamSpec{"beta", ParamType::kReal, "", "0.1", 0.0, 1.0, 0, nullptr,
              "forgetting factor of eq 44, the same on every channel (paper: 0.1; 0 = kalman_filter)"}};
inline constexpr ParamSpec kAdaptiveSageHusaFilterParams[] = {
    SLVNAV_FILTER_COMMON_PARAMS, SLVNAV_FILTER_ADAPTIVE_PARAMS(0),
    ParamSpec{"beta", ParamType::kRealVector, "", "[0.1, 0.1, 0.1, 0, 0, 0.1]", 0.0, 1.0, 6, nullptr,
              "forgetting factor per row, eq 45 (rot x, y, z, trans x, y, z); rows past the sixth take the sixth's"}};

#undef SLVNAV_FILTER_COMMON_PARAMS
#undef SLVNAV_FILTER_ADAPTIVE_PARAMS

/// Base of the three types; `Kind` decides only how `beta` is read.
class ErrorStateFilterPlugin : public Filter {
 public:
  enum class Kind { kKalman, kSageHusa, kAdaptiveSageHusa };

  Status configure(const Params& params) override;
  Status start(const RunContext& context) override;
  void stop() override;
  Status initialize(const ErrorMatrix& P0) override { return filter_.initialize(P0); }
  void predict(const ErrorTransition& transition) override { filter_.predict(transition); }
  UpdateResult update(const Linearization& measurement, ErrorVector& dx) override;
  const ErrorMatrix& covariance() const override { return filter_.covariance(); }

  /// The implementation, for tests and diagnostics.
  const ErrorStateFilter& core() const { return filter_; }

 protected:
  explicit ErrorStateFilterPlugin(Kind kind) : kind_(kind) {}

 private:
  Kind kind_;
  ErrorStateFilter filter_;
  Reporter* reporter_ = nullptr;
};

class KalmanFilterPlugin final : public ErrorStateFilterPlugin {
 public:
  KalmanFilterPlugin() : ErrorStateFilterPlugin(Kind::kKalman) {}
};

class SageHusaFilterPlugin final : public ErrorStateFilterPlugin {
 public:
  SageHusaFilterPlugin() : ErrorStateFilterPlugin(Kind::kSageHusa) {}
};

class AdaptiveSageHusaFilterPlugin final : public ErrorStateFilterPlugin {
 public:
  AdaptiveSageHusaFilterPlugin() : ErrorStateFilterPlugin(Kind::kAdaptiveSageHusa) {}
};

/// Reads the common parameters and beta (per kind) into a FilterConfig. The engine has checked everything the
/// declarations above say; the one rule they cannot say (a floor above its ceiling, where 0 means unused) is
/// checked here, and the error names the YAML key.
Status read_filter_config(const Params& params, ErrorStateFilterPlugin::Kind kind, FilterConfig& out);

}  // namespace slvnav::filters
