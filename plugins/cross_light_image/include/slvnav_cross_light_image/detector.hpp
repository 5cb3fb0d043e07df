// The cross-light feature detector of paper Section 5 (Figure 10), with the fixes of docs/math.md §1 and §2.5-2.6:
// one 8-bit downward camera image -> the pixels p0 (laser-cross centre), p1 (segment on the s1 laser line),
// p2 (segment on the s2 laser line) and the node O_o, plus a frame-to-frame identity of the segment and node.
//
// Steps (detect()):
//   1. Canny edges + probabilistic Hough (cv::HoughLinesP) give line pieces (on a pyramid level, for speed; one edge
//      of each bright stripe, the one whose gradient points into the half-plane dx > 0, halves Hough's votes);
//   2. pieces with the same direction and small offset are merged into lines (the paper's "combined as one line");
//      each line is then refined to sub-pixel accuracy from the image: at samples along it, the intensity-weighted
//      centre of the bright ridge across it, then a total-least-squares fit; its brightness is the median ridge
//      peak (samples at crossings with brighter lines, or where another line runs along the profile, are dropped);
//      pieces of a broken line (gaps) merge into one line; a line that ends inside the image gets its end points;
//   3. the two brightest lines above laser_min_level that intersect inside the image at >= laser_min_angle are
//      the laser cross (paper step 1); s1 and s2 are told apart by image orientation (docs/math.md §1), not brightness:
//      the expected image direction of plane i's floor trace for a level camera is (-n_y, n_x);
//   4. P0 is their intersection (paper step 2); a laser line along which a dimmer line runs on (a grid line under
//      the laser, paper Section 5's overlap) refuses the frame (kOverlap: the node beside it is hidden);
//   5. candidates: every other line crossing both laser lines where it is seen, with a node = its crossing with
//      another (non-parallel) pattern line inside the image or its own end point in view (a finite segment), the
//      node nearest to the foot of p0 on the line;
//   6. selection by docs/math.md §2.5-2.6 (not the paper's closest line): the §2.6 image gates of the sensor, then the
//      largest triangle min(b, 2|h|) in metres (back-projected with the sensor's planes); with keep_segment the
//      tracked segment and node of the previous frame win while they pass the gates.
// Identity: the detector has no pattern knowledge (no heading, no grid index): the frame's TrackId comes from the
// image-continuity tracker shared with cross_light_simulator (slvnav_slv_geometry/feature_track.hpp), a new track
// whenever the chosen line or node cannot be associated with the previous frame's.
//
// Called by the cross_light_detector node once per image and by tests/benchmarks directly. Pixel centres are
// integer coordinates (sensor.hpp). Work buffers are members: after the first frames no allocation per image.
#pragma once

#include <slvnav/samples.hpp>
#include <slvnav_slv_geometry/feature_track.hpp>
#include <slvnav_slv_geometry/sensor.hpp>

#include <memory>
#include <vector>

namespace slvnav::cross_light_image {

inline constexpr int kMaxPyramidLevels = 3;

struct DetectorSettings {
  int pyramid_levels = 1;              ///< edges + Hough on the image halved this many times (refinement: full)
  double canny_low = 40.0;             ///< Canny hysteresis thresholds (Sobel 3x3 gradient, L1 norm)
  double canny_high = 120.0;
  int hough_threshold = 30;            ///< accumulator votes
  double hough_rho_px = 1.0;
  double hough_theta = 2.0 * kDegToRad;  ///< 2 deg: half the votes of 1 deg; the refinement sets the line
  double hough_min_length_px = 25.0;
  double hough_max_gap_px = 8.0;
  double merge_angle = 3.0 * kDegToRad;  ///< pieces closer than this in direction ...
  double merge_distance_px = 4.0;        ///< ... and within this of each other's line are one line
  double profile_half_width_px = 5.0;    ///< half length of the intensity profile across a line
  double sample_step_px = 3.0;           ///< spacing of the profiles along a line
  double min_contrast = 20.0;            ///< grey levels: ridge peak above the profile's minimum
  double laser_min_level = 170.0;        ///< grey level a laser line's median ridge peak must reach
  double laser_min_angle = 30.0 * kDegToRad;
  double support_px = 12.0;            ///< an intersection must lie within this of where a line was seen
  double node_min_angle = 30.0 * kDegToRad;  ///< a node is a crossing with a line at least this far in angle
  cross_light::TrackGates track;       ///< the frame-to-frame identity's image gates
  bool keep_segment = true;            ///< keep the tracked segment while it passes the gates
};

/// A refined image line: points centre + s * dir, s in [s_min, s_max] where it was seen.
struct DetectedLine {
  Vec2 centre = Vec2::Zero();
  Vec2 dir = Vec2::UnitX();  ///< unit
  double s_min = 0.0, s_max = 0.0;
  double brightness = 0.0;   ///< median ridge peak, grey levels
  int samples = 0;           ///< profiles used in the fit
  double rms_px = 0.0;       ///< fit residual
  /// Profiles on the fitted line (within 1 px) beyond the last bright one at either end whose ridge is far dimmer
  /// (< 0.6 x) than the bright ridges next to them (the longer run of the two ends): a dimmer line continues this
  /// one, e.g. a grid line under a laser line (the overlap of paper Section 5). A stain between bright ridges or a
  /// smooth fall of the illumination does not count.
  int dim_collinear = 0;
  /// End points where the line ends inside the image (finite segments): valid[k] for end k (0: s_min, 1: s_max).
  Vec2 end[2] = {Vec2::Zero(), Vec2::Zero()};
  bool has_end[2] = {false, false};
};

/// A laser line with at least this many dim collinear profiles lies along a pattern line (kOverlap).
inline constexpr int kOverlapMinProfiles = 5;

/// Why a frame gave no observation (counted by the node under detect_reason_name()).
enum class DetectReason : int {
  kOk = 0,
  kBadImage,    ///< empty, or not the sensor's size
  kNoLines,     ///< Hough found nothing usable
  kNoCross,     ///< no two bright lines crossing inside the image
  kNoSegment,   ///< no line crossing both laser lines with a node in the image
  kDegenerate,  ///< candidates, but none passes the §2.6 gates
  /// A laser line lies along a pattern line (paper Section 5, "overlap"): the pattern line hides under the laser,
  /// and with it the node the forward model's rule would take, so the frame gives no trustworthy node.
  kOverlap,
  kCount
};
const char* detect_reason_name(DetectReason r);

struct Detection {
  Vec2 p0 = Vec2::Zero(), p1 = Vec2::Zero(), p2 = Vec2::Zero(), origin = Vec2::Zero();
  int laser[2] = {-1, -1};  ///< indices into lines() of the s1 and s2 laser lines
  int segment_line = -1;    ///< index of the chosen segment's line
  int node_line = -1;       ///< index of the line whose crossing is the node
  TrackId track = 0;        ///< the frame's track (feature_track.hpp)
  bool tracked = false;     ///< the track continues the previous frame's
  double b_m = 0.0, h_m = 0.0;  ///< triangle size of the choice (back-projected), m
};

class CrossDetector {
 public:
  CrossDetector(const cross_light::SensorConfig& sensor, const DetectorSettings& settings);
  ~CrossDetector();
  CrossDetector(const CrossDetector&) = delete;
  CrossDetector& operator=(const CrossDetector&) = delete;

  /// Detects the features of one frame; on kOk fills `out`. Updates the track (a failed frame counts as missed).
  DetectReason detect(const GrayImage& image, Detection& out);

  /// The refined lines of the last detect() (for tests and debug images).
  const std::vector<DetectedLine>& lines() const { return lines_; }
  /// One probabilistic-Hough piece of the last detect(), end points in full-resolution pixels (integers).
  struct HoughPiece {
    Vec2 a = Vec2::Zero(), b = Vec2::Zero();
  };
  /// The raw Hough pieces of the last detect(), before merging (Figure 10(b); figure10.hpp).
  std::vector<HoughPiece> hough_pieces() const;
  /// Forgets the track (the next detection starts a new identity).
  void reset_track();
  std::int64_t tracks_started() const { return tracker_.tracks_started(); }

  const cross_light::SensorConfig& sensor() const { return sensor_; }
  const DetectorSettings& settings() const { return settings_; }

 private:
  struct Work;  // OpenCV buffers, kept out of this header
  // find_lines(): Canny + probabilistic Hough pieces, pieces grouped into lines, each refined on the ridge and kept
  // unless it duplicates one already kept; the lines end in lines_.
  void find_lines(const GrayImage& image);
  void hough_pieces(const GrayImage& image);  ///< Work::pieces, in full-resolution pixels
  void group_pieces();                        ///< Work::merged: one fitted line per group of collinear pieces
  void keep_distinct(const DetectedLine& line);
  bool refine_line(const GrayImage& image, DetectedLine& line);
  /// The ridge centre and peak level of the profile across the line at q (unit normal n); false where the profile
  /// leaves the image, has too little contrast, or has no dark flank.
  bool ridge_sample(const GrayImage& image, const Vec2& q, const Vec2& n, Vec2& centre, double& peak) const;
  /// Work::wts from Work::peaks: samples far from the median peak get weight 0; returns the median.
  double weigh_by_brightness();
  /// TLS fit of the weighted Work::pts, one 3-sigma (0.3-1 px) rejection pass and refit, into line; false under 3.
  bool robust_fit(DetectedLine& line);
  void extend_to_border(const GrayImage& image, DetectedLine& line) const;
  /// DetectedLine::dim_collinear's run at the end of increasing (+1) or decreasing (-1) s of the last fit.
  int dim_run_beyond_end(const DetectedLine& line, int direction) const;
  /// The part of the line inside the image, as a parameter range; false if it misses the image.
  static bool image_span(const GrayImage& image, const DetectedLine& line, double& lo, double& hi);

  // detect()'s steps, in order, on the lines find_lines() left in lines_ (pixels throughout).
  /// The laser cross: P0's pixel and the indices into lines_ of the s1 and s2 laser lines.
  struct LaserCross {
    Vec2 p0 = Vec2::Zero();
    int laser[2] = {-1, -1};
  };
  /// A node on a candidate line: the index of the line crossing it there, its pixel, and the smallest distance
  /// between two nodes on the candidate (1e18 when it has one node): the tracker's ambiguity bound.
  struct NodeChoice {
    int line = -1;
    Vec2 px = Vec2::Zero();
    double spacing = 1e18;
  };
  /// A candidate segment that passed the gates, with its score min(b, 2h) (m).
  struct Candidate {
    Detection detection;
    double score = -1.0;
    double spacing = 1e18;
  };
  enum class CandidateResult { kNone, kRejected, kValid };  ///< no segment with a node / fails a gate / usable
  bool image_fits_sensor(const GrayImage& image) const;
  /// Whether line l is seen at parameter s, where another line crosses it at an angle of |sin| sin_angle.
  bool seen_at(const DetectedLine& l, double s, double sin_angle) const;
  /// Paper step 1-2: the two brightest lines crossing inside the image, told apart as s1 / s2 by orientation.
  bool find_cross(LaserCross& cross) const;
  /// Where S crosses the laser lines (p1 on s1, p2 on s2); false unless both are seen there and inside the image.
  bool laser_crossings(const DetectedLine& S, const LaserCross& cross, Vec2& p1, Vec2& p2) const;
  /// The node of line c nearest the tracked node pixel (to_tracked) or, along c, to the foot s_foot of p0: its
  /// crossings with other lines, and its end points in view (a finite segment, paper Section 5).
  NodeChoice nearest_node(int c, const LaserCross& cross, bool to_tracked, double s_foot) const;
  /// The end of line l on side `side` (+1: s_max, -1: s_min) when the line ends inside the image: the sub-pixel
  /// point where the grey level along its centre falls to half between its ridge and the floor beyond, with bare
  /// floor beyond (no other line continuing it or crossing there). False for a line that runs out of the image.
  bool line_end(const GrayImage& image, const DetectedLine& l, int side, Vec2& end) const;
  /// The back-projected triangle (docs/math.md §2.6): b = |P1 - P2| and the height h of P0 over P1 P2, m.
  bool triangle_size(const Vec2& p0, const Vec2& p1, const Vec2& p2, double& b, double& h) const;
  /// Line c as the segment: its crossings, node (the tracked one first), gates and triangle.
  CandidateResult evaluate_candidate(int c, const LaserCross& cross, Candidate& out) const;
  /// Steps 5-6: the best candidate (tracked first with keep_segment, then the largest triangle), or why none.
  DetectReason choose_segment(const LaserCross& cross, Candidate& best) const;

  cross_light::SensorConfig sensor_;
  DetectorSettings settings_;
  Vec2 expected_dir_[2];  ///< image direction of the s1 / s2 floor trace for a level camera
  std::unique_ptr<Work> work_;
  std::vector<DetectedLine> lines_;

  cross_light::FeatureTracker tracker_;  ///< track of the chosen segment and node
};


}  // namespace slvnav::cross_light_image
