// Example third-party plugin types: a barometric altimeter simulated from a pose channel, and the measurement model
// that fuses it. Built against the installed SDK only (see CMakeLists.txt); the engine is not rebuilt. The plugin
// library (baro_height.cpp) registers them; the unit test (test_baro_height.cpp) drives them with the SDK test kit.
//
//   baro_height        source: input "truth" (pose), output "height" (vector, dim 1): p_w.z + bias + white noise, m
//   baro_height_model  measurement model: accepts "vector" samples of dim 1; z = p_z(predicted) - h, H = dP_z
//
// Every parameter is declared below and checked by the engine before configure(): the classes only read them.
#pragma once

#include <slvnav/slvnav.hpp>

#include <random>

namespace baro {

using namespace slvnav;

inline constexpr ParamSpec kBaroParams[] = {
    {"rate", ParamType::kReal, "hz", "10", 0.1, 1000, 0, nullptr, "output rate"},
    {"noise", ParamType::kReal, "m", "0.1", 0, 100, 0, nullptr, "white noise sigma (R = noise^2 must be > 0)",
     kMinExclusive},
    {"bias", ParamType::kReal, "m", "0", -1000, 1000, 0, nullptr, "constant offset"},
};
inline constexpr PortDecl kBaroIn[] = {{"truth", SampleKind::kPose}};
inline constexpr PortDecl kBaroOut[] = {{"height", SampleKind::kVector}};

class BaroHeight final : public MeasurementSource {
 public:
  Status configure(const Params& p) override {
    period_ = from_seconds(1.0 / p.real("rate"));
    sigma_ = p.real("noise");
    bias_ = p.real("bias");
    return Status::ok();
  }
  Status start(const RunContext& c) override {
    rng_.seed(c.seed);
    next_ = 0;
    return Status::ok();
  }
  Status consume(int, const Sample& s, Emitter& out) override {
    const auto& pose = std::get<PoseSample>(s);
    if (pose.t < next_) return Status::ok();
    next_ = pose.t + period_;
    VectorMeasurement m;
    m.t = pose.t;
    m.z.resize(1);
    m.z[0] = pose.p_w.z() + bias_ + sigma_ * normal_(rng_);
    m.R.resize(1, 1);
    m.R(0, 0) = sigma_ * sigma_;
    out.emit(0, m);
    return Status::ok();
  }

 private:
  Timestamp period_ = 0, next_ = 0;
  double sigma_ = 0.1, bias_ = 0.0;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_;
};

inline constexpr ParamSpec kModelParams[] = {
    {"sigma", ParamType::kReal, "m", "0", 0, 100, 0, nullptr, "noise sigma; 0 = the sample's own R"},
};
inline constexpr PortDecl kModelIn[] = {{"height", SampleKind::kVector}};

class BaroHeightModel final : public MeasurementModel {
 public:
  Status configure(const Params& p) override {
    sigma_ = p.real("sigma");
    return Status::ok();
  }
  Outcome linearize(const Sample& s, const NavState& x, Linearization& out) override {
    const auto& m = std::get<VectorMeasurement>(s);
    if (m.z.size() != 1) return Outcome::kWrongSample;  // not a height
    out.dim = 1;
    out.z[0] = x.p_w.z() - m.z[0];     // predicted minus measured
    out.H(0, err::kPos + 2) = 1.0;     // dP_z
    out.R(0, 0) = sigma_ > 0 ? sigma_ * sigma_ : m.R(0, 0);
    static constexpr const char* kUnits[] = {"m"};  // for summary.json's nominal noise
    out.row_units = kUnits;
    return Outcome::kOk;
  }

 private:
  double sigma_ = 0.0;
};

}  // namespace baro
