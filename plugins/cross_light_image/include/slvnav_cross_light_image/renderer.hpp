// The synthetic downward camera image of the cross-light sensor (paper Section 5 input, Figure 10(a)): a dark floor,
// the floor pattern's lines as thin mid-grey anti-aliased lines and the two laser lines (light plane / floor
// intersections, docs/math.md §1, §3) as brighter lines, optionally blurred and with Gaussian pixel noise.
//
// Called by the cross_light_renderer node once per frame (render()), and by tests and benchmarks directly. Uses
// the sensor geometry of slvnav_cross_light_core (the same SensorConfig and FloorPattern as cross_light_simulator,
// so rendered features coincide with ForwardModel's noise-free pixels). Pixel centres are integer coordinates, as
// in sensor.hpp. The drawing itself allocates nothing; the output image is resized once to width x height.
#pragma once

#include <slvnav/random.hpp>
#include <slvnav/samples.hpp>
#include <slvnav_slv_geometry/forward_model.hpp>


namespace slvnav::cross_light_image {

/// Grey levels (0-255) and widths of the drawing. Widths are full widths in px of the anti-aliased stripes.
struct RenderStyle {
  double floor_level = 25.0;   ///< background
  double grid_level = 110.0;   ///< floor pattern lines
  double laser_level = 235.0;  ///< laser lines (drawn over the grid: the brighter value wins)
  double grid_width_px = 2.5;
  double laser_width_px = 3.0;
  double blur_sigma_px = 0.0;   ///< Gaussian blur before the noise; 0 = none
  double noise_sigma = 0.0;     ///< Gaussian noise sigma in grey levels; 0 = none
};

/// Renders frames for one sensor and pattern. Not thread-safe (one instance per node); const geometry.
class Renderer {
 public:
  Renderer(const cross_light::SensorConfig& sensor, cross_light::FloorPattern pattern, const RenderStyle& style);

  /// Draws the view of a camera at `pose` into `image` (resized to the sensor's size, stride = width). `noise`
  /// supplies the pixel noise when style.noise_sigma > 0 (one normal draw per pixel, row-major, so the same seed
  /// gives the same bytes). A camera that does not look down at the floor sees only the floor level.
  void render(const cross_light::CameraPose& pose, NormalStream* noise, GrayImage& image);

  const cross_light::SensorConfig& sensor() const { return sensor_; }
  const cross_light::FloorPattern& pattern() const { return pattern_; }
  const RenderStyle& style() const { return style_; }

 private:
  // Draws the visible part of the floor line origin + t dir, t in [t_min, t_max] (m), as a stripe of `width` px.
  // `lit_only` clips to the half of the light planes in front of the projector exit.
  void draw_floor_line(const cross_light::CameraPose& pose, const Vec2& origin, const Vec2& dir, double t_min,
                       double t_max, bool lit_only, double width, double level, std::uint8_t* pixels) const;
  // Anti-aliased stripe between image points a and b (box-filtered coverage of a stripe of full width `width`).
  void draw_stripe(const Vec2& a, const Vec2& b, double width, double level, std::uint8_t* pixels) const;

  cross_light::SensorConfig sensor_;
  cross_light::FloorPattern pattern_;
  RenderStyle style_;
};

}  // namespace slvnav::cross_light_image
