// The defect matrix (issue 16 item 6): for each renderer defect at three strengths, plus the clean images, a 20 s
// flight shaped like the paper's (hover, a 1 m/s leg from 1.5 to 2 m, a 90 deg turn on the spot, a second leg) runs
// in-process through truth -> imu_simulator -> cross_light_renderer -> cross_light_detector -> cross_light_solver ->
// the Kalman filter with floor_pattern_pose (config/paper/images.yaml's kf_floor_images, blur 0.8 px and noise 4
// grey levels as there). Per case it prints the share of frames with an observation, the pixel error of the
// detector's p0, p1, p2 and O_o against ForwardModel's noise-free pixels at the frame's truth pose (median and 95th
// percentile over the observations, the truth line and node being the grid's nearest to what was detected), and the
// filter's RMSE of roll, pitch, heading and east, north, height.
//
//   ctest --test-dir build -L defect_matrix --verbose        (or build/tests/test_defect_matrix)
// Re-run after a detector change with other detector parameters or on some rows only:
//   SLVNAV_DEFECT_MATRIX_DETECTOR='canny_low: 30, hough_max_gap_px: 12' SLVNAV_DEFECT_MATRIX_ROWS='speckle|gaps'
//     build/tests/test_defect_matrix          (the two lines one command)
// Asserted: the clean row keeps the floor grid's accuracy on detector features; the defect rows are measured and
// printed, not asserted (the README's "Defect matrix" has the table).
#include <slvnav/engine/evaluation.hpp>
#include <slvnav/engine/graph.hpp>
#include <slvnav/engine/runner.hpp>
#include <slvnav/nav_math.hpp>
#include <slvnav_slv_geometry/forward_model.hpp>
#include <slvnav_slv_geometry/sensor.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

namespace slvnav::engine {
namespace {

struct Case {
  std::string defect;    ///< row group
  std::string strength;  ///< as printed
  std::string camera;    ///< extra renderer parameters (YAML flow mapping body)
  double yaw_deg = 0.0;  ///< heading offset of the whole flight (a laser line along a grid line at 45)
  double segment_length = 0.0;  ///< > 0: pattern `segments`, grid edges of this length from each node
};

std::vector<Case> cases() {
  std::vector<Case> c;
  c.push_back({"clean", "-", "", 0.0, 0.0});
  auto add = [&](const std::string& defect, const std::vector<std::pair<std::string, std::string>>& levels) {
    for (const auto& [label, yaml] : levels) c.push_back({defect, label, yaml, 0.0, 0.0});
  };
  add("gaps", {{"5 cm, 2/m", "gap_length_m: 0.05, gaps_per_m: 2"},
               {"10 cm, 2/m", "gap_length_m: 0.10, gaps_per_m: 2"},
               {"20 cm, 2/m", "gap_length_m: 0.20, gaps_per_m: 2"}});
  add("texture", {{"5 grey", "texture_sigma: 5, texture_length_m: 0.05"},
                  {"10 grey", "texture_sigma: 10, texture_length_m: 0.05"},
                  {"20 grey", "texture_sigma: 20, texture_length_m: 0.05"}});
  add("stains", {{"30 %", "stains_per_m2: 2, stain_radius_m: 0.1, stain_depth: 0.3"},
                 {"60 %", "stains_per_m2: 2, stain_radius_m: 0.1, stain_depth: 0.6"},
                 {"90 %", "stains_per_m2: 2, stain_radius_m: 0.1, stain_depth: 0.9"}});
  add("illumination", {{"v 0.3, g 0.1", "vignetting: 0.3, illumination_gradient: 0.1"},
                       {"v 0.6, g 0.3", "vignetting: 0.6, illumination_gradient: 0.3"},
                       {"v 1.0, g 0.6", "vignetting: 1.0, illumination_gradient: 0.6"}});
  add("motion blur", {{"5 ms", "exposure_s: 0.005, exposure_samples: 8"},
                      {"10 ms", "exposure_s: 0.010, exposure_samples: 8"},
                      {"20 ms", "exposure_s: 0.020, exposure_samples: 8"}});
  add("speckle", {{"C 0.2", "speckle_contrast: 0.2"}, {"C 0.5", "speckle_contrast: 0.5"},
                  {"C 0.8", "speckle_contrast: 0.8"}});
  for (double d : {20.0, 10.0, 0.0}) {
    char label[32];
    std::snprintf(label, sizeof label, "%.0f deg off", d);
    c.push_back({"laser along line", label, "", 45.0 + d, 0.0});
  }
  for (double len : {0.8, 0.6, 0.4}) {
    char label[32];
    std::snprintf(label, sizeof label, "%.0f cm edges", 100.0 * len);
    c.push_back({"segment ends", label, "", 0.0, len});
  }
  return c;
}

// [t, east, north, height, yaw] of the flight, yaw shifted by `yaw0`. The legs run 0.3-0.4 m off the grid lines:
// along a line the cross centre P0 would lie on it and the frames fail the h gate (the paper's legs, on lines x = 0,
// 12 and y = 0, 6, do that).
std::string waypoints(double yaw0) {
  const double w[][5] = {{0, 0, 0, 1.5, 0},  {2, 0, 0, 1.5, 0},  {4, 1, 0, 1.6, 0},    {10, 7, 0, 2.0, 0},
                         {12, 8, 0, 2.0, 0}, {14, 8, 0, 2.0, 90}, {16, 8, 1, 2.0, 90}, {20, 8, 4, 1.8, 90},
                         {22, 8, 5, 1.8, 90}};
  std::ostringstream s;
  s << "[";
  for (std::size_t i = 0; i < sizeof w / sizeof w[0]; ++i)
    s << (i ? ", " : "") << w[i][0] << ", " << w[i][1] + 0.3 << ", " << w[i][2] + 0.4 << ", " << w[i][3] << ", "
      << w[i][4] + yaw0;
  s << "]";
  return s.str();
}

// Grid edges from every node over the flight's area, each `len` long along +x and +y: corners, not crossings, with
// both segment ends in view.
std::string segments(double len) {
  std::ostringstream s;
  s << "[";
  bool first = true;
  for (int i = -3; i <= 11; ++i) {
    for (int j = -3; j <= 8; ++j) {
      s << (first ? "" : ", ") << i << ", " << j << ", " << i + len << ", " << j << ", " << i << ", " << j << ", "
        << i << ", " << j + len;
      first = false;
    }
  }
  s << "]";
  return s.str();
}

std::string config(const Case& c, const std::string& detector_extra) {
  const std::string pattern = c.segment_length > 0.0
                                  ? "pattern: segments, segments_m: " + segments(c.segment_length)
                                  : std::string("pattern: grid, grid_spacing_m: 1");
  std::ostringstream y;
  y << "schema_version: 1\nseed: 2019\nduration_s: 20\noutput: {rate_hz: 10}\n"
    << "definitions:\n"
    << "  earth: &earth {latitude_deg: 20, longitude_deg: 110, reference_height_m: 0, earth_rate: true, gravity: normal}\n"
    << "  sensor: &sensor {hfov_deg: 60, projector_exit_m: [0.2, 0, 0], plane_1: [0.70710678, -0.70710678, 0, "
       "-0.14142136], plane_2: [0.70710678, 0.70710678, 0, -0.14142136]}\n"
    << "scenario:\n"
    << "  truth: {type: paper_trajectory, params: {<<: *earth, rate_hz: 50, waypoints: " << waypoints(c.yaw_deg) << "}}\n"
    << "  imu: {type: imu_simulator, inputs: {truth: truth}}\n"
    << "  camera: {type: cross_light_renderer, inputs: {truth: truth}, params: {<<: *sensor, " << pattern
    << ", rate_hz: 10, timestamp_jitter_s: 0.005, blur_sigma_px: 0.8, noise_sigma: 4"
    << (c.camera.empty() ? "" : ", " + c.camera) << "}}\n"
    << "  detector: {type: cross_light_detector, inputs: {images: camera}, params: {<<: *sensor"
    << (detector_extra.empty() ? "" : ", " + detector_extra) << "}}\n"
    << "  slv_images: {type: cross_light_solver, inputs: {observations: detector}, params: *sensor}\n"
    << "reference: truth\n"
    << "methods:\n"
    << "  kf_floor_images:\n"
    << "    propagator: {type: ins_error_model, params: {<<: *earth}}\n"
    << "    imu: imu\n"
    << "    initial_state: {attitude_error_deg: [0.1, -0.1, 0.5], velocity_error_m_s: [0.05, -0.05, 0.0], "
       "position_error_m: [0.1, -0.1, 0.05]}\n"
    << "    filter: {type: kalman_filter}\n"
    << "    aiding:\n"
    << "      - channel: slv_images\n"
    << "        model: {type: floor_pattern_pose, params: {<<: *sensor, " << pattern << ", pixel_noise_px: 0.5}}\n";
  return y.str();
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto i = static_cast<std::size_t>(pos);
  const double f = pos - static_cast<double>(i);
  return i + 1 < v.size() ? v[i] * (1.0 - f) + v[i + 1] * f : v[i];
}

constexpr double kSettleSeconds = 5.0;  // navigation errors are scored from here on

struct Row {
  std::size_t frames = 0, observations = 0, scored = 0;
  std::size_t model_frames = 0;  ///< frames at which ForwardModel (the geometric simulator) has features
  std::vector<double> err[4];  ///< p0, p1, p2, O_o (px)
  std::array<double, kNumErrorChannels> rmse{};
};

int node_index(const RunPlan& plan, const std::string& name) {
  for (std::size_t i = 0; i < plan.nodes.size(); ++i)
    if (plan.nodes[i].name == name) return static_cast<int>(i);
  throw std::runtime_error("no node " + name);
}

// The floor point seen at pixel p (false when the ray misses the floor).
bool floor_point(const cross_light::SensorConfig& sensor, const cross_light::CameraPose& pose, const Vec2& p, Vec2& xy) {
  const Vec3 r_w = pose.C_cw * cross_light::pixel_ray(sensor.camera, p);
  if (!(r_w.z() < -1e-9)) return false;
  xy = (pose.p_w + (-pose.p_w.z() / r_w.z()) * r_w).head<2>();
  return true;
}

Row run_case(PluginRegistry& registry, const Case& c, const std::string& detector_extra) {
  const RunPlan plan = build_plan_from_text(config(c, detector_extra), "defect_matrix.yaml", registry);
  const ScenarioData data = run_scenario(plan, registry);
  const int cam = node_index(plan, "camera"), det = node_index(plan, "detector");
  const std::vector<PoseSample>& truth = data.stream(plan.reference).poses();
  Row row;
  row.frames = data.outputs[static_cast<std::size_t>(cam)][0].size();
  const auto& obs = data.outputs[static_cast<std::size_t>(det)][0].of<CrossLightObservation>();
  row.observations = obs.size();
  if (std::getenv("SLVNAV_DEFECT_MATRIX_VERBOSE") != nullptr) {
    // Why frames had no observation (the detector's counters) and the spans without one.
    for (const auto& [name, n] : data.reports[static_cast<std::size_t>(det)].counters) std::printf("  %s %lld\n", name.c_str(), static_cast<long long>(n));
    Timestamp last = 0;
    for (const CrossLightObservation& o : obs) {
      if (o.t - last > kNanosPerSecond / 5) std::printf("  no observation %.1f - %.1f s\n", to_seconds(last), to_seconds(o.t));
      last = o.t;
    }
  }

  // The renderer's own sensor and a grid of unit spacing: both patterns have their nodes on the integer grid and
  // their lines along x or y, so the truth line is the infinite axis line through the nearest node.
  const ScenarioNode& camera = plan.nodes[static_cast<std::size_t>(cam)];
  cross_light::SensorConfig sensor;
  if (Status st = cross_light::build_sensor(cross_light::sensor_settings_from_params(camera.params), sensor); !st)
    throw std::runtime_error(st.message());
  cross_light::apply_mounting_error(camera.params, sensor);
  const cross_light::ForwardModel model(sensor, cross_light::FloorPattern::grid(1.0));
  // What the geometry allows: the forward model's own selection and gates on the rendered pattern at every frame.
  cross_light::FloorPattern pattern;
  if (Status st = cross_light::floor_pattern_from_params(camera.params, pattern); !st) throw std::runtime_error(st.message());
  const cross_light::ForwardModel geometric(sensor, pattern);
  for (const GrayImage& img : data.outputs[static_cast<std::size_t>(cam)][0].of<GrayImage>()) {
    PoseSample body;
    cross_light::FrameFeatures f;
    if (interpolate_pose(truth, img.t, body) &&
        geometric.render(cross_light::camera_pose_from_body(sensor, body.C_bw, body.p_w), nullptr, f) ==
            cross_light::FrameReason::kOk)
      ++row.model_frames;
  }
  for (const CrossLightObservation& o : obs) {
    PoseSample body;
    if (!interpolate_pose(truth, o.t, body)) continue;
    const cross_light::CameraPose pose = cross_light::camera_pose_from_body(sensor, body.C_bw, body.p_w);
    Vec2 node_xy, a_xy, b_xy;
    if (!floor_point(sensor, pose, o.origin_px, node_xy) || !floor_point(sensor, pose, o.p1_px, a_xy) ||
        !floor_point(sensor, pose, o.p2_px, b_xy))
      continue;
    const Vec2 node(std::round(node_xy.x()), std::round(node_xy.y()));
    const Vec2 d = a_xy - b_xy;
    cross_light::FloorSegment line;
    line.origin = node;
    line.dir = std::abs(d.y()) > std::abs(d.x()) ? Vec2(Vec2::UnitY()) : Vec2(Vec2::UnitX());
    line.s_min = -1e9;
    line.s_max = 1e9;
    cross_light::FrameFeatures f;
    if (!model.features_on_line(pose, line, Vec3(node.x(), node.y(), 0.0), f)) continue;
    ++row.scored;
    row.err[0].push_back((o.p0_px - f.p0).norm());
    row.err[1].push_back((o.p1_px - f.p1).norm());
    row.err[2].push_back((o.p2_px - f.p2).norm());
    row.err[3].push_back((o.origin_px - f.o).norm());
  }
  const MethodResult result = run_method(plan, plan.methods[0], data, registry);
  // RMSE after the filter has settled from the initial error (attitude 0.1, -0.1, 0.5 deg, position 0.1 m): the
  // README's 0.018 deg / 5 mm are over 300 s, where the first seconds weigh little.
  const Evaluation ev = evaluate(result, data.stream(plan.reference));
  std::size_t n = 0;
  for (const ErrorSample& e : ev.series) {
    if (e.t < from_seconds(kSettleSeconds)) continue;
    ++n;
    for (std::size_t k = 0; k < kNumErrorChannels; ++k) row.rmse[k] += e.e[k] * e.e[k];
  }
  for (double& r : row.rmse) r = n ? std::sqrt(r / static_cast<double>(n)) : std::nan("");
  return row;
}

const char* env(const char* name) {
  const char* v = std::getenv(name);
  return v != nullptr ? v : "";
}

TEST(DefectMatrix, Table) {
  PluginRegistry registry;
  registry.add_search_path(std::string(SLVNAV_BINARY_DIR) + "/plugins");
  registry.load();
  const std::string detector_extra = env("SLVNAV_DEFECT_MATRIX_DETECTOR");
  const std::regex rows(*env("SLVNAV_DEFECT_MATRIX_ROWS") ? env("SLVNAV_DEFECT_MATRIX_ROWS") : ".*");
  std::printf("| defect | strength | frames with obs. (forward model) | p0 px med / p95 | p1 px med / p95 | p2 px med / p95 | "
              "O_o px med / p95 | roll, pitch, heading RMSE (deg) | east, north, height RMSE (mm) |\n"
              "|---|---|---|---|---|---|---|---|---|\n");
  for (const Case& c : cases()) {
    if (c.defect != "clean" && !std::regex_search(c.defect, rows)) continue;
    const Row r = run_case(registry, c, detector_extra);
    const double share = r.frames ? static_cast<double>(r.observations) / static_cast<double>(r.frames) : 0.0;
    std::printf("| %s | %s | %.0f %% (%.0f %%) |", c.defect.c_str(), c.strength.c_str(), 100.0 * share,
                r.frames ? 100.0 * static_cast<double>(r.model_frames) / static_cast<double>(r.frames) : 0.0);
    for (const auto& e : r.err) std::printf(" %.3f / %.2f |", percentile(e, 0.5), percentile(e, 0.95));
    std::printf(" %.3f, %.3f, %.3f | %.1f, %.1f, %.1f |\n", r.rmse[0], r.rmse[1], r.rmse[2], 1e3 * r.rmse[3],
                1e3 * r.rmse[4], 1e3 * r.rmse[5]);
    std::fflush(stdout);
    if (c.defect == "clean" && detector_extra.empty()) {
      // The clean images keep the floor grid's accuracy on detector features (README: 0.018 deg, 5 mm RMSE on the
      // paper's 300 s flight; this flight measures 0.014, 0.027, 0.005 deg and ~1 mm from 5 s on, 89 % of frames
      // observed, the rest failing the h gate where a crossing line passes through P0).
      EXPECT_GE(share, 0.85);
      EXPECT_EQ(r.scored, r.observations) << "an observation without a truth line and node";
      for (const auto& e : r.err) {
        EXPECT_LT(percentile(e, 0.5), 0.05);
        EXPECT_LT(percentile(e, 0.95), 0.12);
      }
      EXPECT_LT(r.rmse[0], 0.036);
      EXPECT_LT(r.rmse[1], 0.036);
      EXPECT_LT(r.rmse[2], 0.02);
      EXPECT_LT(std::hypot(r.rmse[3], r.rmse[4]), 0.006);
      EXPECT_LT(r.rmse[5], 0.006);
    }
  }
}

}  // namespace
}  // namespace slvnav::engine
