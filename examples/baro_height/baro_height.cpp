// Example third-party plugin library: a barometric altimeter simulated from a pose channel, and the measurement
// model that fuses it. Built against the installed SDK only (see CMakeLists.txt); the engine is not rebuilt.
//
//   baro_height        source: input "truth" (pose), output "height" (vector, dim 1): p_w.z + bias + white noise
//   baro_height_model  measurement model: accepts "vector" samples of dim 1; z = p_z(predicted) - h, H = dP_z
#include <slvnav/slvnav.hpp>

#include <random>

namespace {

using namespace slvnav;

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
const ParamSpec kBaroParams[] = {
    {"rate", ParamType::kReal, "hz", "10", 0.1, 1000, 0, nullptr, "output rate"},
    {"noise", ParamType::kReal, "m", "0.1", 0, 100, 0, nullptr, "white noise sigma"},
    {"bias", ParamType::kReal, "m", "0", -1000, 1000, 0, nullptr, "constant offset"},
};
const PortDecl kBaroIn[] = {{"truth", SampleKind::kPose}};
const PortDecl kBaroOut[] = {{"height", SampleKind::kVector}};

class BaroHeightModel final : public MeasurementModel {
 public:
  Status configure(const Params& p) override {
    sigma_ = p.real("sigma");
    return Status::ok();
  }
  bool linearize(const Sample& s, const NavState& x, Linearization& out, const char** reason) override {
    const auto& m = std::get<VectorMeasurement>(s);
    if (m.z.size() != 1) {
      *reason = "not_a_height";
      return false;
    }
    out.dim = 1;
    out.z[0] = x.p_w.z() - m.z[0];     // predicted minus measured
    out.H(0, err::kPos + 2) = 1.0;     // dP_z
    out.R(0, 0) = sigma_ > 0 ? sigma_ * sigma_ : m.R(0, 0);
    return true;
  }

 private:
  double sigma_ = 0.0;
};
const ParamSpec kModelParams[] = {
    {"sigma", ParamType::kReal, "m", "0", 0, 100, 0, nullptr, "noise sigma; 0 = the sample's own R"},
};
const PortDecl kModelIn[] = {{"height", SampleKind::kVector}};

}  // namespace

SLVNAV_PLUGIN_LIBRARY("slvnav_baro_height", "1.0.0",
                      slvnav::make_entry<BaroHeight>("baro_height", "barometric height simulated from a pose channel")
                          .with_params(kBaroParams).with_inputs(kBaroIn).with_outputs(kBaroOut),
                      slvnav::make_entry<BaroHeightModel>("baro_height_model", "height measurement model (dP_z)")
                          .with_params(kModelParams).with_inputs(kModelIn))
