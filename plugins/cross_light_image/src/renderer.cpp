// Synthetic downward camera frames of the cross-light sensor (see renderer.hpp).
#include <slvnav_cross_light_image/renderer.hpp>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace slvnav::cross_light_image {

namespace {

using cross_light::CameraPose;
using cross_light::clip_interval;
using cross_light::FloorPattern;

constexpr double kMinDepth = 1e-3;   // m: floor points closer to the camera plane are not drawn
constexpr double kMaxRange = 500.0;  // m: bound of an infinite grid line (only reached with the horizon in view)
constexpr double kInf = std::numeric_limits<double>::infinity();

double clamp01(double x) { return x < 0.0 ? 0.0 : (x > 1.0 ? 1.0 : x); }

// A well-mixed word of (a, b): the floor-fixed fields hash their seed with a line, cell or lattice index.
std::uint64_t mix(std::uint64_t a, std::uint64_t b) {
  std::uint64_t x = a ^ (b * 0xD6E8FEB86659FD93ull);
  return splitmix64(x);
}
std::uint64_t mix(std::uint64_t a, std::int64_t b, std::int64_t c) {
  return mix(mix(a, static_cast<std::uint64_t>(b)), static_cast<std::uint64_t>(c));
}
// Uniform in [0, 1) from the top 53 bits of a hash.
double unit(std::uint64_t h) { return static_cast<double>(h >> 11) * 0x1.0p-53; }
// A zero-mean, unit-variance value of a lattice node: uniform in [-sqrt 3, sqrt 3) (cheap: one hash, no log).
double lattice_value(std::uint64_t seed, std::int64_t ix, std::int64_t iy) {
  return std::sqrt(3.0) * (2.0 * unit(mix(seed, ix, iy)) - 1.0);
}
double smoothstep(double x) { return x * x * (3.0 - 2.0 * x); }
// RMS of the smoothstep-interpolated lattice of unit-variance values, averaged over a cell: per axis the mean of
// S^2 + (1 - S)^2 is 26/35, the variance the square of that, so the RMS is 26/35.
constexpr double kValueNoiseRms = 26.0 / 35.0;


}  // namespace

FloorSeeds FloorSeeds::from_run_seed(std::uint64_t seed) {
  FloorSeeds s;
  s.gaps = stream_seed(seed, "broken_segments");
  s.texture = stream_seed(seed, "floor_texture");
  s.stains = stream_seed(seed, "floor_stains");
  return s;
}

Renderer::Renderer(const cross_light::SensorConfig& sensor, FloorPattern pattern, const RenderStyle& style,
                   const RenderDefects& defects)
    : sensor_(sensor), pattern_(std::move(pattern)), style_(style), defects_(defects) {
  if (defects_.illumination()) {  // the same for every frame
    const int w = sensor_.camera.width, h = sensor_.camera.height;
    illumination_.resize(static_cast<std::size_t>(w) * static_cast<std::size_t>(h));
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u) illumination_[static_cast<std::size_t>(v) * static_cast<std::size_t>(w) + static_cast<std::size_t>(u)] = illumination(u, v);
  }
}

void Renderer::line_gaps(int family, std::int64_t line, double s_lo, double s_hi, std::vector<LineGap>& out) const {
  out.clear();
  if (!defects_.gaps() || !(s_lo <= s_hi)) return;
  const double cell = 1.0 / defects_.gaps_per_m, len = defects_.gap_length_m;
  const std::uint64_t line_seed = mix(seeds_.gaps, family, line);
  // A gap starts inside its cell and may reach into the following cells (len < cell is not required).
  const auto k_lo = static_cast<std::int64_t>(std::floor((s_lo - len) / cell));
  const auto k_hi = static_cast<std::int64_t>(std::floor(s_hi / cell));
  for (std::int64_t k = k_lo; k <= k_hi; ++k) {
    const double begin = (static_cast<double>(k) + unit(mix(line_seed, static_cast<std::uint64_t>(k)))) * cell;
    if (begin + len >= s_lo && begin <= s_hi) out.push_back({begin, begin + len});
  }
}

double Renderer::floor_albedo(const Vec2& xy) const {
  if (!(defects_.texture_sigma > 0.0)) return style_.floor_level;
  const double L = defects_.texture_length_m;
  const double gx = xy.x() / L, gy = xy.y() / L;
  const double fx = std::floor(gx), fy = std::floor(gy);
  const auto ix = static_cast<std::int64_t>(fx), iy = static_cast<std::int64_t>(fy);
  const double sx = smoothstep(gx - fx), sy = smoothstep(gy - fy);
  const std::uint64_t seed = seeds_.texture;
  const double z = (1.0 - sy) * ((1.0 - sx) * lattice_value(seed, ix, iy) + sx * lattice_value(seed, ix + 1, iy)) +
                   sy * ((1.0 - sx) * lattice_value(seed, ix, iy + 1) + sx * lattice_value(seed, ix + 1, iy + 1));
  return style_.floor_level + defects_.texture_sigma * z / kValueNoiseRms;
}

void Renderer::stains_near(double x_lo, double x_hi, double y_lo, double y_hi, std::vector<Vec2>& out) const {
  out.clear();
  if (!(defects_.stains_per_m2 > 0.0 && defects_.stain_depth > 0.0)) return;
  const double cell = 1.0 / std::sqrt(defects_.stains_per_m2), R = defects_.stain_radius_m;
  // A centre lies in its own cell, so a stain reaching the box has its cell within R of the box.
  const auto i_lo = static_cast<std::int64_t>(std::floor((x_lo - R) / cell));
  const auto i_hi = static_cast<std::int64_t>(std::floor((x_hi + R) / cell));
  const auto j_lo = static_cast<std::int64_t>(std::floor((y_lo - R) / cell));
  const auto j_hi = static_cast<std::int64_t>(std::floor((y_hi + R) / cell));
  for (std::int64_t i = i_lo; i <= i_hi; ++i) {
    for (std::int64_t j = j_lo; j <= j_hi; ++j) {
      const std::uint64_t h = mix(seeds_.stains, i, j);
      out.emplace_back((static_cast<double>(i) + unit(h)) * cell, (static_cast<double>(j) + unit(mix(h, 1u))) * cell);
    }
  }
}

double Renderer::stain_factor(const Vec2& xy, const std::vector<Vec2>& stains) const {
  const double R2 = defects_.stain_radius_m * defects_.stain_radius_m;
  double factor = 1.0;
  for (const Vec2& centre : stains) {
    const double r2 = (xy - centre).squaredNorm() / R2;
    if (r2 < 1.0) factor *= 1.0 - defects_.stain_depth * (1.0 - r2) * (1.0 - r2);
  }
  return factor;
}

double Renderer::stain_factor(const Vec2& xy) const {
  std::vector<Vec2> stains;
  stains_near(xy.x(), xy.x(), xy.y(), xy.y(), stains);
  return stain_factor(xy, stains);
}

void Renderer::draw_stains(const CameraPose& pose, double x_lo, double x_hi, double y_lo, double y_hi) {
  const int w = sensor_.camera.width, h = sensor_.camera.height;
  stain_.assign(static_cast<std::size_t>(w) * static_cast<std::size_t>(h), 1.0);
  stains_near(x_lo, x_hi, y_lo, y_hi, stains_);
  const Mat3 C_wc = pose.C_cw.transpose();
  const double R = defects_.stain_radius_m;
  std::vector<Vec2> one(1);
  for (const Vec2& c : stains_) {
    double u_lo = kInf, u_hi = -kInf, v_lo = kInf, v_hi = -kInf;
    bool in_front = true;
    for (const Vec2& corner : {Vec2(c.x() - R, c.y() - R), Vec2(c.x() + R, c.y() - R), Vec2(c.x() - R, c.y() + R),
                               Vec2(c.x() + R, c.y() + R)}) {
      const Vec3 Xc = C_wc * (Vec3(corner.x(), corner.y(), 0.0) - pose.p_w);
      if (!(Xc.z() > kMinDepth)) {
        in_front = false;
        break;
      }
      const Vec2 p = cross_light::project(sensor_.camera, Xc);
      u_lo = std::min(u_lo, p.x());
      u_hi = std::max(u_hi, p.x());
      v_lo = std::min(v_lo, p.y());
      v_hi = std::max(v_hi, p.y());
    }
    // A square reaching behind the camera: the whole image (rare: a stain under the camera's own plane).
    if (!in_front) u_lo = v_lo = 0.0, u_hi = w - 1.0, v_hi = h - 1.0;
    const int u0 = std::max(0, static_cast<int>(std::floor(u_lo))), u1 = std::min(w - 1, static_cast<int>(std::ceil(u_hi)));
    const int v0 = std::max(0, static_cast<int>(std::floor(v_lo))), v1 = std::min(h - 1, static_cast<int>(std::ceil(v_hi)));
    one[0] = c;
    for (int v = v0; v <= v1; ++v) {
      for (int u = u0; u <= u1; ++u) {
        const Vec3 r_w = pose.C_cw * cross_light::pixel_ray(sensor_.camera, Vec2(u, v));
        double t = 0.0;
        if (!cross_light::floor_cut(pose.p_w, r_w, t)) continue;
        const Vec2 xy = (pose.p_w + t * r_w).head<2>();
        stain_[static_cast<std::size_t>(v) * static_cast<std::size_t>(w) + static_cast<std::size_t>(u)] *= stain_factor(xy, one);
      }
    }
  }
}

bool Renderer::floor_footprint(const CameraPose& pose, double& x_lo, double& x_hi, double& y_lo, double& y_hi) const {
  // The corner rays (half a pixel beyond the image) bound the floor seen when all of them reach it.
  const cross_light::CameraIntrinsics& k = sensor_.camera;
  x_lo = y_lo = kInf;
  x_hi = y_hi = -kInf;
  const Vec2 corners[4] = {{-1.0, -1.0}, {k.width + 0.0, -1.0}, {-1.0, k.height + 0.0}, {k.width + 0.0, k.height + 0.0}};
  for (const Vec2& c : corners) {
    const Vec3 r_w = pose.C_cw * cross_light::pixel_ray(k, c);
    double t = 0.0;
    if (!cross_light::floor_cut(pose.p_w, r_w, t) || t > kMaxRange) return false;
    const Vec3 X = pose.p_w + t * r_w;
    x_lo = std::min(x_lo, X.x());
    x_hi = std::max(x_hi, X.x());
    y_lo = std::min(y_lo, X.y());
    y_hi = std::max(y_hi, X.y());
  }
  return true;
}

double Renderer::illumination(double u, double v) const {
  const cross_light::CameraIntrinsics& k = sensor_.camera;
  const double x = (u - k.u0) / k.fx, y = (v - k.v0) / k.fy;
  const double cos2 = 1.0 / (1.0 + x * x + y * y);
  const double vignette = 1.0 - defects_.vignetting + defects_.vignetting * cos2 * cos2;
  const double w = k.width;
  return vignette * (1.0 + defects_.gradient * (u - 0.5 * (w - 1.0)) / (w - 1.0));
}

void Renderer::draw_stripe(const Vec2& a, const Vec2& b, double width, const Layer& layer) const {
  const int w = sensor_.camera.width, h = sensor_.camera.height;
  const Vec2 ab = b - a;
  const double len = ab.norm();
  if (!(len > 1e-9)) return;
  const Vec2 d = ab / len;
  const Vec2 n(-d.y(), d.x());
  const double reach = 0.5 * width + 0.5;  // coverage of a unit pixel box: clamp(reach - distance)
  // Walk the major axis; across it the stripe covers reach / |cos| pixels on either side of the centre line.
  const bool along_u = std::abs(d.x()) >= std::abs(d.y());
  const int major_size = along_u ? w : h, minor_size = along_u ? h : w;
  const double a_major = along_u ? a.x() : a.y(), b_major = along_u ? b.x() : b.y();
  const double a_minor = along_u ? a.y() : a.x();
  const double slope = along_u ? d.y() / d.x() : d.x() / d.y();
  const double half_band = reach / (along_u ? std::abs(d.x()) : std::abs(d.y())) + 1.0;
  const int m_lo = std::max(0, static_cast<int>(std::floor(std::min(a_major, b_major) - reach - 1.0)));
  const int m_hi = std::min(major_size - 1, static_cast<int>(std::ceil(std::max(a_major, b_major) + reach + 1.0)));
  for (int m = m_lo; m <= m_hi; ++m) {
    const double centre = a_minor + (m - a_major) * slope;
    const int k_lo = std::max(0, static_cast<int>(std::ceil(centre - half_band)));
    const int k_hi = std::min(minor_size - 1, static_cast<int>(std::floor(centre + half_band)));
    for (int k = k_lo; k <= k_hi; ++k) {
      const double u = along_u ? m : k, v = along_u ? k : m;
      const Vec2 q(u - a.x(), v - a.y());
      const double along = q.dot(d);
      const double cover = clamp01(reach - std::abs(q.dot(n))) * clamp01(along + 0.5) * clamp01(len - along + 0.5);
      const std::size_t i = static_cast<std::size_t>(v) * static_cast<std::size_t>(w) + static_cast<std::size_t>(u);
      // The brighter light wins (laser over grid, and where lines cross).
      if (layer.coverage != nullptr) {
        if (cover > layer.coverage[i]) layer.coverage[i] = cover;
      } else if (cover > 0.0) {
        const double value = style_.floor_level + cover * (layer.level - style_.floor_level);
        const auto q8 = static_cast<std::uint8_t>(std::clamp(value + 0.5, 0.0, 255.0));
        if (q8 > layer.pixels[i]) layer.pixels[i] = q8;
      }
    }
  }
}

void Renderer::draw_floor_line(const CameraPose& pose, const Vec2& origin, const Vec2& dir, double t_min,
                               double t_max, bool lit_only, double width, const LineKey& key,
                               const Layer& layer) {
  // Camera coordinates of origin + t dir are A + t B; after multiplying by the (positive) depth every condition is
  // linear in t, so the drawable part is one interval.
  const Mat3 C_wc = pose.C_cw.transpose();
  const Vec3 A = C_wc * (Vec3(origin.x(), origin.y(), 0.0) - pose.p_w);
  const Vec3 B = C_wc * Vec3(dir.x(), dir.y(), 0.0);
  const cross_light::CameraIntrinsics& k = sensor_.camera;
  const double m = 0.5 * width + 2.0;  // draw a little beyond the border so the stripe's edge is complete
  double lo = std::max(t_min, -kMaxRange), hi = std::min(t_max, kMaxRange);
  clip_interval(A.z() - kMinDepth, B.z(), lo, hi);
  clip_interval(k.fx * A.x() + (k.u0 + m) * A.z(), k.fx * B.x() + (k.u0 + m) * B.z(), lo, hi);
  clip_interval((k.width - 1 + m - k.u0) * A.z() - k.fx * A.x(), (k.width - 1 + m - k.u0) * B.z() - k.fx * B.x(), lo, hi);
  clip_interval(k.fy * A.y() + (k.v0 + m) * A.z(), k.fy * B.y() + (k.v0 + m) * B.z(), lo, hi);
  clip_interval((k.height - 1 + m - k.v0) * A.z() - k.fy * A.y(), (k.height - 1 + m - k.v0) * B.z() - k.fy * B.y(), lo, hi);
  if (lit_only) clip_interval((A - sensor_.exit_c).dot(sensor_.axis_c), B.dot(sensor_.axis_c), lo, hi);
  if (!(lo < hi)) return;
  auto piece = [&](double t0, double t1) {
    draw_stripe(cross_light::project(k, A + t0 * B), cross_light::project(k, A + t1 * B), width, layer);
  };
  if (key.family < 0 || !defects_.gaps()) {
    piece(lo, hi);
    return;
  }
  // The pieces between the gaps (a piece's ends get the stripe's end ramps, so a gap's edges are anti-aliased).
  line_gaps(key.family, key.line, lo + key.s_offset, hi + key.s_offset, gaps_);
  double cursor = lo;
  for (const LineGap& g : gaps_) {
    const double g0 = g.s_begin - key.s_offset, g1 = g.s_end - key.s_offset;
    if (g0 > cursor) piece(cursor, std::min(g0, hi));
    cursor = std::max(cursor, g1);
    if (cursor >= hi) return;
  }
  piece(cursor, hi);
}

void Renderer::draw_lines(const CameraPose& pose, const Layer& grid, const Layer& laser) {
  if (!(pose.p_w.z() > 0.0)) return;
  if (pattern_.kind == FloorPattern::Kind::kGrid) {
    // Lines through the floor footprint; a corner above the horizon widens it to kMaxRange (the lines are then
    // clipped in the image).
    double x_lo, x_hi, y_lo, y_hi;
    if (!floor_footprint(pose, x_lo, x_hi, y_lo, y_hi)) {
      x_lo = pose.p_w.x() - kMaxRange;
      x_hi = pose.p_w.x() + kMaxRange;
      y_lo = pose.p_w.y() - kMaxRange;
      y_hi = pose.p_w.y() + kMaxRange;
    }
    const double s = pattern_.spacing;
    // Families as SegmentId: 0 = lines x_w = i s (s along y_w), 1 = lines y_w = j s (s along x_w).
    for (auto i = static_cast<std::int64_t>(std::ceil(x_lo / s)); i <= static_cast<std::int64_t>(std::floor(x_hi / s)); ++i) {
      draw_floor_line(pose, Vec2(static_cast<double>(i) * s, pose.p_w.y()), Vec2::UnitY(), -kInf, kInf, false,
                      style_.grid_width_px, LineKey{0, i, pose.p_w.y()}, grid);
    }
    for (auto j = static_cast<std::int64_t>(std::ceil(y_lo / s)); j <= static_cast<std::int64_t>(std::floor(y_hi / s)); ++j) {
      draw_floor_line(pose, Vec2(pose.p_w.x(), static_cast<double>(j) * s), Vec2::UnitX(), -kInf, kInf, false,
                      style_.grid_width_px, LineKey{1, j, pose.p_w.x()}, grid);
    }
  } else {
    for (std::size_t i = 0; i < pattern_.segments.size(); ++i) {
      const cross_light::FloorSegment& seg = pattern_.segments[i];
      draw_floor_line(pose, seg.origin, seg.dir, seg.s_min, seg.s_max, false, style_.grid_width_px,
                      LineKey{2, static_cast<std::int64_t>(i), 0.0}, grid);
    }
  }
  // Laser lines: the floor trace of each light plane (docs/math.md §1), lit ahead of the projector exit only.
  const Vec3 L_w = pose.p_w + pose.C_cw * sensor_.exit_c;
  for (const cross_light::LightPlane& plane : sensor_.plane) {
    const Vec3 n_w = pose.C_cw * plane.n;
    const Vec2 n_xy = n_w.head<2>();
    const double nn = n_xy.squaredNorm();
    if (nn < 1e-18) continue;  // plane parallel to the floor: no trace
    const Vec2 foot = (n_w.dot(L_w) / nn) * n_xy;  // n_w . (X - L_w) = 0 with z = 0
    // Start from the point of the trace nearest to the camera so that +-kMaxRange stays symmetric.
    const Vec2 dir = Vec2(n_xy.y(), -n_xy.x()) / std::sqrt(nn);
    const Vec2 origin = foot + (pose.p_w.head<2>() - foot).dot(dir) * dir;
    draw_floor_line(pose, origin, dir, -kInf, kInf, true, style_.laser_width_px, LineKey{}, laser);
  }
}

// The image from the coverage buffers: per sub-pose F, S and k per pixel (renderer.hpp's formation), the mean over
// the sub-poses, times the illumination, rounded.
void Renderer::compose(const CameraPose* poses, std::size_t count, NormalStream* speckle, GrayImage& image) {
  const int w = sensor_.camera.width, h = sensor_.camera.height;
  const std::size_t n_px = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  image.pixels.resize(n_px);
  grid_.resize(n_px);
  laser_.resize(n_px);
  scene_.assign(n_px, 0.0);
  speckle_.resize(n_px);
  // Speckle: a log-normal factor of mean 1 and standard deviation C, sigma^2 = ln(1 + C^2), k = exp(sigma z -
  // sigma^2 / 2), one draw per pixel that any sub-pose's laser light reaches, row-major (one pattern per frame).
  const double s2 = std::log1p(defects_.speckle_contrast * defects_.speckle_contrast), s = std::sqrt(s2);
  std::fill(speckle_.begin(), speckle_.end(), 0.0);  // here: the laser coverage of any sub-pose
  const bool floor_field = defects_.floor_field();
  const double grid_level = style_.grid_level, laser_level = style_.laser_level;
  for (int pass = speckle != nullptr ? 0 : 1; pass < 2; ++pass) {
    for (std::size_t p = 0; p < count; ++p) {
      const CameraPose& pose = poses[p];
      std::fill(grid_.begin(), grid_.end(), 0.0);
      std::fill(laser_.begin(), laser_.end(), 0.0);
      draw_lines(pose, Layer{grid_.data(), nullptr, 0.0}, Layer{laser_.data(), nullptr, 0.0});
      if (pass == 0) {
        for (std::size_t i = 0; i < n_px; ++i) speckle_[i] = std::max(speckle_[i], laser_[i]);
        continue;
      }
      const bool sees_floor = floor_field && pose.p_w.z() > 0.0;
      // The stains: each one's disc drawn into stain_ over the image box of its bounding square (a convex
      // quadrilateral containing the disc's image), so the cost goes with the stained area. With the horizon in
      // view (no bounded footprint) every pixel looks its stains up itself.
      double x_lo, x_hi, y_lo, y_hi;
      const bool bounded = sees_floor && floor_footprint(pose, x_lo, x_hi, y_lo, y_hi);
      if (bounded) draw_stains(pose, x_lo, x_hi, y_lo, y_hi);
      for (int v = 0; v < h; ++v) {
        for (int u = 0; u < w; ++u) {
          const std::size_t i = static_cast<std::size_t>(v) * static_cast<std::size_t>(w) + static_cast<std::size_t>(u);
          double F = style_.floor_level, S = 1.0;
          if (sees_floor) {
            const Vec3 r_w = pose.C_cw * cross_light::pixel_ray(sensor_.camera, Vec2(u, v));
            double t = 0.0;
            if (cross_light::floor_cut(pose.p_w, r_w, t)) {
              const Vec2 xy = (pose.p_w + t * r_w).head<2>();
              F = floor_albedo(xy);
              S = bounded ? stain_[i] : stain_factor(xy);
            }
          }
          const double grid = F + grid_[i] * (grid_level - F);
          const double laser = F + laser_[i] * (laser_level - F) * (speckle != nullptr ? speckle_[i] : 1.0);
          scene_[i] += S * std::max(grid, laser);
        }
      }
    }
    if (pass == 0) {
      for (double& k : speckle_) k = k > 0.0 ? std::exp(s * speckle->next() - 0.5 * s2) : 1.0;
    }
  }
  const double inv_count = 1.0 / static_cast<double>(count);
  const bool lit = defects_.illumination();
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * static_cast<std::size_t>(w) + static_cast<std::size_t>(u);
      double value = scene_[i] * inv_count;
      if (lit) value *= illumination_[i];
      image.pixels[i] = static_cast<std::uint8_t>(std::clamp(value + 0.5, 0.0, 255.0));
    }
  }
}

void Renderer::render(const CameraPose& pose, NormalStream* noise, GrayImage& image) {
  render(&pose, 1, noise, nullptr, image);
}

void Renderer::render(const CameraPose* poses, std::size_t count, NormalStream* noise, NormalStream* speckle,
                      GrayImage& image) {
  const int w = sensor_.camera.width, h = sensor_.camera.height;
  const std::size_t n_px = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  image.width = w;
  image.height = h;
  image.stride = w;
  const bool speckled = defects_.speckle_contrast > 0.0 && speckle != nullptr;
  const bool floor_field = defects_.floor_field(), lit = defects_.illumination();
  if (count == 1 && !floor_field && !speckled && !lit) {
    image.pixels.assign(n_px, static_cast<std::uint8_t>(std::clamp(style_.floor_level + 0.5, 0.0, 255.0)));
    draw_lines(poses[0], Layer{nullptr, image.pixels.data(), style_.grid_level},
               Layer{nullptr, image.pixels.data(), style_.laser_level});
  } else {
    compose(poses, count, speckled ? speckle : nullptr, image);
  }
  std::uint8_t* px = image.pixels.data();

  if (style_.blur_sigma_px > 0.0) {
    cv::Mat view(h, w, CV_8UC1, px, static_cast<std::size_t>(w));
    cv::GaussianBlur(view, view, cv::Size(0, 0), style_.blur_sigma_px, style_.blur_sigma_px, cv::BORDER_REPLICATE);
  }
  if (style_.noise_sigma > 0.0 && noise != nullptr) {
    const double sigma = style_.noise_sigma;
    for (std::uint8_t& p : image.pixels) {
      const double v = static_cast<double>(p) + sigma * noise->next();
      p = static_cast<std::uint8_t>(std::clamp(v + 0.5, 0.0, 255.0));
    }
  }
}

}  // namespace slvnav::cross_light_image
