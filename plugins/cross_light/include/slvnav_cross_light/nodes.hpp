// The three node types of the slvnav_cross_light plugin library (registered in register.cpp):
//   cross_light_simulator  truth (pose)        -> observations (cross_light), feature_truth (evaluation only)
//   cross_light_solver     observations        -> slv (slv)
//   slv_chain              slv, initial (pose) -> pose (pose)
// The engine calls configure() once with SI values, start() with the RunContext (seed, reporter), consume() for
// each input sample in time order, finish() after the last one and stop(). Counters are accumulated locally, so the
// per-frame path does not allocate, and reported once per run (CountingSource, counting_source.hpp).
#pragma once

#include <slvnav/counting_source.hpp>
#include <slvnav/plugin.hpp>
#include <slvnav/random.hpp>
#include <slvnav_cross_light/slv_chain.hpp>
#include <slvnav_slv_geometry/exposure_clock.hpp>
#include <slvnav_slv_geometry/forward_model.hpp>
#include <slvnav_slv_geometry/solver.hpp>

#include <array>
#include <memory>

namespace slvnav::cross_light {

inline constexpr ParamSpec kSimulatorOwnParams[] = {
    {"pixel_noise", ParamType::kReal, "px", "0.5", 0, kNoMax, 0, nullptr,
     "uniform noise in [-a, a] on each coordinate of each of the four feature pixels"},
    {"keep_segment", ParamType::kBool, "", "false", 0, 0, 0, nullptr,
     "keep the image-tracked segment and node while they pass the gates (longer relative chains)"},
    {"floor_features", ParamType::kBool, "", "false", 0, 0, 0, nullptr,
     "fill the floor_features port with every grid feature of each frame (for floor_features_pose; off: empty)"},
    {"feature_max_incidence", ParamType::kReal, "deg", "60", 1, 89, 0, nullptr,
     "floor_features: a node or crossing is seen only when its ray meets the floor within this angle of the normal"},
    {"feature_node_clearance", ParamType::kReal, "m", "0.05", 0, kNoMax, 0, nullptr,
     "floor_features: laser/grid crossings closer than this to a node are left out (their grid line is ambiguous)"},
};
inline constexpr auto kSimulatorParams =
    concat_params(kSensorParams, kMountingErrorParams, kFloorPatternParams, kExposureClockParams, kTrackParams,
                  kSimulatorOwnParams);
inline constexpr PortDecl kSimulatorInputs[] = {{"truth", SampleKind::kPose}};
/// `observations` carry what a camera gives (pixels and an image track); `feature_truth` (one sample per
/// observation, same timestamp) is the truth of what each frame shows, for evaluation only: the graph refuses to
/// wire it into any node or method.
inline constexpr PortDecl kSimulatorOutputs[] = {{"observations", SampleKind::kCrossLight},
                                                 {"feature_truth", SampleKind::kFeatureTruth},
                                                 {"floor_features", SampleKind::kFloorFeatures}};

/// Simulates the cross-light sensor of docs/math.md §3 over the floor pattern from the truth trajectory. The frame's
/// track comes from the image-continuity tracker the detector uses (feature_track.hpp), over the noisy pixels.
/// Port `floor_features` carries every grid feature of each frame (ForwardModel::floor_features) with the same
/// pixel noise, drawn from its own random stream so that the `observations` do not change when it is used.
class CrossLightSimulatorNode final : public CountingSource {
 public:
  Status configure(const Params& params) override;
  Status start(const RunContext& context) override;
  Status consume(int input_port, const Sample& sample, Emitter& out) override;

  /// For tests: the model built by configure().
  const ForwardModel* model() const { return model_.get(); }

 private:
  void render_at(Timestamp t_exposure, const Mat3& C_bw, const Vec3& p_w, Emitter& out);
  void emit_floor_features(Timestamp t_exposure, const CameraPose& pose, Emitter& out);
  void report_counters(Reporter& reporter) override;

  std::unique_ptr<ForwardModel> model_;
  ExposureClock clock_;
  double pixel_noise_ = 0.5;
  bool keep_segment_ = false;
  bool floor_features_ = false;
  double feature_max_incidence_ = 1.0;
  double feature_node_clearance_ = 0.05;
  Xoshiro256 feature_rng_;
  std::int64_t feature_frames_ = 0;

  Xoshiro256 rng_;
  TrackGates track_gates_;
  FeatureTracker tracker_;
  std::array<std::int64_t, static_cast<int>(FrameReason::kCount)> reason_counts_{};
};

inline constexpr ParamSpec kSolverOwnParams[] = {
    {"relative_max_gap", ParamType::kReal, "s", "0", 0, kMaxSeconds, 0, nullptr,
     "form relative motion only when the previous frame is at most this old; 0 = no limit"},
};
inline constexpr auto kSolverParams = concat_params(kSensorParams, kSolverOwnParams);
inline constexpr PortDecl kSolverInputs[] = {{"observations", SampleKind::kCrossLight}};
inline constexpr PortDecl kSolverOutputs[] = {{"slv", SampleKind::kSlv}};

/// Turns cross-light observations into SLV measurements (eqs 1-19 with the errata of docs/math.md §2).
class CrossLightSolverNode final : public CountingSource {
 public:
  Status configure(const Params& params) override;
  Status start(const RunContext& context) override;
  Status consume(int input_port, const Sample& sample, Emitter& out) override;

 private:
  void report_counters(Reporter& reporter) override;

  std::unique_ptr<CrossLightSolver> solver_;
  Timestamp max_gap_ns_ = 0;
  std::array<std::int64_t, static_cast<int>(SolveReason::kCount)> reason_counts_{};
  std::int64_t relative_ = 0;
  std::int64_t absolute_only_ = 0;
};

inline constexpr ParamSpec kChainParams[] = {
    {"initial_attitude_error", ParamType::kRealVector, "deg", "[0, 0, 0]", kNoMin, kNoMax, 3, nullptr,
     "phi (world frame): the chain starts at C_bw = Exp(phi) C_bw_true"},
    {"initial_position_error", ParamType::kRealVector, "m", "[0, 0, 0]", kNoMin, kNoMax, 3, nullptr,
     "the chain starts at p_w = p_w_true + this (world ENU)"},
};
inline constexpr PortDecl kChainInputs[] = {{"slv", SampleKind::kSlv}, {"initial", SampleKind::kPose}};
inline constexpr PortDecl kChainOutputs[] = {{"pose", SampleKind::kPose}};

/// The paper's "SLV only" method (docs/math.md §7).
class SlvChainNode final : public CountingSource {
 public:
  Status configure(const Params& params) override;
  Status start(const RunContext& context) override;
  Status consume(int input_port, const Sample& sample, Emitter& out) override;

 private:
  void report_counters(Reporter& reporter) override;

  Vec3 phi0_ = Vec3::Zero();
  Vec3 dp0_ = Vec3::Zero();
  SlvChain chain_;
  std::int64_t relative_ = 0;
  std::int64_t holds_ = 0;
  std::int64_t before_initial_ = 0;
};

}  // namespace slvnav::cross_light
