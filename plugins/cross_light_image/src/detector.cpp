// Cross-light feature detection in one image (paper Section 5 with docs/math.md §1, §2.5-2.6; see detector.hpp).
#include <slvnav_cross_light_image/detector.hpp>

#include <slvnav_slv_geometry/solver.hpp>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>

namespace slvnav::cross_light_image {

namespace {

double cross2(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

// |sin| of the angle between two unit directions (lines, so the sign of either is irrelevant).
double sin_between(const Vec2& a, const Vec2& b) { return std::abs(cross2(a, b)); }

// Intersection of two lines c + s d; false when (nearly) parallel.
bool intersect(const DetectedLine& a, const DetectedLine& b, Vec2& p, double& s_a, double& s_b) {
  const double det = cross2(a.dir, b.dir);
  if (std::abs(det) < 1e-9) return false;
  const Vec2 r = b.centre - a.centre;
  s_a = cross2(r, b.dir) / det;
  s_b = cross2(r, a.dir) / det;
  p = a.centre + s_a * a.dir;
  return p.allFinite();
}

// Bilinear grey level at (u, v), which the caller keeps inside [0, w-1] x [0, h-1].
inline void sample_inside(const GrayImage& img, double u, double v, double& value) {
  const int u0 = std::min(static_cast<int>(u), img.width - 2), v0 = std::min(static_cast<int>(v), img.height - 2);
  const double fu = u - u0, fv = v - v0;
  const std::uint8_t* row = img.pixels.data() + static_cast<std::size_t>(v0) * static_cast<std::size_t>(img.stride);
  const double top = row[u0] + fu * (row[u0 + 1] - row[u0]);
  const double bot = row[u0 + img.stride] + fu * (row[u0 + img.stride + 1] - row[u0 + img.stride]);
  value = top + fv * (bot - top);
}

// Total-least-squares line through weighted points: centre and unit direction (the principal axis).
void fit_line(const std::vector<Vec2>& pts, const std::vector<double>& wts, Vec2& centre, Vec2& dir) {
  double sw = 0.0;
  Vec2 c = Vec2::Zero();
  for (std::size_t i = 0; i < pts.size(); ++i) {
    c += wts[i] * pts[i];
    sw += wts[i];
  }
  c /= sw;
  double sxx = 0.0, sxy = 0.0, syy = 0.0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const Vec2 q = pts[i] - c;
    sxx += wts[i] * q.x() * q.x();
    sxy += wts[i] * q.x() * q.y();
    syy += wts[i] * q.y() * q.y();
  }
  const double angle = 0.5 * std::atan2(2.0 * sxy, sxx - syy);
  centre = c;
  dir = Vec2(std::cos(angle), std::sin(angle));
}

// Bilinear grey level at p, clamped into the image (callers keep p inside).
double bilinear(const GrayImage& img, const Vec2& p) {
  double v;
  sample_inside(img, std::clamp(p.x(), 0.0, img.width - 1.0), std::clamp(p.y(), 0.0, img.height - 1.0), v);
  return v;
}

}  // namespace

const char* detect_reason_name(DetectReason r) {
  switch (r) {
    case DetectReason::kOk: return "frames_detected";
    case DetectReason::kBadImage: return "frames_bad_image";
    case DetectReason::kNoLines: return "frames_no_lines";
    case DetectReason::kNoCross: return "frames_no_cross";
    case DetectReason::kNoSegment: return "frames_no_segment";
    case DetectReason::kDegenerate: return "frames_degenerate";
    case DetectReason::kOverlap: return "frames_overlap";
    case DetectReason::kCount: break;
  }
  return "frames_unknown";
}

struct CrossDetector::Work {
  cv::Mat pyramid[kMaxPyramidLevels];
  cv::Mat dx, dy, edges;  // level derivatives (CV_16S) and Canny edges
  std::vector<cv::Vec4i> pieces;
  std::vector<int> parent;
  std::vector<Vec2> pts;
  std::vector<double> wts;
  std::vector<double> peaks;
  std::vector<double> offsets;
  std::vector<DetectedLine> merged;
  int find(int i) {
    while (parent[static_cast<std::size_t>(i)] != i) {
      parent[static_cast<std::size_t>(i)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(i)])];
      i = parent[static_cast<std::size_t>(i)];
    }
    return i;
  }
};

CrossDetector::CrossDetector(const cross_light::SensorConfig& sensor, const DetectorSettings& settings)
    : sensor_(sensor), settings_(settings), work_(std::make_unique<Work>()), tracker_(settings.track) {
  // docs/math.md §1: for a level camera (fx = fy) the floor trace of plane n . X + d = 0 runs along (-n_y, n_x) in the
  // image at every height; s1 is slope ~ +1 and s2 ~ -1 for sensor A.
  for (int i = 0; i < 2; ++i) {
    const Vec3& n = sensor_.plane[i].n;
    Vec2 e(-n.y() / sensor_.camera.fy, n.x() / sensor_.camera.fx);
    expected_dir_[i] = e.norm() > 1e-12 ? Vec2(e.normalized()) : Vec2(Vec2::UnitX());
  }
  lines_.reserve(64);
}

CrossDetector::~CrossDetector() = default;

void CrossDetector::reset_track() { tracker_.reset(); }

std::vector<CrossDetector::HoughPiece> CrossDetector::hough_pieces() const {
  std::vector<HoughPiece> out;
  out.reserve(work_->pieces.size());
  for (const cv::Vec4i& p : work_->pieces) out.push_back({Vec2(p[0], p[1]), Vec2(p[2], p[3])});
  return out;
}

bool CrossDetector::ridge_sample(const GrayImage& image, const Vec2& q, const Vec2& n, Vec2& centre,
                                 double& peak) const {
  const int m = std::min(static_cast<int>(std::floor(settings_.profile_half_width_px / 0.5)), 31);  // half-px steps
  // The profile is a straight segment: inside the image when both of its ends are (the image is convex), so the
  // samples in between need no bounds test (speed: this loop is the refinement's cost).
  const Vec2 first = q + (0.5 * -m) * n, last = q + (0.5 * m) * n;
  const double umax = image.width - 1, vmax = image.height - 1;
  if (!(first.x() >= 0.0 && first.y() >= 0.0 && first.x() <= umax && first.y() <= vmax && last.x() >= 0.0 &&
        last.y() >= 0.0 && last.x() <= umax && last.y() <= vmax)) {
    return false;
  }
  double prof[64];
  double lo = 1e9, hi = -1e9;
  for (int k = -m; k <= m; ++k) {
    const Vec2 p = q + (0.5 * k) * n;
    double value;
    // No clamp needed: a point rounded a hair outside [0, w-1] still indexes the edge cell (truncation towards
    // zero, and the min() in sample_inside()), with a fraction a hair outside [0, 1].
    sample_inside(image, p.x(), p.y(), value);
    prof[k + m] = value;
    lo = std::min(lo, value);
    hi = std::max(hi, value);
  }
  if (hi - lo < settings_.min_contrast) return false;
  const double half = lo + 0.5 * (hi - lo);
  // Another line running along the profile (a crossing) leaves no dark flank: skip that sample.
  if (prof[0] >= half || prof[2 * m] >= half) return false;
  double sw = 0.0, swk = 0.0;
  for (int k = -m; k <= m; ++k) {
    const double wk = prof[k + m] - half;
    if (wk > 0.0) {
      sw += wk;
      swk += wk * (0.5 * k);
    }
  }
  if (sw <= 0.0) return false;
  centre = q + (swk / sw) * n;
  peak = hi;
  return true;
}

double CrossDetector::weigh_by_brightness() {
  // Brightness: the median ridge peak; samples much brighter (a brighter line crossing) are dropped.
  Work& w = *work_;
  w.offsets.assign(w.peaks.begin(), w.peaks.end());
  std::nth_element(w.offsets.begin(), w.offsets.begin() + static_cast<std::ptrdiff_t>(w.offsets.size() / 2),
                   w.offsets.end());
  const double median = w.offsets[w.offsets.size() / 2];
  w.wts.assign(w.pts.size(), 1.0);
  for (std::size_t i = 0; i < w.pts.size(); ++i)
    if (w.peaks[i] > median + 0.3 * median || w.peaks[i] < 0.6 * median) w.wts[i] = 0.0;
  return median;
}

bool CrossDetector::robust_fit(DetectedLine& line) {
  Work& w = *work_;
  if (std::count_if(w.wts.begin(), w.wts.end(), [](double x) { return x > 0.0; }) < 3) return false;
  Vec2 c, d;
  fit_line(w.pts, w.wts, c, d);
  // One robust pass: drop samples more than 1 px (or 3 sigma) from the fit and refit.
  double ss = 0.0;
  int used = 0;
  for (std::size_t i = 0; i < w.pts.size(); ++i) {
    if (w.wts[i] <= 0.0) continue;
    const double r = cross2(d, w.pts[i] - c);
    ss += r * r;
    ++used;
  }
  const double gate = std::max(0.3, std::min(1.0, 3.0 * std::sqrt(ss / used)));
  used = 0;
  for (std::size_t i = 0; i < w.pts.size(); ++i) {
    if (w.wts[i] <= 0.0) continue;
    if (std::abs(cross2(d, w.pts[i] - c)) > gate) w.wts[i] = 0.0;
    else ++used;
  }
  if (used < 3) return false;
  fit_line(w.pts, w.wts, c, d);
  ss = 0.0;
  double s_lo = 1e18, s_hi = -1e18;
  for (std::size_t i = 0; i < w.pts.size(); ++i) {
    if (w.wts[i] <= 0.0) continue;
    const double r = cross2(d, w.pts[i] - c);
    ss += r * r;
    const double s = (w.pts[i] - c).dot(d);
    s_lo = std::min(s_lo, s);
    s_hi = std::max(s_hi, s);
  }
  line.centre = c;
  line.dir = d;
  line.s_min = s_lo;
  line.s_max = s_hi;
  line.samples = used;
  line.rms_px = std::sqrt(ss / used);
  return true;
}

bool CrossDetector::refine_line(const GrayImage& image, DetectedLine& line) {
  // Sub-pixel ridge centre across the line at samples along it (step 2 of detector.hpp), then a TLS fit. Two
  // passes: the second samples along the refined line.
  Work& w = *work_;
  for (int pass = 0; pass < 2; ++pass) {
    const Vec2 n(-line.dir.y(), line.dir.x());
    w.pts.clear();
    w.peaks.clear();
    const double len = line.s_max - line.s_min;
    // Pass 0 only places the line for pass 1 (which samples the whole image at sample_step_px), so it samples
    // half as densely: a TLS fit over a line's length is not limited by the count of profiles (speed).
    const double step = pass == 0 ? 2.0 * settings_.sample_step_px : settings_.sample_step_px;
    const int count = std::max(2, static_cast<int>(len / step) + 1);
    for (int i = 0; i < count; ++i) {
      const double s = line.s_min + len * static_cast<double>(i) / static_cast<double>(count - 1);
      Vec2 centre;
      double peak;
      if (!ridge_sample(image, line.centre + s * line.dir, n, centre, peak)) continue;
      w.pts.push_back(centre);
      w.peaks.push_back(peak);
    }
    if (w.pts.size() < 3) return false;
    const double median = weigh_by_brightness();
    if (!robust_fit(line)) return false;
    line.brightness = median;
    if (pass == 0) {
      // The second pass samples the line across the whole image: Hough pieces often stop short of a crossing or
      // the border, and the extent decides which intersections the line supports. Where there is no ridge (the end
      // of a finite segment) the profiles fail the contrast test, so the extent stays honest.
      double lo, hi;
      if (image_span(image, line, lo, hi)) {
        line.s_min = std::min(line.s_min, lo);
        line.s_max = std::max(line.s_max, hi);
      }
    }
  }
  // Overlap (paper Section 5): another, dimmer line runs along this one (a grid line leaving a laser line where the
  // laser ends). Its signature is a run of collinear ridges beyond one end of the bright ones that starts with a
  // step: each far dimmer (< 0.6) than the bright ridges next to it. A floor's own defects dim a laser line too,
  // but not so: a stain dims it between bright ridges, vignetting and an uneven illumination dim it smoothly (the
  // ridges beside a dim one are about as dim), so neither is taken for an overlap.
  line.dim_collinear = std::max(dim_run_beyond_end(line, +1), dim_run_beyond_end(line, -1));
  extend_to_border(image, line);
  return true;
}

int CrossDetector::dim_run_beyond_end(const DetectedLine& line, int direction) const {
  // The samples of refine_line()'s last pass are in order along the line; walk them from the end `direction`
  // points to (+1: increasing s) back to the first bright one.
  const Work& w = *work_;
  const int n = static_cast<int>(w.pts.size());
  const auto collinear = [&](int i) { return std::abs(cross2(line.dir, w.pts[static_cast<std::size_t>(i)] - line.centre)) < 1.0; };
  const double dim = 0.6 * line.brightness;
  const int first = direction > 0 ? n - 1 : 0, step = direction > 0 ? -1 : 1;
  int last_bright = -1;
  for (int i = first; i >= 0 && i < n; i += step)
    if (collinear(i) && w.peaks[static_cast<std::size_t>(i)] >= dim) {
      last_bright = i;
      break;
    }
  if (last_bright < 0) return 0;
  // The reference: the median of up to five bright ridges just inside the end.
  double ref[5];
  int m = 0;
  for (int i = last_bright; i >= 0 && i < n && m < 5; i -= direction)
    if (collinear(i) && w.peaks[static_cast<std::size_t>(i)] >= dim) ref[m++] = w.peaks[static_cast<std::size_t>(i)];
  std::sort(ref, ref + m);
  const double local = ref[m / 2];
  int run = 0;
  for (int i = last_bright + direction; i >= 0 && i < n; i += direction)
    if (collinear(i) && w.peaks[static_cast<std::size_t>(i)] < 0.6 * local) ++run;
  return run;
}

bool CrossDetector::image_span(const GrayImage& image, const DetectedLine& line, double& lo, double& hi) {
  lo = -1e18;
  hi = 1e18;
  const double bounds[2] = {static_cast<double>(image.width - 1), static_cast<double>(image.height - 1)};
  for (int axis = 0; axis < 2; ++axis) {
    const double d = line.dir(axis);
    if (std::abs(d) < 1e-12) {
      if (line.centre(axis) < 0.0 || line.centre(axis) > bounds[axis]) return false;
      continue;
    }
    const double s0 = -line.centre(axis) / d, s1 = (bounds[axis] - line.centre(axis)) / d;
    lo = std::max(lo, std::min(s0, s1));
    hi = std::min(hi, std::max(s0, s1));
  }
  return lo < hi;
}

void CrossDetector::extend_to_border(const GrayImage& image, DetectedLine& line) const {
  // Profiles that leave the image are skipped, so a line stops being sampled a little before the border. When its
  // extent ends that close to where it leaves the image, it is seen up to the border.
  const double R = settings_.profile_half_width_px;
  const Vec2 n(-line.dir.y(), line.dir.x());
  double lo = -1e18, hi = 1e18, reach_lo = 0.0, reach_hi = 0.0;
  if (!image_span(image, line, lo, hi)) return;
  lo = -1e18;
  hi = 1e18;
  const double bounds[2] = {static_cast<double>(image.width - 1), static_cast<double>(image.height - 1)};
  for (int axis = 0; axis < 2; ++axis) {
    const double d = line.dir(axis);
    if (std::abs(d) < 1e-9) continue;
    // Along the line, profiles of half width R stop |n_axis| R / |d_axis| before this border.
    const double reach = settings_.support_px + std::abs(n(axis)) * R / std::max(std::abs(d), 0.1);
    const double s0 = (0.0 - line.centre(axis)) / d, s1 = (bounds[axis] - line.centre(axis)) / d;
    const double a = std::min(s0, s1), b = std::max(s0, s1);
    if (a > lo) {
      lo = a;
      reach_lo = reach;
    }
    if (b < hi) {
      hi = b;
      reach_hi = reach;
    }
  }
  if (line.s_min > lo && line.s_min - lo < reach_lo) line.s_min = lo;
  if (line.s_max < hi && hi - line.s_max < reach_hi) line.s_max = hi;
}

void CrossDetector::hough_pieces(const GrayImage& image) {
  Work& w = *work_;
  const cv::Mat view(image.height, image.width, CV_8UC1, const_cast<std::uint8_t*>(image.pixels.data()),
                     static_cast<std::size_t>(image.stride));
  // Edges and Hough on a pyramid level (cost ~ edge pixels x angles); the refinement works on the full image, so
  // the pieces only need to be within the profile's reach of the true lines.
  const cv::Mat* edge_input = &view;
  for (int level = 0; level < settings_.pyramid_levels; ++level) {
    cv::pyrDown(*edge_input, w.pyramid[level]);
    edge_input = &w.pyramid[level];
  }
  const double scale = std::ldexp(1.0, settings_.pyramid_levels);  // full-resolution px per level px
  // Canny from our own 3x3 Sobel derivatives (the same ones cv::Canny computes), so that one edge of each stripe
  // can be dropped: a bright stripe has a rising and a falling edge whose gradients point opposite ways, and only
  // the edges whose gradient points into the half-plane dx > 0 (or dx = 0, dy > 0) are kept. Each line then gives
  // Hough one edge instead of two, which halves its votes (Hough is the detector's largest cost) and the pieces;
  // the kept edge lies within a stripe's half width of its centre, well inside the refinement's profile.
  cv::Sobel(*edge_input, w.dx, CV_16S, 1, 0, 3, 1, 0, cv::BORDER_REPLICATE);  // cv::Canny's own border
  cv::Sobel(*edge_input, w.dy, CV_16S, 0, 1, 3, 1, 0, cv::BORDER_REPLICATE);
  cv::Canny(w.dx, w.dy, w.edges, settings_.canny_low, settings_.canny_high, false);
  // Branch-free (noise makes the sign of gx random: a branch on it mispredicts), and the bounds in locals (a byte
  // store may alias the Mat's fields, which the compiler would then reload): the loop vectorises.
  const int rows = w.edges.rows, cols = w.edges.cols;
  for (int r = 0; r < rows; ++r) {
    std::uint8_t* e = w.edges.ptr<std::uint8_t>(r);
    const std::int16_t* gx = w.dx.ptr<std::int16_t>(r);
    const std::int16_t* gy = w.dy.ptr<std::int16_t>(r);
    for (int c = 0; c < cols; ++c) {
      // Bitwise, not logical, operators: no short-circuit branch.
      const unsigned keep = static_cast<unsigned>(gx[c] > 0) |
                            (static_cast<unsigned>(gx[c] == 0) & static_cast<unsigned>(gy[c] > 0));
      e[c] = static_cast<std::uint8_t>(e[c] & (0u - keep));
    }
  }
  cv::HoughLinesP(w.edges, w.pieces, settings_.hough_rho_px, settings_.hough_theta, settings_.hough_threshold,
                  settings_.hough_min_length_px / scale, settings_.hough_max_gap_px / scale);
  for (cv::Vec4i& piece : w.pieces) {
    // Level pixel centres (x + 0.5) * scale - 0.5 in full-resolution coordinates; rounded, as Hough gives integers.
    for (int c = 0; c < 4; ++c) piece[c] = static_cast<int>(std::lround((piece[c] + 0.5) * scale - 0.5));
  }
}

namespace {

Vec2 piece_end(const cv::Vec4i& piece, int end) { return Vec2(piece[2 * end], piece[2 * end + 1]); }

}  // namespace

void CrossDetector::group_pieces() {
  // Paper Section 5: pieces of the same slope within a distance threshold are one line (both edges of a stripe,
  // and the pieces a crossing breaks it into).
  Work& w = *work_;
  const int n = static_cast<int>(w.pieces.size());
  w.parent.resize(static_cast<std::size_t>(n));
  std::iota(w.parent.begin(), w.parent.end(), 0);
  const double sin_merge = std::sin(settings_.merge_angle);
  auto tip = [&](int i, int e) { return piece_end(w.pieces[static_cast<std::size_t>(i)], e); };
  for (int i = 0; i < n; ++i) {
    const Vec2 ai = tip(i, 0), bi = tip(i, 1);
    const double li = (bi - ai).norm();
    if (li < 1e-9) continue;
    const Vec2 di = (bi - ai) / li;
    for (int j = i + 1; j < n; ++j) {
      const Vec2 aj = tip(j, 0), bj = tip(j, 1);
      const double lj = (bj - aj).norm();
      if (lj < 1e-9) continue;
      const Vec2 dj = (bj - aj) / lj;
      if (sin_between(di, dj) > sin_merge) continue;
      // Both end points of the shorter piece within merge_distance of the longer piece's line.
      const bool i_long = li >= lj;
      const Vec2 la = i_long ? ai : aj, ld = i_long ? di : dj;
      const Vec2 sa = i_long ? aj : ai, sb = i_long ? bj : bi;
      if (std::abs(cross2(ld, sa - la)) > settings_.merge_distance_px ||
          std::abs(cross2(ld, sb - la)) > settings_.merge_distance_px) {
        continue;
      }
      const int ri = w.find(i), rj = w.find(j);
      if (ri != rj) w.parent[static_cast<std::size_t>(rj)] = ri;
    }
  }
  // One line per group: the length-weighted fit through its pieces' end points, spanning them.
  w.merged.clear();
  for (int root = 0; root < n; ++root) {
    if (w.find(root) != root) continue;
    w.pts.clear();
    w.wts.clear();
    for (int i = 0; i < n; ++i) {
      if (w.find(i) != root) continue;
      const Vec2 a = tip(i, 0), b = tip(i, 1);
      const double len = (b - a).norm();
      w.pts.push_back(a);
      w.wts.push_back(len + 1.0);
      w.pts.push_back(b);
      w.wts.push_back(len + 1.0);
    }
    DetectedLine line;
    fit_line(w.pts, w.wts, line.centre, line.dir);
    line.s_min = 1e18;
    line.s_max = -1e18;
    for (const Vec2& p : w.pts) {
      const double s = (p - line.centre).dot(line.dir);
      line.s_min = std::min(line.s_min, s);
      line.s_max = std::max(line.s_max, s);
    }
    w.merged.push_back(line);
  }
}

void CrossDetector::keep_distinct(const DetectedLine& line) {
  // Two groups may refine to the same ridge: keep the better supported one, with the union of both extents.
  const double sin_merge = std::sin(settings_.merge_angle);
  for (DetectedLine& other : lines_) {
    if (sin_between(other.dir, line.dir) >= sin_merge || std::abs(cross2(other.dir, line.centre - other.centre)) >= 1.0)
      continue;
    DetectedLine kept = line.samples > other.samples ? line : other;
    const DetectedLine& dropped = line.samples > other.samples ? other : line;
    for (double s : {dropped.s_min, dropped.s_max}) {
      const double t = (dropped.centre + s * dropped.dir - kept.centre).dot(kept.dir);
      kept.s_min = std::min(kept.s_min, t);
      kept.s_max = std::max(kept.s_max, t);
    }
    other = kept;
    return;
  }
  lines_.push_back(line);
}

void CrossDetector::find_lines(const GrayImage& image) {
  hough_pieces(image);
  group_pieces();
  lines_.clear();
  for (DetectedLine& line : work_->merged)
    if (refine_line(image, line)) keep_distinct(line);
  for (DetectedLine& line : lines_)
    for (int k = 0; k < 2; ++k) line.has_end[k] = line_end(image, line, k == 0 ? -1 : 1, line.end[k]);
}

bool CrossDetector::line_end(const GrayImage& image, const DetectedLine& l, int side, Vec2& end) const {
  // The extent [s_min, s_max] ends at the last accepted profile, within a sample step of the stripe's end; the
  // renderer's (and a camera's) end is a ramp about one pixel long centred on the true end. Along the centre line,
  // from a step inside s_end outward in quarter pixels: the first fall below half between the ridge level (where
  // the walk starts) and the floor, interpolated linearly, is the end. The floor is judged where the end can no
  // longer be (a sample step and the ramp beyond s_end), over two profile half widths; it must be bare (no other
  // line continuing or crossing there, which would lift it by about a line's contrast).
  constexpr double kStep = 0.25;
  constexpr int kMaxSamples = 256;
  const double s_end = side > 0 ? l.s_max : l.s_min;
  const double inside = settings_.sample_step_px + 1.0;
  const double floor_from = inside + settings_.sample_step_px + 2.0;
  const double length = floor_from + 2.0 * settings_.profile_half_width_px;
  const Vec2 a = l.centre + (s_end - side * inside) * l.dir, b = a + (side * length) * l.dir;
  const double margin = sensor_.gates.margin_px + settings_.profile_half_width_px;
  if (!cross_light::inside_image(sensor_.camera, a, margin) || !cross_light::inside_image(sensor_.camera, b, margin))
    return false;  // runs out of the image (or ends too near its border to be told from leaving it)
  const int n = std::min(kMaxSamples - 1, static_cast<int>(length / kStep));
  double v[kMaxSamples];
  double floor_lo = 1e9, floor_hi = -1e9;
  for (int i = 0; i <= n; ++i) {
    v[i] = bilinear(image, a + (side * i * kStep) * l.dir);
    if (i * kStep >= floor_from) {
      floor_lo = std::min(floor_lo, v[i]);
      floor_hi = std::max(floor_hi, v[i]);
    }
  }
  const double ridge = v[0];
  if (ridge - floor_lo < settings_.min_contrast || floor_hi - floor_lo > 0.25 * (ridge - floor_lo)) return false;
  const double half = 0.5 * (ridge + floor_lo);
  for (int i = 1; i <= n; ++i) {
    if (v[i] >= half) continue;
    const double t = (i - 1 + (v[i - 1] - half) / (v[i - 1] - v[i])) * kStep;
    end = a + (side * t) * l.dir;
    return true;
  }
  return false;
}

bool CrossDetector::image_fits_sensor(const GrayImage& image) const {
  const cross_light::CameraIntrinsics& k = sensor_.camera;
  return image.width == k.width && image.height == k.height && image.stride >= image.width &&
         image.pixels.size() >= static_cast<std::size_t>(image.stride) * static_cast<std::size_t>(image.height);
}

bool CrossDetector::seen_at(const DetectedLine& l, double s, double sin_angle) const {
  // Within support_px of the sampled extent, widened near a crossing with another line: the refinement drops the
  // profiles that touch the crossing line, over about half_width / sin(angle).
  const double tol = settings_.support_px + settings_.profile_half_width_px / std::max(sin_angle, 0.1);
  return s >= l.s_min - tol && s <= l.s_max + tol;
}

bool CrossDetector::find_cross(LaserCross& cross) const {
  // Paper step 1 (docs/math.md §1): the two brightest lines above laser_min_level crossing inside the image.
  const double sin_laser = std::sin(settings_.laser_min_angle);
  int best_a = -1, best_b = -1;
  double best_level = -1.0;
  const int n = static_cast<int>(lines_.size());
  for (int a = 0; a < n; ++a) {
    const DetectedLine& la = lines_[static_cast<std::size_t>(a)];
    if (la.brightness < settings_.laser_min_level) continue;
    for (int b = a + 1; b < n; ++b) {
      const DetectedLine& lb = lines_[static_cast<std::size_t>(b)];
      if (lb.brightness < settings_.laser_min_level || sin_between(la.dir, lb.dir) < sin_laser) continue;
      Vec2 p;
      double sa, sb;
      const double sin_ab = sin_between(la.dir, lb.dir);
      if (!intersect(la, lb, p, sa, sb) || !cross_light::inside_image(sensor_.camera, p, sensor_.gates.margin_px) ||
          !seen_at(la, sa, sin_ab) || !seen_at(lb, sb, sin_ab)) {
        continue;
      }
      const double level = std::min(la.brightness, lb.brightness);
      if (level > best_level) {
        best_level = level;
        best_a = a;
        best_b = b;
        cross.p0 = p;
      }
    }
  }
  if (best_a < 0) return false;
  // s1 / s2 by orientation: the assignment that best matches the expected directions (lines are unsigned).
  const Vec2& da = lines_[static_cast<std::size_t>(best_a)].dir;
  const Vec2& db = lines_[static_cast<std::size_t>(best_b)].dir;
  const double keep = std::abs(da.dot(expected_dir_[0])) + std::abs(db.dot(expected_dir_[1]));
  const double swap = std::abs(db.dot(expected_dir_[0])) + std::abs(da.dot(expected_dir_[1]));
  cross.laser[0] = keep >= swap ? best_a : best_b;
  cross.laser[1] = keep >= swap ? best_b : best_a;
  return true;
}

bool CrossDetector::laser_crossings(const DetectedLine& S, const LaserCross& cross, Vec2& p1, Vec2& p2) const {
  const DetectedLine& L1 = lines_[static_cast<std::size_t>(cross.laser[0])];
  const DetectedLine& L2 = lines_[static_cast<std::size_t>(cross.laser[1])];
  const double sin_gate = std::sin(std::max(1.0 * kDegToRad, sensor_.gates.min_line_angle));
  if (sin_between(S.dir, L1.dir) < sin_gate * 0.5 || sin_between(S.dir, L2.dir) < sin_gate * 0.5) return false;
  double s1, t1, s2, t2;
  if (!intersect(S, L1, p1, s1, t1) || !intersect(S, L2, p2, s2, t2)) return false;
  const double sin1 = sin_between(S.dir, L1.dir), sin2 = sin_between(S.dir, L2.dir);
  if (!seen_at(S, s1, sin1) || !seen_at(S, s2, sin2) || !seen_at(L1, t1, sin1) || !seen_at(L2, t2, sin2)) return false;
  const double margin = sensor_.gates.margin_px;
  return cross_light::inside_image(sensor_.camera, p1, margin) && cross_light::inside_image(sensor_.camera, p2, margin);
}

CrossDetector::NodeChoice CrossDetector::nearest_node(int c, const LaserCross& cross, bool to_tracked,
                                                      double s_foot) const {
  // Nodes: crossings of S with the other pattern lines at >= node_min_angle, inside the image and seen on both lines.
  const DetectedLine& S = lines_[static_cast<std::size_t>(c)];
  const double sin_node = std::sin(settings_.node_min_angle);
  NodeChoice best;
  double best_key = 1e18;
  double s_prev = 0.0;
  bool have_any = false;
  const auto consider = [&](const Vec2& q, double sq, int line) {
    if (have_any) best.spacing = std::min(best.spacing, std::abs(sq - s_prev));
    s_prev = sq;
    have_any = true;
    const double key = to_tracked ? (q - tracker_.node()).norm() : std::abs(sq - s_foot);
    if (key < best_key) {
      best_key = key;
      best.px = q;
      best.line = line;
    }
  };
  const int n = static_cast<int>(lines_.size());
  for (int m = 0; m < n; ++m) {
    if (m == c || m == cross.laser[0] || m == cross.laser[1]) continue;
    const DetectedLine& M = lines_[static_cast<std::size_t>(m)];
    if (sin_between(S.dir, M.dir) < sin_node) continue;
    Vec2 q;
    double sq, tq;
    const double sin_sm = sin_between(S.dir, M.dir);
    if (!intersect(S, M, q, sq, tq) || !seen_at(S, sq, sin_sm) || !seen_at(M, tq, sin_sm) ||
        !cross_light::inside_image(sensor_.camera, q, sensor_.gates.margin_px)) {
      continue;
    }
    consider(q, sq, m);
  }
  // A finite segment's end in view is a node too (paper Section 5; the forward model's node of `pattern:
  // segments`); the line itself stands for the line making it.
  for (int k = 0; k < 2; ++k) {
    if (!S.has_end[k] || !cross_light::inside_image(sensor_.camera, S.end[k], sensor_.gates.margin_px)) continue;
    consider(S.end[k], (S.end[k] - S.centre).dot(S.dir), c);
  }
  return best;
}

bool CrossDetector::triangle_size(const Vec2& p0, const Vec2& p1, const Vec2& p2, double& b, double& h) const {
  // The triangle size in metres (docs/math.md §2.6): back-project with the sensor's planes (§1).
  Vec3 P0, P1, P2;
  if (!cross_light::back_project_axis(sensor_, p0, P0) ||
      !cross_light::back_project(sensor_, sensor_.plane[0], p1, P1) ||
      !cross_light::back_project(sensor_, sensor_.plane[1], p2, P2)) {
    return false;
  }
  b = (P1 - P2).norm();
  if (!(b > 0.0)) return false;
  h = (P0 - P1).cross(P1 - P2).norm() / b;
  return true;
}

CrossDetector::CandidateResult CrossDetector::evaluate_candidate(int c, const LaserCross& cross,
                                                                 Candidate& out) const {
  const DetectedLine& S = lines_[static_cast<std::size_t>(c)];
  Vec2 p1, p2;
  if (!laser_crossings(S, cross, p1, p2)) return CandidateResult::kNone;
  const double s_foot = (cross.p0 - S.centre).dot(S.dir);
  const bool track_here =
      tracker_.active() && std::abs(S.dir.dot(tracker_.dir())) > std::cos(settings_.track.max_angle);
  NodeChoice node = nearest_node(c, cross, track_here, s_foot);
  if (node.line < 0) return CandidateResult::kNone;
  bool tracked = false;
  if (track_here) {
    // The same node within the gate, which stays below half the node spacing so that a neighbour cannot be
    // taken for it; the line must pass near the previous node too (a parallel neighbour is a spacing away).
    tracked = tracker_.continues(cross_light::TrackCandidate{S.centre, S.dir, node.px, node.spacing});
    // Not the tracked node: fall back to the node nearest to the foot of p0 (the spacing is the line's, the same).
    if (!tracked) node = nearest_node(c, cross, false, s_foot);
  }
  if (cross_light::check_image_gates(sensor_, cross.p0, p1, p2, node.px) != cross_light::ImageGate::kOk) {
    return CandidateResult::kRejected;
  }
  double b = 0.0, h = 0.0;
  if (!triangle_size(cross.p0, p1, p2, b, h)) return CandidateResult::kRejected;
  out.detection.p0 = cross.p0;
  out.detection.p1 = p1;
  out.detection.p2 = p2;
  out.detection.origin = node.px;
  out.detection.segment_line = c;
  out.detection.node_line = node.line;
  out.detection.tracked = tracked;
  out.detection.b_m = b;
  out.detection.h_m = h;
  out.score = std::min(b, 2.0 * h);
  out.spacing = node.spacing;
  return CandidateResult::kValid;
}

DetectReason CrossDetector::choose_segment(const LaserCross& cross, Candidate& best) const {
  // Steps 5-6: candidates, gates, the largest triangle (docs/math.md §2.5-2.6) or the tracked segment.
  bool any_candidate = false, have_best = false;
  const int n = static_cast<int>(lines_.size());
  for (int c = 0; c < n; ++c) {
    if (c == cross.laser[0] || c == cross.laser[1]) continue;
    Candidate candidate;
    const CandidateResult result = evaluate_candidate(c, cross, candidate);
    if (result == CandidateResult::kNone) continue;
    any_candidate = true;
    if (result != CandidateResult::kValid) continue;
    // keep_segment: a tracked candidate beats every untracked one; otherwise (and among equals) the larger triangle.
    const int rank = settings_.keep_segment && candidate.detection.tracked ? 1 : 0;
    const int best_rank = settings_.keep_segment && best.detection.tracked ? 1 : 0;
    if (have_best && !(rank > best_rank || (rank == best_rank && candidate.score > best.score))) continue;
    best = candidate;
    have_best = true;
  }
  if (have_best) return DetectReason::kOk;
  return any_candidate ? DetectReason::kDegenerate : DetectReason::kNoSegment;
}

DetectReason CrossDetector::detect(const GrayImage& image, Detection& out) {
  const auto fail = [&](DetectReason r) {
    tracker_.miss();
    return r;
  };
  if (!image_fits_sensor(image)) {
    lines_.clear();
    work_->pieces.clear();
    return fail(DetectReason::kBadImage);
  }
  find_lines(image);
  if (lines_.size() < 2) return fail(lines_.empty() ? DetectReason::kNoLines : DetectReason::kNoCross);
  LaserCross cross;
  if (!find_cross(cross)) return fail(DetectReason::kNoCross);
  for (int k = 0; k < 2; ++k)
    if (lines_[static_cast<std::size_t>(cross.laser[k])].dim_collinear >= kOverlapMinProfiles)
      return fail(DetectReason::kOverlap);
  Candidate best;
  if (const DetectReason r = choose_segment(cross, best); r != DetectReason::kOk) return fail(r);
  best.detection.laser[0] = cross.laser[0];
  best.detection.laser[1] = cross.laser[1];
  const DetectedLine& S = lines_[static_cast<std::size_t>(best.detection.segment_line)];
  best.detection.track =
      tracker_.accept(cross_light::TrackCandidate{S.centre, S.dir, best.detection.origin, best.spacing});
  out = best.detection;
  return DetectReason::kOk;
}

}  // namespace slvnav::cross_light_image
