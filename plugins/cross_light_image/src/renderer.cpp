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

}  // namespace

Renderer::Renderer(const cross_light::SensorConfig& sensor, FloorPattern pattern, const RenderStyle& style)
    : sensor_(sensor), pattern_(std::move(pattern)), style_(style) {}

void Renderer::draw_stripe(const Vec2& a, const Vec2& b, double width, double level, std::uint8_t* pixels) const {
  const int w = sensor_.camera.width, h = sensor_.camera.height;
  const Vec2 ab = b - a;
  const double len = ab.norm();
  if (!(len > 1e-9)) return;
  const Vec2 d = ab / len;
  const Vec2 n(-d.y(), d.x());
  const double reach = 0.5 * width + 0.5;  // coverage of a unit pixel box: clamp(reach - distance)
  const double floor_level = style_.floor_level;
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
      if (cover <= 0.0) continue;
      const double value = floor_level + cover * (level - floor_level);
      std::uint8_t& px = pixels[static_cast<std::size_t>(v) * static_cast<std::size_t>(w) + static_cast<std::size_t>(u)];
      const auto q8 = static_cast<std::uint8_t>(std::clamp(value + 0.5, 0.0, 255.0));
      if (q8 > px) px = q8;  // the brighter light wins (laser over grid)
    }
  }
}

void Renderer::draw_floor_line(const CameraPose& pose, const Vec2& origin, const Vec2& dir, double t_min,
                               double t_max, bool lit_only, double width, double level, std::uint8_t* pixels) const {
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
  draw_stripe(cross_light::project(k, A + lo * B), cross_light::project(k, A + hi * B), width, level, pixels);
}

void Renderer::render(const CameraPose& pose, NormalStream* noise, GrayImage& image) {
  const int w = sensor_.camera.width, h = sensor_.camera.height;
  image.width = w;
  image.height = h;
  image.stride = w;
  image.pixels.assign(static_cast<std::size_t>(w) * static_cast<std::size_t>(h),
                      static_cast<std::uint8_t>(std::clamp(style_.floor_level + 0.5, 0.0, 255.0)));
  std::uint8_t* px = image.pixels.data();

  if (pose.p_w.z() > 0.0) {
    if (pattern_.kind == FloorPattern::Kind::kGrid) {
      // Lines through the floor footprint: the corner rays that reach the floor bound it; a corner above the
      // horizon widens it to kMaxRange (the lines are then clipped in the image).
      const cross_light::CameraIntrinsics& k = sensor_.camera;
      double x_lo = kInf, x_hi = -kInf, y_lo = kInf, y_hi = -kInf;
      const Vec2 corners[4] = {{-1.0, -1.0}, {k.width + 0.0, -1.0}, {-1.0, k.height + 0.0}, {k.width + 0.0, k.height + 0.0}};
      bool bounded = true;
      for (const Vec2& c : corners) {
        const Vec3 r_w = pose.C_cw * cross_light::pixel_ray(k, c);
        double t = 0.0;
        if (!cross_light::floor_cut(pose.p_w, r_w, t) || t > kMaxRange) {
          bounded = false;
          break;
        }
        const Vec3 X = pose.p_w + t * r_w;
        x_lo = std::min(x_lo, X.x());
        x_hi = std::max(x_hi, X.x());
        y_lo = std::min(y_lo, X.y());
        y_hi = std::max(y_hi, X.y());
      }
      if (!bounded) {
        x_lo = pose.p_w.x() - kMaxRange;
        x_hi = pose.p_w.x() + kMaxRange;
        y_lo = pose.p_w.y() - kMaxRange;
        y_hi = pose.p_w.y() + kMaxRange;
      }
      const double s = pattern_.spacing;
      for (auto i = static_cast<std::int64_t>(std::ceil(x_lo / s)); i <= static_cast<std::int64_t>(std::floor(x_hi / s)); ++i) {
        draw_floor_line(pose, Vec2(static_cast<double>(i) * s, pose.p_w.y()), Vec2::UnitY(), -kInf, kInf, false,
                        style_.grid_width_px, style_.grid_level, px);
      }
      for (auto j = static_cast<std::int64_t>(std::ceil(y_lo / s)); j <= static_cast<std::int64_t>(std::floor(y_hi / s)); ++j) {
        draw_floor_line(pose, Vec2(pose.p_w.x(), static_cast<double>(j) * s), Vec2::UnitX(), -kInf, kInf, false,
                        style_.grid_width_px, style_.grid_level, px);
      }
    } else {
      for (const cross_light::FloorSegment& seg : pattern_.segments) {
        draw_floor_line(pose, seg.origin, seg.dir, seg.s_min, seg.s_max, false, style_.grid_width_px,
                        style_.grid_level, px);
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
      draw_floor_line(pose, origin, dir, -kInf, kInf, true, style_.laser_width_px, style_.laser_level, px);
    }
  }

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
