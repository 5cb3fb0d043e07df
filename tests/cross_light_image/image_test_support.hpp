// Helpers of the cross_light_image tests: the default sensor and renderer/detector, random poses over the grid, and
// the noise-free features of the forward model (plugins/cross_light) for the segment and node a detection chose.
#pragma once

#include <slvnav/random.hpp>
#include <slvnav_slv_geometry/forward_model.hpp>
#include <slvnav_cross_light_image/detector.hpp>
#include <slvnav_cross_light_image/renderer.hpp>

#include <cmath>
#include <string>

namespace slvnav::cross_light_image::test {

inline cross_light::SensorConfig sensor_a() {
  cross_light::SensorConfig s;
  const Status st = cross_light::build_sensor(cross_light::sensor_a_settings(), s);
  if (!st) throw std::logic_error(st.message());
  return s;
}

/// A body pose at height H with random yaw, roll/pitch within +-tilt_deg, anywhere in a grid cell.
struct BodyPose {
  Mat3 C_bw = Mat3::Identity();
  Vec3 p_w = Vec3::Zero();
};
inline BodyPose random_pose(Xoshiro256& rng, double H, double tilt_deg) {
  BodyPose b;
  const double roll = rng.uniform_symmetric(tilt_deg * kDegToRad);
  const double pitch = rng.uniform_symmetric(tilt_deg * kDegToRad);
  const double yaw = rng.uniform_symmetric(kPi);
  b.C_bw = dcm_from_euler(roll, pitch, yaw);
  b.p_w = Vec3(rng.uniform01() * 1.0, rng.uniform01() * 1.0, H);
  return b;
}

/// The floor point seen at pixel p from camera pose `pose` (false if the ray misses the floor).
inline bool floor_point_of_pixel(const cross_light::SensorConfig& sensor, const cross_light::CameraPose& pose,
                                 const Vec2& p, Vec2& xy) {
  const Vec3 r_w = pose.C_cw * cross_light::pixel_ray(sensor.camera, p);
  if (!(r_w.z() < -1e-9)) return false;
  const Vec3 X = pose.p_w + (-pose.p_w.z() / r_w.z()) * r_w;
  xy = X.head<2>();
  return true;
}

/// Truth features for the grid line and node the detection chose, identified from the truth pose: the node pixel
/// back-projected to the floor gives the nearest grid node, the segment's image direction the family. `node_miss`
/// is the metric distance of the back-projected node pixel from that grid node (a wrong association is >> 0).
inline bool truth_for_detection(const cross_light::ForwardModel& model, const cross_light::CameraPose& pose,
                                const Detection& d, const std::vector<DetectedLine>& lines,
                                cross_light::FrameFeatures& f, double& node_miss) {
  const cross_light::SensorConfig& sensor = model.sensor();
  const double s = model.pattern().spacing;
  Vec2 node_xy, a_xy, b_xy;
  const DetectedLine& seg = lines[static_cast<std::size_t>(d.segment_line)];
  if (!floor_point_of_pixel(sensor, pose, d.origin, node_xy) ||
      !floor_point_of_pixel(sensor, pose, d.origin + 50.0 * seg.dir, a_xy) ||
      !floor_point_of_pixel(sensor, pose, d.origin - 50.0 * seg.dir, b_xy)) {
    return false;
  }
  const Vec2 node_grid(std::round(node_xy.x() / s) * s, std::round(node_xy.y() / s) * s);
  node_miss = (node_xy - node_grid).norm();
  const Vec2 dir_w = (a_xy - b_xy).normalized();
  cross_light::FloorSegment line;
  line.origin = node_grid;
  line.dir = std::abs(dir_w.y()) > std::abs(dir_w.x()) ? Vec2(Vec2::UnitY()) : Vec2(Vec2::UnitX());
  line.s_min = -1e9;
  line.s_max = 1e9;
  return model.features_on_line(pose, line, Vec3(node_grid.x(), node_grid.y(), 0.0), f);
}

}  // namespace slvnav::cross_light_image::test
