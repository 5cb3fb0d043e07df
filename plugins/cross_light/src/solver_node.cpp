// cross_light_solver node: cross-light observations -> SLV measurements.
#include <slvnav_cross_light/nodes.hpp>

namespace slvnav::cross_light {

Status CrossLightSolverNode::configure(const Params& params) {
  const SensorSettings settings = sensor_settings_from_params(params);
  SensorConfig sensor;
  if (Status st = build_sensor(settings, sensor); !st) return st;
  max_gap_ns_ = from_seconds(params.real("relative_max_gap"));
  solver_ = std::make_unique<CrossLightSolver>(sensor);
  solver_->set_max_gap(max_gap_ns_);
  return Status::ok();
}

Status CrossLightSolverNode::start(const RunContext& context) {
  if (!solver_) return Status::error("cross_light_solver: start() before a successful configure()");
  count_into(context.reporter);
  solver_->reset();
  reason_counts_.fill(0);
  relative_ = 0;
  absolute_only_ = 0;
  return Status::ok();
}

Status CrossLightSolverNode::consume(int input_port, const Sample& sample, Emitter& out) {
  const CrossLightObservation* obs = std::get_if<CrossLightObservation>(&sample);
  if (input_port != 0 || obs == nullptr) {
    return Status::error("cross_light_solver: input 'observations' expects cross_light samples");
  }
  SlvMeasurement m;
  const SolveReason reason = solver_->process(*obs, m);
  ++reason_counts_[static_cast<int>(reason)];
  if (reason != SolveReason::kOk) return Status::ok();  // a dropped frame is a result, not an error
  if (m.has_relative) ++relative_;
  else ++absolute_only_;
  out.emit(0, m);
  return Status::ok();
}

void CrossLightSolverNode::report_counters(Reporter& reporter) {
  for (int r = 0; r < static_cast<int>(SolveReason::kCount); ++r) {
    reporter.count(solve_reason_name(static_cast<SolveReason>(r)), reason_counts_[r]);
  }
  reporter.count("frames_relative", relative_);
  reporter.count("frames_absolute_only", absolute_only_);
}

}  // namespace slvnav::cross_light
