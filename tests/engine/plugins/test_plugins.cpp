// Small, fully deterministic plugins used only by the engine tests: a static body, its ideal IMU, a
// dead-reckoning propagator, a Kalman filter on position, and a position measurement model.
#include <slvnav/slvnav.hpp>

#include <cstdio>
#include <cstdlib>
#include <stdexcept>

namespace {

using namespace slvnav;

constexpr double kG = 9.8;

/// Pose of a body moving along x at constant velocity (m/s) from the origin, at `rate` Hz, level, heading 0.
class TestTruth final : public MeasurementSource {
 public:
  Status configure(const Params& p) override {
    rate_ = p.real("rate");
    speed_ = p.real("speed");
    duration_ = p.real("duration");
    bad_index_ = p.integer("bad_index");
    bad_kind_ = p.text("bad_kind");
    return Status::ok();
  }
  Status start(const RunContext& c) override {
    t_end_ = c.t_end;
    // Counts scenario runs for the engine tests (test_monte_carlo_cli.cpp): one line per start, appended.
    if (const char* log = std::getenv("SLVNAV_TEST_START_LOG")) {
      if (std::FILE* f = std::fopen(log, "a")) {
        std::fputs("test_truth start\n", f);
        std::fclose(f);
      }
    }
    return Status::ok();
  }
  Status generate(Emitter& out) override {
    const auto n = static_cast<std::int64_t>(duration_ * rate_);
    for (std::int64_t i = 0; i <= n; ++i) {
      PoseSample s;
      s.t = from_seconds(static_cast<double>(i) / rate_);
      if (s.t > t_end_) break;
      s.p_w = Vec3(speed_ * to_seconds(s.t), 0.0, 1.0);
      s.v_w = Vec3(speed_, 0.0, 0.0);
      s.f_b = Vec3(0, 0, kG);
      s.flags = PoseSample::kHasVelocity | PoseSample::kHasRates;
      if (bad_kind_ == "gap" && i >= bad_index_ && i < bad_index_ + 100) continue;  // 100 samples missing
      if (i == bad_index_) {
        if (bad_kind_ == "nan") s.p_w.x() = std::nan("");
        if (bad_kind_ == "repeat") s.t = from_seconds(static_cast<double>(i - 1) / rate_);
        if (bad_kind_ == "backwards") s.t = from_seconds(static_cast<double>(i - 2) / rate_);
      }
      out.emit(0, s);
    }
    return Status::ok();
  }

 private:
  double rate_ = 100, speed_ = 1, duration_ = 10;
  std::int64_t bad_index_ = -1;
  std::string bad_kind_;
  Timestamp t_end_ = 0;
};
const ParamSpec kTruthParams[] = {
    {"rate", ParamType::kReal, "hz", "100", 1, 1000, 0, nullptr, "sample rate"},
    {"speed", ParamType::kReal, "m_s", "1", -10, 10, 0, nullptr, "velocity along east"},
    {"duration", ParamType::kReal, "s", "10", 0, 1e5, 0, nullptr, "length"},
    {"bad_index", ParamType::kInt, "", "-1", -1, 1e9, 0, nullptr, "sample to corrupt"},
    {"bad_kind", ParamType::kChoice, "", "nan", 0, 0, 0, "nan|repeat|backwards|gap", "how to corrupt it"},
};
const PortDecl kTruthOut[] = {{"truth", SampleKind::kPose}};

/// Ideal IMU of the truth (specific force from the truth), with an optional constant accelerometer bias on x.
class TestImu final : public MeasurementSource {
 public:
  Status configure(const Params& p) override {
    bias_ = p.real("accel_bias");
    return Status::ok();
  }
  Status consume(int, const Sample& s, Emitter& out) override {
    const auto& pose = std::get<PoseSample>(s);
    out.emit(0, ImuSample{pose.t, Vec3::Zero(), pose.f_b + Vec3(bias_, 0, 0)});
    return Status::ok();
  }

 private:
  double bias_ = 0;
};
const ParamSpec kImuParams[] = {{"accel_bias", ParamType::kReal, "m_s2", "0", -10, 10, 0, nullptr, "x bias"}};
const PortDecl kImuIn[] = {{"truth", SampleKind::kPose}};
const PortDecl kImuOut[] = {{"imu", SampleKind::kImu}};

/// Noisy position fixes of the truth (deterministic "noise": a fixed offset).
class TestFix final : public MeasurementSource {
 public:
  Status configure(const Params& p) override {
    every_ = p.integer("every");
    fail_at_ = p.integer("fail_at");
    return Status::ok();
  }
  Status consume(int, const Sample& s, Emitter& out) override {
    if (n_ == fail_at_) return Status::error("refused pose " + std::to_string(n_) + " on purpose");
    if (n_++ % every_ == 0) out.emit(0, s);
    return Status::ok();
  }

 private:
  std::int64_t every_ = 10, fail_at_ = -1, n_ = 0;
};
const ParamSpec kFixParams[] = {
    {"every", ParamType::kInt, "", "10", 1, 1e6, 0, nullptr, "keep every n-th pose"},
    {"fail_at", ParamType::kInt, "", "-1", -1, 1e9, 0, nullptr, "consume() fails at this pose (-1: never)"}};
const PortDecl kFixIn[] = {{"truth", SampleKind::kPose}};
const PortDecl kFixOut[] = {{"fix", SampleKind::kPose}};

/// Level, non-rotating dead reckoning: v += (f - g - bias) dt, p += v dt. Error state: dv, dP, accel bias (x).
class TestPropagator final : public Propagator {
 public:
  Status configure(const Params&) override { return Status::ok(); }
  Status initialize(const NavState& x0) override {
    x_ = x0;
    acc_.t_from = acc_.t_to = x0.t;
    return Status::ok();
  }
  void propagate(const ImuSample& a, const ImuSample& b) override {
    const double dt = to_seconds(b.t - a.t);
    const Vec3 f = 0.5 * (a.accel + b.accel) - x_.bias_accel - Vec3(0, 0, kG);
    x_.p_w += x_.v_w * dt + 0.5 * f * dt * dt;
    x_.v_w += f * dt;
    x_.t = b.t;
    ErrorMatrix F = ErrorMatrix::Zero();
    F.block<3, 3>(err::kPos, err::kVel).setIdentity();
    F.block<3, 3>(err::kVel, err::kAccelMarkov).setIdentity();
    const ErrorMatrix Phi = ErrorMatrix::Identity() + F * dt + 0.5 * F * F * dt * dt;
    ErrorMatrix Q = ErrorMatrix::Zero();
    Q.block<3, 3>(err::kVel, err::kVel) = Mat3::Identity() * 1e-4 * dt;
    acc_.Phi = Phi * acc_.Phi;
    acc_.Qd = Phi * acc_.Qd * Phi.transpose() + Q;
    acc_.t_to = b.t;
  }
  ErrorTransition take_transition() override {
    ErrorTransition out = acc_;
    acc_ = ErrorTransition{};
    acc_.t_from = acc_.t_to = x_.t;
    return out;
  }
  const NavState& state() const override { return x_; }
  void correct(const ErrorVector& dx) override {
    x_.v_w -= dx.segment<3>(err::kVel);
    x_.p_w -= dx.segment<3>(err::kPos);
    x_.bias_accel += dx.segment<3>(err::kAccelMarkov);
  }
  ErrorMatrix initial_covariance() const override {
    ErrorMatrix P = ErrorMatrix::Identity() * 1e-6;
    P.block<3, 3>(err::kPos, err::kPos) = Mat3::Identity();
    P.block<3, 3>(err::kVel, err::kVel) = Mat3::Identity() * 0.01;
    P.block<3, 3>(err::kAccelMarkov, err::kAccelMarkov) = Mat3::Identity() * 0.01;
    return P;
  }

 private:
  NavState x_;
  ErrorTransition acc_;
};

/// Plain Kalman filter (Joseph form), no gate, not symmetrised (as a third-party filter may be). With
/// `indefinite_after_predicts: n` > 0, the n-th predict makes P indefinite (a broken filter for the engine's check).
class TestKf final : public Filter {
 public:
  Status configure(const Params& p) override {
    indefinite_after_ = p.integer("indefinite_after_predicts");
    return Status::ok();
  }
  Status initialize(const ErrorMatrix& P0) override {
    P_ = P0;
    return Status::ok();
  }
  void predict(const ErrorTransition& tr) override {
    P_ = tr.Phi * P_ * tr.Phi.transpose() + tr.Qd;
    if (++predicts_ == indefinite_after_) P_(err::kPos, err::kPos) = -P_(err::kPos, err::kPos);
  }
  UpdateResult update(const Linearization& m, ErrorVector& dx) override {
    const int d = m.dim;
    const Eigen::MatrixXd H = m.H.topRows(d);
    const Eigen::MatrixXd R = m.R.topLeftCorner(d, d);
    const Eigen::MatrixXd S = H * P_ * H.transpose() + R;
    const Eigen::MatrixXd K = P_ * H.transpose() * S.inverse();
    const Eigen::VectorXd z = m.z.head(d);
    dx = K * z;
    const Eigen::MatrixXd IKH = Eigen::MatrixXd::Identity(kErrorDim, kErrorDim) - K * H;
    P_ = IKH * P_ * IKH.transpose() + K * R * K.transpose();
    UpdateResult r;
    r.accepted = true;
    r.dim = d;
    r.nis = z.dot(S.ldlt().solve(z));
    for (int i = 0; i < d; ++i) {
      r.innovation[i] = z[i];
      r.innovation_sigma[i] = std::sqrt(S(i, i));
      r.noise_sigma[i] = std::sqrt(R(i, i));
    }
    return r;
  }
  const ErrorMatrix& covariance() const override { return P_; }

 private:
  ErrorMatrix P_;
  std::int64_t indefinite_after_ = 0, predicts_ = 0;
};
const ParamSpec kKfParams[] = {{"indefinite_after_predicts", ParamType::kInt, "", "0", 0, 1e9, 0, nullptr,
                                "> 0: the n-th predict makes P indefinite"}};

/// Position fix model: z = p_predicted - p_fix, H = [0 0 I 0 0 0].
class TestPositionModel final : public MeasurementModel {
 public:
  Status configure(const Params& p) override {
    sigma_ = p.real("sigma");
    return Status::ok();
  }
  Outcome linearize(const Sample& s, const NavState& x, Linearization& out) override {
    const auto& fix = std::get<PoseSample>(s);
    if (fix.p_w.x() > 1e6) return Outcome::kTooFar;
    out.dim = 3;
    out.z.head<3>() = x.p_w - fix.p_w;
    out.H.block<3, 3>(0, err::kPos).setIdentity();
    out.R.topLeftCorner<3, 3>() = Mat3::Identity() * sigma_ * sigma_;
    return Outcome::kOk;
  }

 private:
  double sigma_ = 0.1;
};
const ParamSpec kModelParams[] = {{"sigma", ParamType::kReal, "m", "0.1", 1e-9, 1e3, 0, nullptr, "fix sigma"}};
const PortDecl kModelIn[] = {{"fix", SampleKind::kPose}};

/// Fails in the way its parameter says, to test the engine's boundary.
class TestFailing final : public MeasurementSource {
 public:
  Status configure(const Params& p) override {
    mode_ = p.text("mode");
    if (mode_ == "configure_throws") throw std::runtime_error("boom in configure");
    if (mode_ == "configure_error") return Status::error("mode_key: refused on purpose");
    return Status::ok();
  }
  Status generate(Emitter& out) override {
    if (mode_ == "generate_throws") throw std::runtime_error("boom in generate");
    if (mode_ == "wrong_port") out.emit(3, ImuSample{});
    if (mode_ == "wrong_kind") out.emit(0, PoseSample{});
    return Status::ok();
  }

 private:
  std::string mode_;
};
const ParamSpec kFailingParams[] = {
    {"mode", ParamType::kChoice, "", "none", 0, 0, 0,
     "none|configure_throws|configure_error|generate_throws|wrong_port|wrong_kind", "what to do wrong"}};
const PortDecl kFailingOut[] = {{"imu", SampleKind::kImu}};

class TestThrowingCtor final : public MeasurementSource {
 public:
  TestThrowingCtor() { throw std::runtime_error("boom in constructor"); }
  Status configure(const Params&) override { return Status::ok(); }
};

}  // namespace

SLVNAV_PLUGIN_LIBRARY("slvnav_test_plugins", "0.0.1",
                      slvnav::make_entry<TestTruth>("test_truth", "straight-line truth").with_params(kTruthParams).with_outputs(kTruthOut),
                      slvnav::make_entry<TestImu>("test_imu", "ideal IMU of test_truth")
                          .with_params(kImuParams).with_inputs(kImuIn).with_outputs(kImuOut),
                      slvnav::make_entry<TestFix>("test_fix", "every n-th truth pose")
                          .with_params(kFixParams).with_inputs(kFixIn).with_outputs(kFixOut),
                      slvnav::make_entry<TestPropagator>("test_propagator", "level dead reckoning"),
                      slvnav::make_entry<TestKf>("test_kf", "plain Kalman filter").with_params(kKfParams),
                      slvnav::make_entry<TestPositionModel>("test_position_model", "position fix")
                          .with_params(kModelParams).with_inputs(kModelIn),
                      slvnav::make_entry<TestFailing>("test_failing", "fails on purpose")
                          .with_params(kFailingParams).with_outputs(kFailingOut),
                      slvnav::make_entry<TestThrowingCtor>("test_throwing_ctor", "throws in its constructor")
                          .with_outputs(kFailingOut))
