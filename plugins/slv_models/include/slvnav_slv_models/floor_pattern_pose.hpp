// slvnav slv_models: absolute localisation on the known floor pattern (docs/math.md §5.4 b), with the data association
// (which line, which node) made from the data and the INS prior alone, as an explicit, reported process.
//
// Who calls what: the engine calls prior_covariance() with the filter's error covariance at the frame's time,
// linearize() with an SlvMeasurement (the pixels of one frame and the solver's segment-frame pose) and the nominal
// state propagated to its time; the filter updates with the Linearization; the engine calls on_corrected() with
// the result and reads state_label() ("acquiring", "tracking", "lost") into updates.csv.
//
// What a frame tells about the floor: its node pixel's ray, cut with the floor z_w = 0 using the INS attitude and
// height (good to a fraction of a degree and a few centimetres once the tilt and height rows have run), gives the
// node's place as the INS sees it, node_pred = true node + e + noise, where e is the INS horizontal position error
// (the error state's dP_E, dP_N). Its covariance: the pixel noise through the ray, plus the INS attitude and height
// uncertainty from the prior. The pattern is invariant under its symmetries (the grid: 90 deg turns and one-cell
// shifts), so the frame alone says e only modulo the cell; the INS prior N(0, P_hh) decides between the cells.
//
// Association, per frame (the X_o sign and the 90 deg ambiguity: the pattern direction whose SLV heading is nearest
// the INS heading, unless the INS heading sigma leaves a second direction within commit_ratio; then no rows):
//   acquiring  the hypotheses are every cell shift k the prior does not exclude (|e| up to 5 sigma; grid: e = e_bar
//              - k s, e_bar the mean of a window of frames' wrapped offsets, adjusted for the filter's horizontal
//              corrections since each frame; segments: every segment and sign), scored by the prior
//              N(0, P_hh + Sigma_e). The model commits when at least acquire_frames consistent frames are in the
//              window and the best hypothesis is commit_ratio times likelier than all others together. Until then
//              it forms the rows that do not depend on the cell, through relative_pose_clone with the grid's
//              direction known: pairs of frames of one track with only the node projected out (14 rows: both
//              frames' attitude, heading included, and height, and the motion between them, so the horizontal
//              uncertainty stops growing), and for a frame that pairs with nothing its 8 rows with the node
//              projected out (6 rows: attitude and height). Segments: the line is projected out whole. While
//              the INS heading is far off (see below), the frame's own 8 rows with the node projected out, about
//              its SLV heading, instead (the relative rows would be expanded about a heading tens of degrees off).
//   tracking   the prior alone must still single out the cell the INS is in by commit_ratio (else, e.g. after an
//              outage, -> lost, cause prior_uncertain); each frame is associated with its likeliest cell, which must
//              win by commit_ratio, and its 8 rows must pass the model's own gate on the innovation with the prior
//              (NIS against chi-square at association_gate_probability); a frame that fails either is a misfit and
//              is not used. A run of loss_gate_run misfits (cause gate_run: a wrong cell, or the INS drifted past a
//              cell boundary), or the last loss_window frames' NIS sum above its chi-square bound (cause
//              innovation_window), -> lost.
//   lost       the epoch at which a loss is declared (no rows); the next frame starts acquiring afresh.
// Every transition is counted (association_commits, association_lost_<cause>) and warned with its time and cause.
// Without a prior (no filter, or a test that calls linearize() alone) the prior is taken as exact: the nearest cell.
//
// Measurement (8 pixel rows, z = predicted - measured): the four feature pixels predicted from the INS state and the
// associated floor line and node (pixel_measurement.hpp), minus the observed pixels; H = d pixels / d [phi, dP] at
// the prediction, R = sigma_px^2 I_8 (sigma_px^2 = a^2/3). The solver's pose serves only the heading of the frame
// (association, and the relinearisation about the SLV heading when the INS heading is far off).
#pragma once

#include <slvnav_slv_models/pixel_measurement.hpp>
#include <slvnav_slv_models/relative_pose_clone.hpp>

#include <slvnav_slv_geometry/sensor.hpp>

#include <slvnav/plugin.hpp>

#include <deque>

namespace slvnav::slv_models {

inline constexpr PortDecl kFloorPatternPoseInputs[] = {{"slv", SampleKind::kSlv}};

inline constexpr ParamSpec kFloorPatternPoseOwnParams[] = {
    {"pixel_noise", ParamType::kReal, "px", "0.5", 0.0, 1e6, 0, nullptr,
     "half-width a of the uniform pixel noise: R = (a^2/3) I on the 8 pixel rows", kMinExclusive},
    {"commit_ratio", ParamType::kReal, "", "1000", 1, kNoMax, 0, nullptr,
     "likelihood ratio by which the best association hypothesis must beat all others together (commit, keep)"},
    {"acquire_frames", ParamType::kInt, "", "3", 1, 1000, 0, nullptr,
     "consistent frames in the acquisition window before a commit"},
    {"acquire_window", ParamType::kReal, "s", "2", 0, kMaxSeconds, 0, nullptr,
     "frames older than this leave the acquisition window"},
    {"association_gate_probability", ParamType::kReal, "", "0.9999", 0.5, 1, 0, nullptr,
     "tracking: a frame whose NIS with the prior exceeds this chi-square quantile is not used; 1 = no gate"},
    {"loss_gate_run", ParamType::kInt, "", "5", 1, 1000000, 0, nullptr,
     "tracking: this many misfits in a row (frames gated or ambiguous) declare the association lost"},
    {"loss_window", ParamType::kInt, "", "20", 1, 1000, 0, nullptr,
     "tracking: frames in the windowed innovation test"},
    {"loss_window_probability", ParamType::kReal, "", "0.99999", 0.5, 1, 0, nullptr,
     "tracking: the window's NIS sum above this chi-square quantile declares the association lost; 1 = off"},
};
inline constexpr auto kFloorPatternPoseParams =
    cross_light::concat_params(cross_light::kSensorParams, cross_light::kFloorPatternParams, kFloorPatternPoseOwnParams);

/// The pattern element a frame was associated with.
struct Association {
  Mat3 C_ow = Mat3::Identity();  ///< segment frame -> world
  Vec3 node_w = Vec3::Zero();    ///< O_o in world, m
};

class FloorPatternPoseModel final : public MeasurementModel {
 public:
  enum class State { kAcquiring, kTracking, kLost };
  /// Why a tracking association was declared lost.
  enum class LossCause { kNone, kGateRun, kInnovationWindow, kPriorUncertain };

  Status configure(const Params& params) override;
  Status start(const RunContext& context) override;
  void prior_covariance(const ErrorMatrix& P) override;
  /// Forms the 8 pixel rows (or relative_pose_clone's rows while the horizontal is held); else kWrongSample,
  /// kNoPixels (the measurement does not carry its observation), kDirectionAmbiguous, kNoAssociation (no pattern
  /// element can be associated), kPredictionFailed (the associated line cannot be seen from the predicted state),
  /// kAssociationMisfit (tracking: the frame is ambiguous or its innovation fails the model's gate) or
  /// kAssociationLost (the epoch of a loss).
  Outcome linearize(const Sample& sample, const NavState& predicted, Linearization& out) override;
  /// Takes the filter's horizontal correction into the acquisition window; counts gate rejections by the filter.
  void on_corrected(const Sample& sample, const NavState& corrected, const UpdateResult& result) override;
  const char* state_label() const override;
  void stop() override;

  State state() const { return state_; }
  /// The pattern element the last formed 8-row (or held) frame was associated with (tests, diagnostics).
  const Association& last_association() const { return last_association_; }
  /// The frame's node as the INS sees it: its node pixel's ray (with the INS attitude, turned by dpsi about the
  /// vertical) cut with the floor; false when the ray misses the floor. World x, y in m.
  bool node_on_floor(const NavState& x, double dpsi, const Vec2& node_px, Vec2& out) const;
  /// The frame's SLV heading for segment-frame direction C_ow minus the predicted heading, rad in (-pi, pi].
  double slv_heading_offset(const Mat3& R_oc, const Mat3& C_ow, const NavState& predicted) const;
  /// The SLV heading's sigma of one frame at this height (rad), for the association's heading tests.
  double slv_heading_sigma(double height) const;
  /// The floor line (through its node) of an association, as the pixel model takes it.
  static FloorLine line_of(const Association& a);

  struct Counters {
    std::int64_t acquiring = 0, tracking = 0;  ///< frames in each state
    std::int64_t commits = 0;
    std::int64_t lost[4] = {0, 0, 0, 0};       ///< by LossCause
    std::int64_t gated = 0;                    ///< tracking frames refused by the model's gate
    std::int64_t misfits = 0;                  ///< tracking frames gated or ambiguous (not used)
    std::int64_t filter_gated = 0;             ///< formed frames the filter's own gate rejected
    std::int64_t direction_ambiguous = 0;
    std::int64_t inconsistent_windows = 0;     ///< acquisition windows restarted by the consistency test
    std::int64_t relative = 0;                 ///< acquiring frames given to the relative (clone) rows
  };
  const Counters& counters() const { return counters_; }

 private:
  /// One acquisition frame: the wrapped node offset (m) and its covariance, and the horizontal corrections the
  /// filter had applied when it was taken.
  struct WindowFrame {
    Timestamp t = 0;
    Eigen::Vector2d offset = Eigen::Vector2d::Zero();
    Eigen::Matrix2d cov_pixels = Eigen::Matrix2d::Identity();
    Eigen::Vector2d corrections = Eigen::Vector2d::Zero();
  };
  struct Hypotheses {
    bool decided = false;     ///< the best wins by commit_ratio
    double others = 0.0;      ///< sum of the other hypotheses' likelihoods relative to the best
    Eigen::Vector2d e = Eigen::Vector2d::Zero();  ///< grid: the best hypothesis' INS error
    int best = -1;            ///< segments: index*2 + (sign < 0)
  };

  bool choose_direction(const SlvMeasurement& m, const NavState& predicted, double heading_var, Mat3& C_ow,
                        double& heading_offset);
  /// Covariance of node_on_floor() from the pixel noise and (if a prior is set) the INS attitude and height.
  void node_covariance(const NavState& x, double dpsi, const Vec2& node_px, Eigen::Matrix2d& cov_pixels,
                       Eigen::Matrix2d& cov_ins) const;
  Hypotheses grid_hypotheses(const Eigen::Vector2d& e_mod, const Eigen::Matrix2d& cov) const;
  Hypotheses segment_hypotheses(const Vec2& node_pred, const Eigen::Matrix2d& cov, const SlvMeasurement& m,
                                const NavState& predicted, double heading_var, Association& best) const;
  /// Adds the frame to the acquisition window; the window's mean INS error modulo the cell and its covariance.
  bool window_mean(const WindowFrame& f, const Eigen::Matrix2d& cov_ins, Eigen::Vector2d& mean, Eigen::Matrix2d& cov);
  void commit();  ///< acquiring -> tracking
  void declare_lost(LossCause cause, Timestamp t, const std::string& detail);
  void warn_if_acquiring_long(Timestamp t);
  /// A tracking frame that does not fit the committed cell (gated or ambiguous): not used; a run of them is a loss.
  bool misfit(Timestamp t, const char* what, Outcome* reason);
  bool form_rows(const SlvMeasurement& m, const NavState& predicted, const Association& a, double heading_offset,
                 bool horizontal_held, Linearization& out, Outcome* reason) const;
  /// The 8 rows' NIS against the prior, evaluated one Gauss-Newton step into the update (see the .cpp).
  double association_cost(const SlvMeasurement& m, const NavState& predicted, const Association& a,
                          const Linearization& lin) const;

  /// linearize() as a chain of steps that stop at the first failing one, which sets *reason.
  bool form(const Sample& sample, const NavState& predicted, Linearization& out, Outcome* reason);
  // form()'s steps, in order.
  /// The node as the INS sees it (node_on_floor) and that place's covariance (node_covariance).
  struct NodePrediction {
    Vec2 floor = Vec2::Zero();
    Eigen::Matrix2d cov_pixels = Eigen::Matrix2d::Zero();
    Eigen::Matrix2d cov_ins = Eigen::Matrix2d::Zero();
  };
  /// A new acquisition at the first frame of a run and after a loss.
  void begin_acquiring_if_lost(Timestamp t);
  /// The frame's SLV heading minus the INS heading for the pattern direction it shows (grid: choose_direction(),
  /// which also sets a.C_ow; false when the direction is ambiguous), or for the nearest segment direction.
  bool pattern_heading(const SlvMeasurement& m, const NavState& predicted, double heading_var, Association& a,
                       double& heading_offset);
  /// False when the node's ray misses the floor or its covariance is not finite.
  bool predict_node(const NavState& predicted, double dpsi, const Vec2& node_px, NodePrediction& node) const;
  /// The grid cell of the frame's node (a.node_w): tracking, from this frame against the committed cell; acquiring,
  /// from the window, committing when it decides. `held` is cleared when the cell is known. False: not formed.
  bool associate_grid(const SlvMeasurement& m, const NodePrediction& node, Association& a, bool& held,
                      Outcome* reason);
  /// The same for a segment list (a.node_w and a.C_ow from segment_hypotheses()).
  bool associate_segments(const SlvMeasurement& m, const NavState& predicted, double heading_var,
                          const NodePrediction& node, Association& a, bool& held, Outcome* reason);
  /// Acquiring with the INS heading: the cell-independent rows of relative_ (relative_pose_clone).
  bool linearize_relative(const Sample& sample, Timestamp t, const NavState& predicted, const Association& a,
                          Linearization& out, Outcome* reason);
  /// Tracking: the model's own gate on the formed rows and the NIS window that declares a loss.
  bool check_tracking_frame(const SlvMeasurement& m, const NavState& predicted, const Association& a,
                            Linearization& out, Outcome* reason);

  cross_light::SensorConfig sensor_;
  cross_light::FloorPattern pattern_;
  PixelMeasurement pixels_;
  RelativePoseCloneModel relative_;  ///< the cell-independent rows while acquiring
  RunContext relative_context_;      ///< its context (no reporter: this model reports)
  double commit_ratio_ = 1000.0;
  int acquire_frames_ = 3;
  Timestamp acquire_window_ = 2 * kNanosPerSecond;
  double gate_probability_ = 0.9999;
  int loss_gate_run_ = 5;
  int loss_window_ = 20;
  double loss_window_probability_ = 0.99999;
  double gate_threshold_8_ = 0.0;       ///< chi-square at gate_probability_ for 8 rows (infinity: off)
  double window_threshold_ = 0.0;       ///< chi-square at loss_window_probability_ for 8 x loss_window rows

  // Per-run state.
  bool have_prior_ = false;
  ErrorMatrix P_ = ErrorMatrix::Zero();
  State state_ = State::kAcquiring;
  std::deque<WindowFrame> window_;
  std::deque<double> nis_window_;
  int gate_run_ = 0;
  Eigen::Vector2d corrections_ = Eigen::Vector2d::Zero();  ///< sum of the filter's horizontal corrections
  Vec3 last_predicted_p_ = Vec3::Zero();
  bool last_formed_ = false;
  Association last_association_;
  bool last_relative_ = false;       ///< this epoch's linearize() was relative_'s
  double relinearize_heading_ = 0.0; ///< this epoch's SLV heading offset taken as the expansion point (0: none)
  bool relative_chain_ = false;      ///< relative_ holds a pair in progress
  Timestamp acquiring_since_ = 0;
  bool acquiring_warned_ = false;
  bool started_ = false;
  Counters counters_;
  Reporter* reporter_ = nullptr;
};

}  // namespace slvnav::slv_models
