// The registered filter types; see filter_plugins.hpp.
#include <slvnav_filters/filter_plugins.hpp>

#include <cstdio>

#include <algorithm>
#include <string>

namespace slvnav::filters {
namespace {

// A lock-out (docs/math.md §10.1) shows as a long run of gate rejections; warn once per run of this length.
constexpr std::int64_t kLockoutWarnRun = 50;

static_assert(choice_index(kGateOrderChoices, "after_adapt") == static_cast<int>(GateOrder::kAfterAdapt));
static_assert(choice_index(kGateOrderChoices, "before_adapt") == static_cast<int>(GateOrder::kBeforeAdapt));
static_assert(choice_index(kEstimatorChoices, "robust") == static_cast<int>(EstimatorMode::kRobust));
static_assert(choice_index(kEstimatorChoices, "paper") == static_cast<int>(EstimatorMode::kPaper));

void read_channels(const Params& params, const char* name, ChannelArray& out) {
  // One entry per measurement row (the declaration fixes the six of the paper's rows); rows past the list take
  // its last entry, so the same six also configure the longer pixel-space measurements, whose rows are all alike.
  const std::vector<double>& v = params.reals(name);
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = v[std::min(i, v.size() - 1)];
}

}  // namespace

Status read_filter_config(const Params& params, ErrorStateFilterPlugin::Kind kind, FilterConfig& out) {
  FilterConfig c;
  c.gate_probability = params.real("gate_probability");
  c.gate_order = params.choice<GateOrder>("gate_order");
  c.noise.mode = params.choice<EstimatorMode>("estimator");
  c.noise.warmup_updates = static_cast<int>(params.integer("warmup_updates"));
  c.noise.u_min_factor = params.real("u_min_factor");
  c.noise.u_max_factor = params.real("u_max_factor");
  read_channels(params, "noise_floor_sigma", c.noise.floor_sigma);
  read_channels(params, "noise_ceiling_sigma", c.noise.ceiling_sigma);
  for (std::size_t i = 0; i < c.noise.floor_sigma.size(); ++i) {
    const double lo = c.noise.floor_sigma[i], hi = c.noise.ceiling_sigma[i];
    if (lo > 0.0 && hi > 0.0 && lo > hi) {
      return Status::error("noise_floor_sigma[" + std::to_string(i) + "] = " + std::to_string(lo) +
                           " exceeds noise_ceiling_sigma[" + std::to_string(i) + "] = " + std::to_string(hi));
    }
  }
  c.r_scale = params.real("r_scale");
  switch (kind) {
    case ErrorStateFilterPlugin::Kind::kKalman:
      c.noise.beta.fill(0.0);
      break;
    case ErrorStateFilterPlugin::Kind::kSageHusa:
      c.noise.beta.fill(params.real("beta"));
      break;
    case ErrorStateFilterPlugin::Kind::kAdaptiveSageHusa:
      read_channels(params, "beta", c.noise.beta);
      break;
  }
  out = c;
  return Status::ok();
}

Status ErrorStateFilterPlugin::configure(const Params& params) {
  FilterConfig config;
  if (Status s = read_filter_config(params, kind_, config); !s) return s;
  return filter_.configure(config);
}

Status ErrorStateFilterPlugin::start(const RunContext& context) {
  reporter_ = context.reporter;
  return Status::ok();
}

UpdateResult ErrorStateFilterPlugin::update(const Linearization& measurement, ErrorVector& dx) {
  UpdateResult r = filter_.update(measurement, dx);
  if (reporter_ != nullptr && filter_.stats().consecutive_rejections == kLockoutWarnRun) {
    // The filter cannot tell the two causes apart; it names both, with the figures that tell a user which.
    char figures[96];
    std::snprintf(figures, sizeof figures, " (last NIS %.4g on %d rows, gate %.4g)", r.nis, r.dim,
                  filter_.gate_threshold(r.dim));
    reporter_->warn(std::to_string(kLockoutWarnRun) + " consecutive measurement updates rejected by the innovation gate" +
                    figures +
                    ": the measurements no longer fit the state. Either the noise U is far below the real "
                    "measurement noise (docs/math.md §10.1; check r_scale, u_max_factor, gate_order), or the model's "
                    "data association is wrong or lost (see its counters in summary.json)");
  }
  return r;
}

void ErrorStateFilterPlugin::stop() {
  if (reporter_ == nullptr) return;
  const FilterStats& s = filter_.stats();
  // Counters are summed once here rather than per event, so the update path never builds strings.
  reporter_->count("updates", s.updates);
  reporter_->count("updates_accepted", s.accepted);
  reporter_->count("updates_rejected_gate", s.rejected_gate);
  reporter_->count("updates_skipped_not_positive_definite", s.skipped_not_pd);
  reporter_->count("noise_not_positive_definite", s.noise_not_pd);
  reporter_->count("updates_skipped_non_finite", s.skipped_non_finite);
  reporter_->count("updates_skipped_no_clone", s.skipped_no_clone);
  reporter_->count("noise_eq44_pd_guard", s.eq44_pd_guard);
  reporter_->count("noise_eq44_pd_guard_eigenvalues", s.eq44_pd_guard_eigenvalues);
  reporter_->count("noise_clamped_floor", s.clamped_floor);
  reporter_->count("noise_clamped_ceiling", s.clamped_ceiling);
  reporter_->count("noise_held_warmup", s.held_warmup);
}

}  // namespace slvnav::filters
