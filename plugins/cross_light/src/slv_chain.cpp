// "SLV only" chaining (docs/math.md §7).
#include <slvnav_cross_light/slv_chain.hpp>

namespace slvnav::cross_light {

bool SlvChain::step(const SlvMeasurement& m) {
  if (!m.has_relative) return false;
  const Mat3 C_prev = C_bw_;
  // Re-orthonormalise every step: thousands of products of measured rotations would otherwise drift off SO(3).
  C_bw_ = orthonormalize(C_prev * m.R_rel_b.transpose());
  p_w_ += C_prev * m.d_b;
  p_w_.z() = m.height;  // the floor is z_w = 0, so the SLV height is the absolute world height
  return true;
}

}  // namespace slvnav::cross_light
