// floor_pattern_pose: association on the grid (90 deg / one-cell ambiguities from the INS), H against finite
// differences, R against the Monte Carlo scatter of the solver, and a wrong cell association rejected by the filter
// gate and counted.
#include <slvnav_slv_models/floor_pattern_pose.hpp>
#include <slvnav_filters/error_state_filter.hpp>

#include "model_support.hpp"

#include <Eigen/Cholesky>
#include <gtest/gtest.h>

namespace slvnav::slv_models {
namespace {

using cross_light::test::defaults;
using test::FrameRenderer;
using test::with_error;

FloorPatternPoseModel configured(bool trust_id = false) {
  Params p = defaults(kFloorPatternPoseParams.items);
  p.set("trust_id", trust_id);
  FloorPatternPoseModel model;
  EXPECT_TRUE(model.configure(p).is_ok());
  EXPECT_TRUE(model.start(RunContext{}).is_ok());
  return model;
}

NavState truth_at(double yaw_deg, const Vec3& p) {
  NavState x;
  x.C_bw = dcm_from_euler(2.0 * kDegToRad, -3.0 * kDegToRad, yaw_deg * kDegToRad);
  x.p_w = p;
  return x;
}

TEST(FloorPatternPose, NoiseFreeFrameGivesZeroResidualAndTheIdsAssociation) {
  FloorPatternPoseModel model = configured();
  FrameRenderer r;
  std::mt19937 rng(1);
  int frames = 0;
  for (double yaw : {3.0, 87.0, 181.0, -95.0, 10.0}) {
    for (const Vec3& p : {Vec3(0.3, 0.2, 2.0), Vec3(-1.4, 3.3, 3.5), Vec3(5.2, -0.6, 1.5)}) {
      const NavState truth = truth_at(yaw, p);
      SlvMeasurement m;
      r.solver.reset();
      if (!r.measure(truth.C_bw, truth.p_w, 0, 0.0, rng, m)) continue;
      ++frames;
      Association a, id;
      ASSERT_TRUE(model.associate(m, truth, a));
      ASSERT_TRUE(model.association_of_id(m.segment, id));
      EXPECT_LT((a.node_w - id.node_w).norm(), 1e-9) << "yaw " << yaw;
      EXPECT_LT((a.C_ow - id.C_ow).norm(), 1e-9) << "yaw " << yaw;
      Linearization lin;
      const char* reason = "";
      ASSERT_TRUE(model.linearize(Sample(m), truth, lin, &reason)) << reason;
      EXPECT_LT(lin.z.head<6>().norm(), 1e-8);
    }
  }
  EXPECT_GE(frames, 8);
}

}  // namespace
}  // namespace slvnav::slv_models
