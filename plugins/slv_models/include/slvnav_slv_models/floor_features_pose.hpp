// slvnav slv_models: absolute pose from every floor-grid feature a frame shows (ours, beyond the paper; the all-feature extension of docs/math.md §5.4 b):
// the grid nodes in view, the crossings of the two laser lines with the grid lines, and the laser-cross centre, all
// in pixel space. The paper's one-segment rule (floor_pattern_pose) uses four pixels of a frame; at 1-2 m over a
// 0.5 m grid a frame shows about 25 nodes and 6 crossings (V1_01), so the attitude and position it gives are several
// times sharper.
//
// Who calls what: the engine calls prior_covariance() with the filter's error covariance at the frame's time,
// linearize() with a FloorFeatures sample (cross_light_simulator port `floor_features`) and the nominal state
// propagated to its time; on_corrected() after the update; state_label() into updates.csv.
//
// Association (from the data and the INS prior only; the features carry no identities). Each node pixel's ray,
// cut with the floor z_w = 0 using the INS pose, lands at n_k = N_k + e + noise, e the INS horizontal position error
// (dP_E, dP_N): on the grid the frame gives e modulo the cell s, as the circular mean m of the wrapped offsets of
// all its nodes. The hypotheses are e = m + s (a, b) for every integer (a, b) the prior does not exclude (5 sigma),
// scored by N(e; 0, P_hh + Sigma_m); the INS heading error turns the floor points about the nadir, so the model asks
// 3 sigma_psi x (largest node distance from the nadir) < s / 4 before it trusts the wrap (counted
// heading_uncertain). A frame is decided when the best hypothesis beats all others together by commit_ratio.
//   acquiring  until acquire_frames decided frames in a row agree: 4 rows per frame (attitude and height: the
//              cell shift changes only dP_E, dP_N, so those rows are the same under every hypothesis);
//   tracking   6 rows per decided frame; a frame that is not decided -> lost (prior_uncertain, e.g. after an
//              outage); loss_gate_run misfits in a row (fit residual above its chi-square gate, or the filter's
//              own gate) -> lost (gate_run);
//   lost       the epoch of a loss (no rows); the next frame acquires afresh.
// Every transition is counted (association_commits, association_lost_<cause>) and warned with its time and cause.
// Without a prior (no filter) the prior is taken as exact: the nearest cell, at once.
//
// Measurement: with the labels fixed (nodes: the grid node of n_k - e; crossings: the grid line through the
// crossing's floor point, from its laser plane, minus e; crossings within 0.25 s of two lines are left out), the
// frame's pixels are predicted from a body pose (nodes projected; crossings: the laser plane, the floor and the grid
// line meet in one point; centre: the laser axis meets the floor) and a Gauss-Newton fit of the 6 pose error
// components [phi, dP] to them alone (no prior) gives delta with covariance Lambda^-1, Lambda = sum H^T H / sigma^2,
// H = d pixels / d [phi, dP] by forward differences. That fit is the frame's pose measurement, compressed without
// loss of first-order information from 2N pixel rows to 6 (or 4) rows: z = -delta (the filter's residual is
// predicted minus measured, and delta moves the prediction onto the measurement), H = I on [phi, dP], R = Lambda^-1.
// The fit's residual chi-square (2N - 6 dof) checks the labels: above the association_gate_probability quantile the
// frame is a misfit and forms no rows.
#pragma once

#include <slvnav_slv_geometry/forward_model.hpp>
#include <slvnav_slv_geometry/sensor.hpp>

#include <slvnav/plugin.hpp>

#include <vector>

namespace slvnav::slv_models {

inline constexpr PortDecl kFloorFeaturesPoseInputs[] = {{"features", SampleKind::kFloorFeatures}};

inline constexpr ParamSpec kFloorFeaturesPoseOwnParams[] = {
    {"grid_spacing", ParamType::kReal, "m", "1", 1e-3, 1e6, 0, nullptr,
     "the floor grid: lines x_w = i*s and y_w = j*s"},
    {"pixel_noise", ParamType::kReal, "px", "0.5", 0.0, 1e6, 0, nullptr,
     "half-width a of the uniform pixel noise of every feature coordinate: sigma^2 = a^2/3", kMinExclusive},
    {"use_crossings", ParamType::kBool, "", "true", 0, 0, 0, nullptr, "fit the laser/grid-line crossings"},
    {"use_centre", ParamType::kBool, "", "true", 0, 0, 0, nullptr, "fit the laser-cross centre"},
    {"min_nodes", ParamType::kInt, "", "3", 1, 1000, 0, nullptr,
     "frames with fewer nodes are not used (the cell offset needs nodes)"},
    {"commit_ratio", ParamType::kReal, "", "1000", 1, kNoMax, 0, nullptr,
     "likelihood ratio by which the best cell hypothesis must beat all others together"},
    {"acquire_frames", ParamType::kInt, "", "3", 1, 1000, 0, nullptr,
     "decided frames in a row, agreeing on the cell, before horizontal rows are used"},
    {"association_gate_probability", ParamType::kReal, "", "0.9999", 0.5, 1, 0, nullptr,
     "a frame whose fit residual chi-square exceeds this quantile is a misfit (wrong labels); 1 = no gate"},
    {"loss_gate_run", ParamType::kInt, "", "5", 1, 1000000, 0, nullptr,
     "tracking: this many misfits in a row declare the association lost"},
};
inline constexpr auto kFloorFeaturesPoseParams =
    cross_light::concat_params(cross_light::kSensorParams, kFloorFeaturesPoseOwnParams);

class FloorFeaturesPoseModel final : public MeasurementModel {
 public:
  enum class State { kAcquiring, kTracking, kLost };

  /// What one frame's fit gave (tests, diagnostics).
  struct Fit {
    int nodes = 0, crossings = 0, centre = 0;  ///< features used
    Vec2 offset = Vec2::Zero();                ///< the chosen e (INS horizontal error as the frame sees it), m
    Eigen::Matrix<double, 6, 1> delta = Eigen::Matrix<double, 6, 1>::Zero();  ///< [phi, dP] to add to the INS
    Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();
    double residual_chi2 = 0.0;
    int residual_dof = 0;
  };

  Status configure(const Params& params) override;
  Status start(const RunContext& context) override;
  void prior_covariance(const ErrorMatrix& P) override;
  /// Forms the 6 pose rows (4 while acquiring); else kWrongSample, kTooFewNodes, kHeadingUncertain, kFitFailed
  /// (rank-deficient or not converging), kAssociationMisfit or kAssociationLost.
  Outcome linearize(const Sample& sample, const NavState& predicted, Linearization& out) override;
  void on_corrected(const Sample& sample, const NavState& corrected, const UpdateResult& result) override;
  const char* state_label() const override;
  void stop() override;

  State state() const { return state_; }
  const Fit& last_fit() const { return fit_; }

  /// A node pixel and where its ray meets the floor with the INS pose (world x, y, m).
  struct FloorNode {
    Vec2 px = Vec2::Zero();
    Vec2 floor = Vec2::Zero();
  };

 private:
  struct Feature {  // one observed feature with its label
    enum class Kind { kNode, kCrossing, kCentre } kind = Kind::kNode;
    Vec2 px = Vec2::Zero();
    Vec2 node = Vec2::Zero();  // kNode: the grid node (m)
    int laser = 0;             // kCrossing: light plane
    int axis = 0;              // kCrossing: 0 = line x_w = value, 1 = line y_w = value
    double value = 0.0;        // kCrossing: the line's coordinate (m)
  };
  bool predict(const Feature& f, const cross_light::CameraPose& cam, Vec2& px) const;
  // linearize()'s steps, in order.
  /// floor_nodes_: the frame's nodes on the floor through the predicted camera; too few, or a heading too
  /// uncertain for the nodes' reach to keep them in their cells, end the frame.
  Outcome project_nodes(const FloorFeatures& ff, const cross_light::CameraPose& cam);
  /// The cell offset e the nodes share (best_e); false when the prior does not decide between cells.
  bool choose_cell(const cross_light::CameraPose& cam, Vec2& best_e) const;
  /// features_: nodes, crossings (and the centre) labelled by their grid node / line given offset e.
  void label_features(const FloorFeatures& ff, const cross_light::CameraPose& cam, const Vec2& e);
  bool fit_pose(const std::vector<Feature>& features, const NavState& x, Fit& fit) const;
  /// The association state machine (acquiring / tracking / lost) for a frame whose labels fit or not.
  Outcome associate(Timestamp t, bool decided, bool fits);
  void write_rows(Linearization& out) const;
  void declare_lost(Timestamp t, const char* cause);

  cross_light::SensorConfig sensor_;
  double spacing_ = 1.0;
  double pixel_variance_ = 1.0 / 12.0;
  bool use_crossings_ = true, use_centre_ = true;
  int min_nodes_ = 3;
  double commit_ratio_ = 1000.0;
  int acquire_frames_ = 3;
  double gate_probability_ = 0.9999;
  int loss_gate_run_ = 5;

  Reporter* reporter_ = nullptr;
  bool have_prior_ = false;
  ErrorMatrix prior_ = ErrorMatrix::Zero();
  State state_ = State::kAcquiring;
  int agreeing_ = 0;        // acquiring: decided frames in a row
  int misfit_run_ = 0;      // tracking: misfits in a row
  bool formed_ = false;     // the last linearize() formed rows (for on_corrected)
  Fit fit_;
  std::vector<Feature> features_;       // reused per frame
  std::vector<FloorNode> floor_nodes_;  // reused per frame
  mutable std::vector<Vec2> predicted_;                              // fit_pose's work space
  mutable std::vector<Eigen::Matrix<double, 2, 6>> jacobians_;
  struct Counters {
    std::int64_t acquiring = 0, tracking = 0, commits = 0, lost_prior = 0, lost_gate_run = 0, misfits = 0,
                 filter_gated = 0, heading_uncertain = 0, too_few_nodes = 0, fit_failed = 0, undecided = 0, nodes = 0,
                 crossings = 0, centres = 0;
  } counters_;
  bool flushed_ = true;
};

}  // namespace slvnav::slv_models
