// slv_chain node: the paper's "SLV only" method (docs/math.md §7).
#include <slvnav_cross_light/nodes.hpp>

namespace slvnav::cross_light {

Status SlvChainNode::configure(const Params& params) {
  const auto& phi = params.reals("initial_attitude_error");
  const auto& dp = params.reals("initial_position_error");
  phi0_ = Vec3(phi[0], phi[1], phi[2]);
  dp0_ = Vec3(dp[0], dp[1], dp[2]);
  return Status::ok();
}

Status SlvChainNode::start(const RunContext& context) {
  count_into(context.reporter);
  chain_ = SlvChain{};
  relative_ = 0;
  holds_ = 0;
  before_initial_ = 0;
  return Status::ok();
}

Status SlvChainNode::consume(int input_port, const Sample& sample, Emitter& out) {
  if (input_port == 1) {
    const PoseSample* truth = std::get_if<PoseSample>(&sample);
    if (truth == nullptr) return Status::error("slv_chain: input 'initial' expects pose samples");
    // Only the first sample matters; the rest of the stream (often the whole truth trajectory) is ignored.
    if (!chain_.initialized()) chain_.initialize(so3_exp(phi0_) * truth->C_bw, truth->p_w + dp0_);
    return Status::ok();
  }
  const SlvMeasurement* m = std::get_if<SlvMeasurement>(&sample);
  if (input_port != 0 || m == nullptr) return Status::error("slv_chain: input 'slv' expects slv samples");
  if (!chain_.initialized()) {
    ++before_initial_;
    return Status::ok();
  }
  if (chain_.step(*m)) ++relative_;
  else ++holds_;
  PoseSample pose;
  pose.t = m->t;
  pose.C_bw = chain_.C_bw();
  pose.p_w = chain_.p_w();
  out.emit(0, pose);
  return Status::ok();
}

void SlvChainNode::report_counters(Reporter& reporter) {
  reporter.count("epochs_relative", relative_);
  reporter.count("holds", holds_);
  reporter.count("slv_before_initial", before_initial_);
}

}  // namespace slvnav::cross_light
