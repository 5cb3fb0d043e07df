// The synthetic downward camera image of the cross-light sensor (paper Section 5 input, Figure 10(a)): a dark floor,
// the floor pattern's lines as thin mid-grey anti-aliased lines and the two laser lines (light plane / floor
// intersections, docs/math.md §1, §3) as brighter lines, optionally blurred and with Gaussian pixel noise, and
// optionally with the defects of a real floor and camera (RenderDefects, all off by default: then the bytes are
// those of the plain drawing).
//
// Image formation, per pixel (u, v) looking at the floor point x (world m), averaged over the exposure's sub-poses:
//   F(x)      = floor_level + texture(x)                       floor albedo in grey levels (value noise, fixed to
//                                                              the floor)
//   grid      = F + g (grid_level - F)                         g = coverage of the pattern lines (minus their gaps)
//   laser     = F + l (laser_level - F) k                      l = laser coverage, k = speckle factor of the pixel
//   scene     = S(x) max(grid, laser)                          S = product of the stains' darkening, in [0, 1]
//   image     = round(mean over sub-poses of scene * I(u, v))  I = vignetting and gradient, then blur and noise
//
// Called by the cross_light_renderer node once per frame (render()), and by tests and benchmarks directly. Uses
// the sensor geometry of slvnav_cross_light_core (the same SensorConfig and FloorPattern as cross_light_simulator,
// so rendered features coincide with ForwardModel's noise-free pixels). Pixel centres are integer coordinates, as
// in sensor.hpp. The drawing itself allocates nothing; the output image is resized once to width x height.
#pragma once

#include <slvnav/random.hpp>
#include <slvnav/samples.hpp>
#include <slvnav_slv_geometry/forward_model.hpp>

#include <cstdint>
#include <vector>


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

/// The defects of a real floor and camera (issue 16 item 3). Zero = off; every default is off.
struct RenderDefects {
  // Broken pattern lines: along each pattern line one gap of gap_length_m per 1 / gaps_per_m of line, its start
  // uniform in that cell; fixed to the floor (hashed from the seed, the line's identity and the cell).
  double gap_length_m = 0.0;
  double gaps_per_m = 0.0;
  // Floor texture: a smooth random albedo field fixed to the floor, RMS texture_sigma grey levels, value noise on a
  // lattice of texture_length_m (uncorrelated beyond that distance).
  double texture_sigma = 0.0;
  double texture_length_m = 0.1;
  // Stains: one per cell of 1 / stains_per_m2 m^2, centre uniform in the cell, darkening the reflectance by
  // stain_depth (0-1) at the centre with the profile (1 - (r / stain_radius_m)^2)^2.
  double stains_per_m2 = 0.0;
  double stain_radius_m = 0.1;
  double stain_depth = 0.0;
  // Illumination: I = (1 - vignetting + vignetting cos^4 theta) (1 + gradient (u - (w-1)/2) / (w-1)); theta the
  // pixel ray's angle from the optical axis, gradient the relative brightness change from left to right edge.
  double vignetting = 0.0;
  double gradient = 0.0;
  // Laser speckle: per pixel a log-normal factor k of mean 1 and standard deviation speckle_contrast on the laser
  // light (one normal draw per pixel that laser light reaches, row-major, from the speckle stream).
  double speckle_contrast = 0.0;

  bool floor_field() const { return texture_sigma > 0.0 || (stains_per_m2 > 0.0 && stain_depth > 0.0); }
  bool illumination() const { return vignetting > 0.0 || gradient != 0.0; }
  bool gaps() const { return gaps_per_m > 0.0 && gap_length_m > 0.0; }
};

/// Seeds of the floor-fixed defects (gaps, texture, stains), each from stream_seed(run seed, its name) so that
/// switching one on moves nothing else: "broken_segments", "floor_texture", "floor_stains".
struct FloorSeeds {
  std::uint64_t gaps = 0, texture = 0, stains = 0;
  static FloorSeeds from_run_seed(std::uint64_t seed);
};

/// A gap of a pattern line, in the line's own coordinate s (m): x_w for family 1 (y_w = j s), y_w for family 0
/// (x_w = i s), the segment parameter for family 2 (segments_m list index).
struct LineGap {
  double s_begin = 0.0, s_end = 0.0;
};

/// Renders frames for one sensor and pattern. Not thread-safe (one instance per node); const geometry.
class Renderer {
 public:
  Renderer(const cross_light::SensorConfig& sensor, cross_light::FloorPattern pattern, const RenderStyle& style,
           const RenderDefects& defects = RenderDefects());

  /// The floor-fixed defects' seeds (the node calls it from start() with FloorSeeds::from_run_seed(seed)).
  void set_floor_seeds(const FloorSeeds& seeds) { seeds_ = seeds; }

  /// Draws the view of a camera at `pose` into `image` (resized to the sensor's size, stride = width). `noise`
  /// supplies the pixel noise when style.noise_sigma > 0 (one normal draw per pixel, row-major, so the same seed
  /// gives the same bytes). A camera that does not look down at the floor sees only the floor level.
  void render(const cross_light::CameraPose& pose, NormalStream* noise, GrayImage& image);

  /// Motion blur: the mean of sub-renders at the `count` camera poses of one exposure (the node spreads them
  /// evenly over the exposure time), then the illumination, the blur and the noise as above. `speckle` supplies
  /// the speckle draws when defects.speckle_contrast > 0 (one per pixel any sub-pose's laser light reaches,
  /// row-major, one pattern for the whole exposure).
  void render(const cross_light::CameraPose* poses, std::size_t count, NormalStream* noise, NormalStream* speckle,
              GrayImage& image);

  /// The gaps of pattern line (family, line) that overlap [s_lo, s_hi], in order of s_begin (empty without gaps).
  void line_gaps(int family, std::int64_t line, double s_lo, double s_hi, std::vector<LineGap>& out) const;
  /// The floor albedo F(x) and the stain factor S(x) at floor point xy (world m): the floor-fixed fields.
  double floor_albedo(const Vec2& xy) const;
  double stain_factor(const Vec2& xy) const;
  /// The stain centres (world m) whose disc may reach the box [x_lo, x_hi] x [y_lo, y_hi], and the factor S of
  /// those at xy: stain_factor(xy) is these two on the box of xy itself.
  void stains_near(double x_lo, double x_hi, double y_lo, double y_hi, std::vector<Vec2>& out) const;
  double stain_factor(const Vec2& xy, const std::vector<Vec2>& stains) const;
  /// The illumination factor I(u, v) of the pixel.
  double illumination(double u, double v) const;

  const cross_light::SensorConfig& sensor() const { return sensor_; }
  const cross_light::FloorPattern& pattern() const { return pattern_; }
  const RenderStyle& style() const { return style_; }
  const RenderDefects& defects() const { return defects_; }

 private:
  // Which line a drawn floor line is, for its gaps: family and index as LineGap, s = t + s_offset; family < 0 for
  // the laser lines (no gaps).
  struct LineKey {
    int family = -1;
    std::int64_t line = 0;
    double s_offset = 0.0;
  };
  // Where a stripe goes: the coverage buffer (kept as the maximum; the image is composed from it afterwards), or,
  // when no defect needs the coverage (one pose, no floor field, speckle or illumination), straight into the image
  // as round(floor + c (level - floor)), the brighter value winning: the same bytes, without the buffers' passes.
  struct Layer {
    double* coverage = nullptr;
    std::uint8_t* pixels = nullptr;
    double level = 0.0;
  };
  // Draws the visible part of the floor line origin + t dir, t in [t_min, t_max] (m), as a stripe of `width` px,
  // less its gaps. `lit_only` clips to the half of the light planes in front of the projector exit.
  void draw_floor_line(const cross_light::CameraPose& pose, const Vec2& origin, const Vec2& dir, double t_min,
                       double t_max, bool lit_only, double width, const LineKey& key, const Layer& layer);
  // Anti-aliased stripe between image points a and b: box-filtered coverage of a stripe of full width `width`.
  void draw_stripe(const Vec2& a, const Vec2& b, double width, const Layer& layer) const;
  // The box of the floor the camera sees (false when a corner ray misses the floor within kMaxRange).
  bool floor_footprint(const cross_light::CameraPose& pose, double& x_lo, double& x_hi, double& y_lo,
                       double& y_hi) const;
  // S(x) of every pixel into stain_, from the stains reaching the floor box seen.
  void draw_stains(const cross_light::CameraPose& pose, double x_lo, double x_hi, double y_lo, double y_hi);
  // The pattern lines and the laser lines of one camera pose.
  void draw_lines(const cross_light::CameraPose& pose, const Layer& grid, const Layer& laser);
  // The image through the coverage buffers (any defect but the gaps); `speckle` nullptr: none.
  void compose(const cross_light::CameraPose* poses, std::size_t count, NormalStream* speckle, GrayImage& image);

  cross_light::SensorConfig sensor_;
  cross_light::FloorPattern pattern_;
  RenderStyle style_;
  RenderDefects defects_;
  FloorSeeds seeds_;
  // Per-frame work buffers (w x h), kept between frames so a frame allocates nothing after the first.
  std::vector<double> grid_, laser_, scene_, speckle_;
  std::vector<double> illumination_;  ///< I(u, v), computed once when an illumination defect is on
  std::vector<Vec2> stains_;
  std::vector<double> stain_;
  std::vector<LineGap> gaps_;
};

}  // namespace slvnav::cross_light_image
