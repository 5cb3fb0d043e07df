// The paper's "SLV only" method (docs/math.md §7): dead reckoning by chaining the SLV relative motion from an initial
// pose, with the absolute SLV height. Used by the slv_chain node; world ENU metres, body FLU.
#pragma once

#include <slvnav/samples.hpp>

namespace slvnav::cross_light {

class SlvChain {
 public:
  /// Sets the pose at the start of the chain (the truth plus the configured initial errors, set by the node).
  void initialize(const Mat3& C_bw, const Vec3& p_w) {
    C_bw_ = C_bw;
    p_w_ = p_w;
    initialized_ = true;
  }
  bool initialized() const { return initialized_; }

  /// One SLV epoch. With relative motion: C_bw(k) = C_bw(k-1) (R^b_{k,k-1})^T, P(k) = P(k-1) + C_bw(k-1) d^b and
  /// P_z(k) = the SLV height; returns true. Without (identity changed): holds the pose (paper step 5); false.
  bool step(const SlvMeasurement& m);

  const Mat3& C_bw() const { return C_bw_; }
  const Vec3& p_w() const { return p_w_; }

 private:
  Mat3 C_bw_ = Mat3::Identity();
  Vec3 p_w_ = Vec3::Zero();
  bool initialized_ = false;
};

}  // namespace slvnav::cross_light
