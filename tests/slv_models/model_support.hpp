// Test support for the sensor-derived SLV models: render a frame at a true body pose with the cross-light forward
// model, track it and solve it with the real solver (optionally with pixel noise). Model Params come from the SDK
// test kit (slvnav/testing.hpp).
#pragma once

#include <slvnav_slv_geometry/feature_track.hpp>
#include <slvnav_slv_geometry/forward_model.hpp>
#include <slvnav_slv_geometry/solver.hpp>

#include <slvnav/testing.hpp>

#include <random>

namespace slvnav::slv_models::test {

/// Frames of a true body pose as cross_light_simulator makes them: the forward model's features plus pixel noise,
/// the track from the noisy pixels by the shared image tracker (feature_track.hpp), and the real solver. The
/// observation carries pixels and the track only; the truth of the frame (line, node, X_o sign) is in the
/// FrameFeatures, for the test alone.
struct FrameRenderer {
  cross_light::SensorConfig sensor;
  cross_light::ForwardModel forward;
  cross_light::CrossLightSolver solver;
  cross_light::FeatureTracker tracker;
  FrameRenderer()
      : sensor(make_sensor()), forward(sensor, cross_light::FloorPattern::grid(1.0)), solver(sensor) {}
  static cross_light::SensorConfig make_sensor() {
    cross_light::SensorConfig s;
    (void)cross_light::build_sensor(cross_light::sensor_a_settings(), s);
    return s;
  }
  /// Observation of the body pose (noise-free pixels plus uniform noise of half-width `a` px). `keep`: prefer the
  /// segment and node that continue the image track while they pass the gates (the simulator's keep_segment).
  bool observe(const Mat3& C_bw, const Vec3& p_w, Timestamp t, double a, std::mt19937& rng,
               CrossLightObservation& obs, cross_light::FrameFeatures* features = nullptr, bool keep = false) {
    cross_light::FrameFeatures f;
    if (forward.render(cross_light::camera_pose_from_body(sensor, C_bw, p_w), keep ? &tracker : nullptr, f) !=
        cross_light::FrameReason::kOk) {
      tracker.miss();
      return false;
    }
    std::uniform_real_distribution<double> u(-a, a);
    obs = CrossLightObservation{};
    obs.t = t;
    obs.p0_px = f.p0 + Vec2(u(rng), u(rng));
    obs.p1_px = f.p1 + Vec2(u(rng), u(rng));
    obs.p2_px = f.p2 + Vec2(u(rng), u(rng));
    obs.origin_px = f.o + Vec2(u(rng), u(rng));
    cross_light::FrameFeatures seen = f;  // the track from the pixels the camera delivers
    seen.p1 = obs.p1_px;
    seen.p2 = obs.p2_px;
    seen.o = obs.origin_px;
    obs.track = tracker.accept(seen.track_candidate());
    if (features != nullptr) *features = f;
    return true;
  }
  /// Solved measurement of the body pose, through a solver that remembers the previous frame.
  bool measure(const Mat3& C_bw, const Vec3& p_w, Timestamp t, double a, std::mt19937& rng, SlvMeasurement& m,
               cross_light::FrameFeatures* features = nullptr, bool keep = false) {
    CrossLightObservation obs;
    if (!observe(C_bw, p_w, t, a, rng, obs, features, keep)) return false;
    return solver.process(obs, m) == cross_light::SolveReason::kOk;
  }
  /// Forgets the previous frame and the track (the next frame starts afresh).
  void reset() {
    solver.reset();
    tracker.reset();
  }
};

/// State x with the error state dx applied the way the propagator's estimate carries it (docs/math.md §4):
/// C_bw_est = Exp(phi) C_bw, p_est = p + dP.
inline NavState with_error(const NavState& x, const Vec3& phi, const Vec3& dP) {
  NavState y = x;
  y.C_bw = so3_exp(phi) * x.C_bw;
  y.p_w = x.p_w + dP;
  return y;
}

}  // namespace slvnav::slv_models::test
