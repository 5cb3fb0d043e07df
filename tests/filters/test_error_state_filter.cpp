// The shared error-state filter: Riccati steady state, KF equivalence of beta = 0, gating, Joseph-form
// definiteness, the §10.1 lock-out, and stochastic cloning against a direct 24-state computation.
#include <slvnav_filters/error_state_filter.hpp>

#include <Eigen/Cholesky>
#include <Eigen/Dense>
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

namespace slvnav::filters {
namespace {

using Eigen::MatrixXd;

FilterConfig make_config(double beta, EstimatorMode mode = EstimatorMode::kRobust) {
  FilterConfig c;
  c.noise.beta.fill(beta);
  c.noise.mode = mode;
  return c;
}

ErrorStateFilter make_filter(const FilterConfig& c, const ErrorMatrix& P0) {
  ErrorStateFilter f;
  EXPECT_TRUE(f.configure(c).is_ok());
  EXPECT_TRUE(f.initialize(P0).is_ok());
  return f;
}

struct Rng {
  std::mt19937 gen;
  std::normal_distribution<double> n{0.0, 1.0};
  explicit Rng(unsigned seed) : gen(seed) {}
  double operator()() { return n(gen); }
  template <int R, int C>
  Eigen::Matrix<double, R, C> mat() {
    Eigen::Matrix<double, R, C> m;
    for (int i = 0; i < R; ++i)
      for (int j = 0; j < C; ++j) m(i, j) = n(gen);
    return m;
  }
};

// A random stable 18-state system with 6 dense measurement channels.
struct LinearSystem {
  ErrorTransition tr;
  Linearization lin;
  Eigen::Matrix<double, 6, 6> R_sqrt;
  ErrorMatrix Q_sqrt;
  explicit LinearSystem(Rng& rng) {
    tr.Phi = 0.97 * ErrorMatrix::Identity() + 0.02 * rng.mat<18, 18>();
    Q_sqrt = 0.05 * rng.mat<18, 18>();
    tr.Qd = Q_sqrt * Q_sqrt.transpose();
    lin.dim = 6;
    lin.H.topRows<6>() = rng.mat<6, 18>();
    R_sqrt = 0.3 * rng.mat<6, 6>() + 0.5 * Eigen::Matrix<double, 6, 6>::Identity();
    lin.R.topLeftCorner<6, 6>() = R_sqrt * R_sqrt.transpose();
  }
};

TEST(ErrorStateFilter, ScalarSteadyStateMatchesClosedFormRiccati) {
  // State 0 is x_k = a x_{k-1} + w, z = x + v; the other states are decoupled and unobserved.
  const double a = 0.95, q = 0.2, r = 0.5;
  ErrorTransition tr;
  tr.Phi = 0.5 * ErrorMatrix::Identity();
  tr.Phi(0, 0) = a;
  tr.Qd = ErrorMatrix::Identity();
  tr.Qd(0, 0) = q;
  Linearization lin;
  lin.dim = 1;
  lin.H(0, 0) = 1.0;
  lin.R(0, 0) = r;
  ErrorStateFilter f = make_filter(make_config(0.0), ErrorMatrix::Identity());
  ErrorVector dx;
  for (int k = 0; k < 400; ++k) {
    f.predict(tr);
    ASSERT_TRUE(f.update(lin, dx).accepted);
  }
  f.predict(tr);
  // Prior steady state: P = a^2 P r / (P + r) + q  <=>  P^2 + (r (1 - a^2) - q) P - q r = 0.
  const double b = r * (1.0 - a * a) - q;
  const double P_inf = 0.5 * (-b + std::sqrt(b * b + 4.0 * q * r));
  EXPECT_NEAR(f.covariance()(0, 0), P_inf, 1e-12 * P_inf);
  EXPECT_NEAR(f.covariance()(5, 5), 1.0 / (1.0 - 0.25), 1e-12);
  EXPECT_EQ(f.covariance()(0, 5), 0.0);
}

TEST(ErrorStateFilter, SteadyStateMatchesIteratedDare) {
  Rng rng(11);
  const LinearSystem sys(rng);
  ErrorStateFilter f = make_filter(make_config(0.0), ErrorMatrix::Identity());
  // Independent DARE iteration in the textbook form P+ = P - P H^T (H P H^T + R)^-1 H P, P- = Phi P+ Phi^T + Q.
  const MatrixXd Phi = sys.tr.Phi, Q = sys.tr.Qd, H = sys.lin.H, R = sys.lin.R;
  MatrixXd P = MatrixXd::Identity(18, 18);
  ErrorVector dx;
  Linearization lin = sys.lin;
  lin.z.setZero();
  for (int k = 0; k < 3000; ++k) {
    P = Phi * P * Phi.transpose() + Q;
    f.predict(sys.tr);
    const MatrixXd S = H * P * H.transpose() + R;
    P = P - P * H.transpose() * S.ldlt().solve(H * P);
    ASSERT_TRUE(f.update(lin, dx).accepted);
  }
  P = Phi * P * Phi.transpose() + Q;
  f.predict(sys.tr);
  // P is the fixed point of the Riccati map.
  const MatrixXd S = H * P * H.transpose() + R;
  const MatrixXd P_next = Phi * (P - P * H.transpose() * S.ldlt().solve(H * P)) * Phi.transpose() + Q;
  ASSERT_LT((P_next - P).norm(), 1e-12 * P.norm());
  EXPECT_LT((MatrixXd(f.covariance()) - P).norm(), 1e-10 * P.norm());
}

// A closed-loop simulation: the true error e evolves with the system; the filter's dx is fed back (e <- e - dx).
struct ClosedLoop {
  LinearSystem sys;
  ErrorVector e = ErrorVector::Zero();
  Rng& rng;
  ClosedLoop(Rng& r) : sys(r), rng(r) {}
  void propagate() {
    ErrorVector w;
    for (int i = 0; i < 18; ++i) w(i) = rng();
    e = sys.tr.Phi * e + sys.Q_sqrt * w;
  }
  Linearization measure(double outlier = 0.0) {
    Eigen::Matrix<double, 6, 1> v;
    for (int i = 0; i < 6; ++i) v(i) = rng();
    Linearization lin = sys.lin;
    lin.z.head<6>() = sys.lin.H.topRows<6>() * e + sys.R_sqrt * v + Eigen::Matrix<double, 6, 1>::Constant(outlier);
    return lin;
  }
};

TEST(ErrorStateFilter, BetaZeroReproducesKalmanFilterExactly) {
  Rng rng(5);
  ClosedLoop loop(rng);
  std::vector<ErrorStateFilter> filters;
  filters.push_back(make_filter(make_config(0.0), ErrorMatrix::Identity()));                       // KF
  filters.push_back(make_filter(make_config(0.0, EstimatorMode::kRobust), ErrorMatrix::Identity()));
  filters.push_back(make_filter(make_config(0.0, EstimatorMode::kPaper), ErrorMatrix::Identity()));
  FilterConfig before = make_config(0.0);
  before.gate_order = GateOrder::kBeforeAdapt;
  filters.push_back(make_filter(before, ErrorMatrix::Identity()));
  int accepted = 0;
  for (int k = 0; k < 300; ++k) {
    loop.propagate();
    const Linearization lin = loop.measure();
    std::vector<ErrorVector> dx(filters.size());
    std::vector<UpdateResult> res;
    for (std::size_t i = 0; i < filters.size(); ++i) {
      filters[i].predict(loop.sys.tr);
      res.push_back(filters[i].update(lin, dx[i]));
    }
    accepted += res[0].accepted ? 1 : 0;
    for (std::size_t i = 1; i < filters.size(); ++i) {
      EXPECT_EQ(res[i].accepted, res[0].accepted);
      EXPECT_EQ(res[i].nis, res[0].nis);
      EXPECT_TRUE((dx[i].array() == dx[0].array()).all()) << "filter " << i << " epoch " << k;
      EXPECT_TRUE((filters[i].covariance().array() == filters[0].covariance().array()).all());
    }
    loop.e -= dx[0];
  }
  EXPECT_GT(accepted, 290);
}

TEST(ErrorStateFilter, OutlierBurstIsRejectedAndCovarianceUnchanged) {
  Rng rng(7);
  ClosedLoop loop(rng);
  ErrorStateFilter kf = make_filter(make_config(0.0), ErrorMatrix::Identity());
  int rejected = 0;
  for (int k = 0; k < 1000; ++k) {
    loop.propagate();
    kf.predict(loop.sys.tr);
    const bool burst = k >= 400 && k < 410;
    const Linearization lin = loop.measure(burst ? 50.0 : 0.0);
    const ErrorMatrix P_before = kf.covariance();
    ErrorVector dx;
    const UpdateResult r = kf.update(lin, dx);
    if (burst) {
      EXPECT_FALSE(r.accepted) << k;
      EXPECT_EQ(r.outcome, Outcome::kGate);
      EXPECT_GT(r.nis, kf.gate_threshold(6));
    }
    if (!r.accepted) {
      ++rejected;
      EXPECT_TRUE((kf.covariance().array() == P_before.array()).all());
      EXPECT_TRUE(dx.isZero(0.0));
    }
    loop.e -= dx;
  }
  EXPECT_EQ(kf.stats().rejected_gate, rejected);
  EXPECT_GE(rejected, 10);
  EXPECT_LE(rejected, 10 + 8);  // p = 0.001 false alarms over 990 clean epochs: about 1
}

TEST(ErrorStateFilter, AdaptiveFilterRejectsShortBurstWithGateAfterAdapt) {
  Rng rng(8);
  ClosedLoop loop(rng);
  ErrorStateFilter f = make_filter(make_config(0.1), ErrorMatrix::Identity());
  for (int k = 0; k < 600; ++k) {
    loop.propagate();
    f.predict(loop.sys.tr);
    const bool burst = k == 500 || k == 501;
    ErrorVector dx;
    const UpdateResult r = f.update(loop.measure(burst ? 50.0 : 0.0), dx);
    if (burst) {
      EXPECT_FALSE(r.accepted) << k;
    }
    loop.e -= dx;
  }
}

TEST(ErrorStateFilter, JosephFormKeepsCovarianceSymmetricPositiveDefinite) {
  Rng rng(13);
  std::uniform_int_distribution<int> dim_dist(1, 6);
  FilterConfig c = make_config(0.0);
  c.gate_probability = 1.0;
  // A covariance spanning twelve decades (large initial uncertainty next to well-known states) and measurements
  // far more precise than the prior: the regime where the short form (I - K H) P loses definiteness.
  ErrorMatrix P0 = ErrorMatrix::Zero();
  for (int i = 0; i < 18; ++i) P0(i, i) = std::pow(10.0, -6.0 + 12.0 * i / 17.0);
  ErrorStateFilter f = make_filter(c, P0);
  ErrorTransition tr;
  for (int k = 0; k < 10000; ++k) {
    tr.Phi = ErrorMatrix::Identity() + 0.01 * rng.mat<18, 18>();
    tr.Qd = 1e-14 * ErrorMatrix::Identity();
    f.predict(tr);
    Linearization lin;
    lin.dim = dim_dist(rng.gen);
    lin.H.topRows(lin.dim) = rng.mat<6, 18>().topRows(lin.dim);
    lin.R.diagonal().setConstant(1e-9);
    for (int i = 0; i < lin.dim; ++i) lin.z(i) = rng();
    ErrorVector dx;
    ASSERT_TRUE(f.update(lin, dx).accepted) << k;
    const ErrorMatrix& P = f.covariance();
    ASSERT_TRUE((P.array() == P.transpose().array()).all()) << k;
    ASSERT_EQ(Eigen::LLT<ErrorMatrix>(P).info(), Eigen::Success) << k;
  }
}

// docs/math.md §10.1: U0 100x (in std) below the true noise. H observes [phi, dP] directly.
struct LockoutCase {
  static constexpr double kSigmaTrue = 0.01;
  static constexpr double kSigma0 = kSigmaTrue / 100.0;
  ErrorTransition tr;
  Linearization lin;
  ErrorVector e = ErrorVector::Zero();
  Rng rng{21};
  LockoutCase() {
    tr.Qd.setZero();
    for (int j = 0; j < kCloneDim; ++j) {
      tr.Qd(kCloneIndex[j], kCloneIndex[j]) = 1e-10;
      lin.H(j, kCloneIndex[j]) = 1.0;
      lin.R(j, j) = kSigma0 * kSigma0;
    }
    lin.dim = 6;
  }
  ErrorMatrix P0() const {
    ErrorMatrix P = ErrorMatrix::Identity();
    for (int j = 0; j < kCloneDim; ++j) P(kCloneIndex[j], kCloneIndex[j]) = 0.001 * 0.001;
    return P;
  }
  // Runs n epochs; returns the number of accepted updates from epoch `from` on and the mean adapted U there.
  int run(ErrorStateFilter& f, int n, int from, Eigen::Matrix<double, 6, 1>& U_mean) {
    int accepted = 0;
    U_mean.setZero();
    for (int k = 0; k < n; ++k) {
      for (int j = 0; j < kCloneDim; ++j) e(kCloneIndex[j]) += 1e-5 * rng();
      f.predict(tr);
      Linearization m = lin;
      for (int j = 0; j < 6; ++j) m.z(j) = e(kCloneIndex[j]) + kSigmaTrue * rng();
      ErrorVector dx;
      const UpdateResult r = f.update(m, dx);
      e -= dx;
      if (k >= from) {
        accepted += r.accepted ? 1 : 0;
        for (int j = 0; j < 6; ++j) U_mean(j) += r.noise_sigma(j) * r.noise_sigma(j) / (n - from);
      }
    }
    return accepted;
  }
};

TEST(ErrorStateFilter, RobustEstimatorDoesNotLockOut) {
  LockoutCase c;
  FilterConfig cfg = make_config(0.1);
  cfg.noise.u_max_factor = 1e6;  // §10.7: the ceiling must sit above the sensor's true noise
  ErrorStateFilter f = make_filter(cfg, c.P0());
  Eigen::Matrix<double, 6, 1> U_mean;
  const int n = 2000, from = 200;
  const int accepted = c.run(f, n, from, U_mean);
  EXPECT_GT(accepted, 0.97 * (n - from));
  const double var_true = LockoutCase::kSigmaTrue * LockoutCase::kSigmaTrue;
  for (int j = 0; j < 6; ++j) {
    EXPECT_GT(U_mean(j), 0.7 * var_true) << j;
    EXPECT_LT(U_mean(j), 1.3 * var_true) << j;
  }
  EXPECT_GT(f.stats().held_warmup, 0);  // HPH >> U0 at start: warm-up was active
}

TEST(ErrorStateFilter, GateBeforeAdaptLocksOut) {
  LockoutCase c;
  FilterConfig cfg = make_config(0.1);
  cfg.noise.u_max_factor = 1e6;
  cfg.gate_order = GateOrder::kBeforeAdapt;
  ErrorStateFilter f = make_filter(cfg, c.P0());
  Eigen::Matrix<double, 6, 1> U_mean;
  const int n = 2000;
  const int accepted = c.run(f, n, 0, U_mean);
  EXPECT_LT(accepted, 0.01 * n);
  const double var0 = LockoutCase::kSigma0 * LockoutCase::kSigma0;
  for (int j = 0; j < 6; ++j) {
    EXPECT_LT(U_mean(j), 2.0 * var0) << j;  // U never grew
  }
  EXPECT_GT(f.stats().consecutive_rejections, n / 2);
}

// The clone's columns in the 18-state: H_eff = H + H_clone S, S selecting [phi, dP].
Eigen::Matrix<double, 6, 18> scatter_clone(const Linearization& lin) {
  Eigen::Matrix<double, 6, 18> H = lin.H.topRows<6>();
  for (int j = 0; j < kCloneDim; ++j) H.col(kCloneIndex[j]) += lin.H_clone.topRows<6>().col(j);
  return H;
}

ErrorMatrix random_spd(Rng& rng) {
  const ErrorMatrix A = rng.mat<18, 18>();
  return 0.1 * A * A.transpose() + 0.05 * ErrorMatrix::Identity();
}

TEST(ErrorStateFilter, CloneWithZeroIntervalReducesToPlainUpdate) {
  Rng rng(3);
  const ErrorMatrix P0 = random_spd(rng);
  ErrorStateFilter cloned = make_filter(make_config(0.0), P0);
  ErrorStateFilter plain = make_filter(make_config(0.0), P0);
  Linearization first;  // dim 0: only asks for the clone (a model's first epoch)
  first.clone_after_update = true;
  ErrorVector dx;
  EXPECT_FALSE(cloned.update(first, dx).accepted);
  ASSERT_TRUE(cloned.has_clone());
  ErrorTransition still;  // zero-length interval: Phi = I, Qd = 0
  cloned.predict(still);
  plain.predict(still);

  Linearization lin;
  lin.dim = 6;
  lin.H.topRows<6>() = rng.mat<6, 18>();
  lin.H_clone.topRows<6>() = rng.mat<6, 6>();
  lin.uses_clone = true;
  lin.R.topLeftCorner<6, 6>() = 0.2 * Eigen::Matrix<double, 6, 6>::Identity();
  lin.z.head<6>() = 0.3 * rng.mat<6, 1>();
  Linearization flat = lin;
  flat.uses_clone = false;
  flat.H.topRows<6>() = scatter_clone(lin);
  flat.H_clone.setZero();

  ErrorVector dx_c, dx_p;
  const UpdateResult rc = cloned.update(lin, dx_c);
  const UpdateResult rp = plain.update(flat, dx_p);
  ASSERT_TRUE(rc.accepted);
  ASSERT_TRUE(rp.accepted);
  EXPECT_NEAR(rc.nis, rp.nis, 1e-10 * rp.nis);
  EXPECT_LT((dx_c - dx_p).norm(), 1e-11 * dx_p.norm());
  EXPECT_LT((cloned.covariance() - plain.covariance()).norm(), 1e-11 * plain.covariance().norm());
}

TEST(ErrorStateFilter, AugmentedCovarianceMatchesDirect24StateComputation) {
  Rng rng(4);
  const ErrorMatrix P0 = random_spd(rng);
  ErrorStateFilter f = make_filter(make_config(0.0), P0);
  ErrorTransition tr;
  tr.Phi = ErrorMatrix::Identity() + 0.05 * rng.mat<18, 18>();
  const ErrorMatrix Qs = 0.02 * rng.mat<18, 18>();
  tr.Qd = Qs * Qs.transpose();
  f.predict(tr);

  // A plain update that also clones.
  Linearization plain;
  plain.dim = 4;
  plain.H.topRows(4) = rng.mat<4, 18>();
  plain.R.topLeftCorner(4, 4) = 0.1 * Eigen::Matrix4d::Identity();
  plain.z.head(4) = 0.1 * rng.mat<4, 1>();
  plain.clone_after_update = true;
  ErrorVector dx;
  ASSERT_TRUE(f.update(plain, dx).accepted);

  // Direct 24-state: after cloning Pa = T P T^T with T = [I; S].
  MatrixXd T = MatrixXd::Zero(24, 18);
  T.topRows(18).setIdentity();
  for (int j = 0; j < kCloneDim; ++j) T(18 + j, kCloneIndex[j]) = 1.0;
  MatrixXd Pa = T * MatrixXd(f.covariance()) * T.transpose();
  EXPECT_LT((MatrixXd(f.augmented_covariance()) - Pa).norm(), 1e-14 * Pa.norm());

  MatrixXd Phi_a = MatrixXd::Identity(24, 24), Q_a = MatrixXd::Zero(24, 24);
  for (int k = 0; k < 5; ++k) {
    tr.Phi = ErrorMatrix::Identity() + 0.05 * rng.mat<18, 18>();
    Phi_a.topLeftCorner(18, 18) = tr.Phi;
    Q_a.topLeftCorner(18, 18) = tr.Qd;
    Pa = Phi_a * Pa * Phi_a.transpose() + Q_a;
    f.predict(tr);
  }
  EXPECT_LT((MatrixXd(f.augmented_covariance()) - Pa).norm(), 1e-12 * Pa.norm());

  // A clone-using update against the textbook 24-state update.
  Linearization rel;
  rel.dim = 6;
  rel.uses_clone = true;
  rel.H.topRows<6>() = rng.mat<6, 18>();
  rel.H_clone.topRows<6>() = rng.mat<6, 6>();
  rel.R.topLeftCorner<6, 6>() = 0.05 * Eigen::Matrix<double, 6, 6>::Identity();
  rel.z.head<6>() = 0.1 * rng.mat<6, 1>();
  MatrixXd Ha(6, 24);
  Ha << MatrixXd(rel.H.topRows<6>()), MatrixXd(rel.H_clone.topRows<6>());
  const MatrixXd S = Ha * Pa * Ha.transpose() + MatrixXd(rel.R.topLeftCorner<6, 6>());
  const MatrixXd K = Pa * Ha.transpose() * S.inverse();
  const Eigen::VectorXd x = K * Eigen::VectorXd(rel.z.head<6>());
  const MatrixXd Pa_post = (MatrixXd::Identity(24, 24) - K * Ha) * Pa;
  ASSERT_TRUE(f.update(rel, dx).accepted);
  EXPECT_LT((Eigen::VectorXd(dx) - x.head(18)).norm(), 1e-10 * x.norm());
  EXPECT_LT((MatrixXd(f.augmented_covariance()) - Pa_post).norm(), 1e-10 * Pa_post.norm());
}

// With a clone held, an update whose rows do not read the clone (another aiding channel of the same method) still
// moves the clone's correlation with the present: the textbook 24-state update with H_clone = 0 gives P and P_xc.
// The filter does not correct the clone's estimate (it does not hold it; a clone-using model re-clones instead), so
// the clone's error and P_cc stay as they were. Updating P alone would leave P_xc stale, and the next clone-using
// update would weigh a correlation the filter no longer has.
TEST(ErrorStateFilter, AnUpdateWithoutTheCloneStillMovesItsCorrelation) {
  Rng rng(5);
  ErrorStateFilter f = make_filter(make_config(0.0), random_spd(rng));
  ErrorTransition tr;
  tr.Phi = ErrorMatrix::Identity() + 0.05 * rng.mat<18, 18>();
  const ErrorMatrix Qs = 0.02 * rng.mat<18, 18>();
  tr.Qd = Qs * Qs.transpose();
  Linearization first;  // dim 0: only asks for the clone
  first.clone_after_update = true;
  ErrorVector dx;
  f.update(first, dx);
  ASSERT_TRUE(f.has_clone());
  f.predict(tr);
  MatrixXd Pa = f.augmented_covariance();

  Linearization other;  // e.g. an absolute position fix: reads the present state only
  other.dim = 3;
  other.H.topRows(3) = rng.mat<3, 18>();
  other.R.topLeftCorner(3, 3) = 0.05 * Eigen::Matrix3d::Identity();
  other.z.head(3) = 0.1 * rng.mat<3, 1>();
  MatrixXd Ha = MatrixXd::Zero(3, 24);
  Ha.leftCols(18) = MatrixXd(other.H.topRows(3));
  const MatrixXd S = Ha * Pa * Ha.transpose() + MatrixXd(other.R.topLeftCorner(3, 3));
  const MatrixXd K = Pa * Ha.transpose() * S.inverse();
  const Eigen::VectorXd x = K * Eigen::VectorXd(other.z.head(3));
  const MatrixXd P_cc = Pa.bottomRightCorner(6, 6);
  Pa = (MatrixXd::Identity(24, 24) - K * Ha) * Pa;
  Pa.bottomRightCorner(6, 6) = P_cc;
  ASSERT_TRUE(f.update(other, dx).accepted);
  EXPECT_LT((Eigen::VectorXd(dx) - x.head(18)).norm(), 1e-10 * x.norm());
  EXPECT_LT((MatrixXd(f.augmented_covariance()) - Pa).norm(), 1e-10 * Pa.norm());
  EXPECT_TRUE(f.has_clone());  // the clone itself is kept: its rows were not read
}

TEST(ErrorStateFilter, CloneRequiredButAbsentIsSkipped) {
  ErrorStateFilter f = make_filter(make_config(0.0), ErrorMatrix::Identity());
  Linearization rel;
  rel.dim = 6;
  rel.uses_clone = true;
  rel.R.topLeftCorner<6, 6>() = Eigen::Matrix<double, 6, 6>::Identity();
  ErrorVector dx;
  const UpdateResult r = f.update(rel, dx);
  EXPECT_FALSE(r.accepted);
  EXPECT_EQ(r.outcome, Outcome::kNoClone);
  EXPECT_EQ(f.stats().skipped_no_clone, 1);
}

TEST(ErrorStateFilter, NonPositiveDefiniteInnovationCovarianceIsSkipped) {
  ErrorStateFilter f = make_filter(make_config(0.0), ErrorMatrix::Identity());
  Linearization lin;
  lin.dim = 2;
  lin.H(0, 0) = 1.0;
  lin.R(0, 0) = 1.0;
  lin.R(1, 1) = -5.0;  // a broken model's R
  ErrorVector dx;
  const ErrorMatrix P_before = f.covariance();
  const UpdateResult r = f.update(lin, dx);
  EXPECT_FALSE(r.accepted);
  EXPECT_EQ(r.outcome, Outcome::kNotPositiveDefinite);
  EXPECT_TRUE((f.covariance().array() == P_before.array()).all());
}

TEST(ErrorStateFilter, PaperModeOnLargePCountsThePdGuardAndStaysDefinite) {
  // TV-F large-P case through the filter: H = I on 6 states with P giving that HPH.
  ErrorMatrix P0 = ErrorMatrix::Identity();
  const double hph[6] = {1e-4, 1e-4, 1e-4, 1e-5, 1e-5, 1e-3};
  Linearization lin;
  lin.dim = 6;
  const double r0 = 0.5 * 0.3 * kDegToRad, r1 = 0.5 * 1.5 * kDegToRad;
  const double u[6] = {r0 * r0, r1 * r1, r1 * r1, 9e-6, 9e-6, 4.9e-5};
  for (int j = 0; j < 6; ++j) {
    P0(j, j) = hph[j];
    lin.H(j, j) = 1.0;
    lin.R(j, j) = u[j];
  }
  lin.z.head<6>() << 1e-4, -1e-4, 1e-4, 0.0, 0.0, 1e-4;
  FilterConfig cfg;
  cfg.noise.beta = {0.1, 0.1, 0.1, 0.0, 0.0, 0.1};
  cfg.noise.warmup_updates = 0;
  cfg.noise.mode = EstimatorMode::kPaper;
  ErrorStateFilter f = make_filter(cfg, P0);
  ErrorVector dx;
  const UpdateResult r = f.update(lin, dx);
  EXPECT_TRUE(r.accepted);
  EXPECT_EQ(f.stats().eq44_pd_guard, 1);
  EXPECT_GE(f.stats().eq44_pd_guard_eigenvalues, 2);
  EXPECT_EQ(f.stats().clamped_floor, 0);  // no robust-mode floor in the paper mode
  const MeasMatrix* U = f.adapted_noise(lin.source, lin.dim);
  ASSERT_NE(U, nullptr);
  EXPECT_TRUE(is_positive_definite(*U, 6));
  // The committed U is eq 44 with the guard, nothing else.
  MeasMatrix U_prev = MeasMatrix::Zero(), HPH = MeasMatrix::Zero();
  for (int j = 0; j < 6; ++j) {
    U_prev(j, j) = u[j];
    HPH(j, j) = hph[j];
  }
  MeasVector eps = MeasVector::Zero();
  eps.head<6>() = lin.z.head<6>();
  MeasMatrix expected = sage_husa_eq44(U_prev, eps, HPH, cfg.noise.beta, 6);
  int raised = 0;
  ASSERT_TRUE(eq44_pd_guard(expected, 6, raised));
  EXPECT_EQ(*U, expected);
  // A second, definite step (small HPH after the update, ordinary innovation) leaves the counter at 1.
  lin.z.head<6>() << 2e-3, -2e-3, 2e-3, 0.0, 0.0, 2e-2;
  f.update(lin, dx);
  EXPECT_EQ(f.stats().eq44_pd_guard, 1);
}

// The adapted U belongs to the measurement's source (Linearization::source, set by the engine): two sources with
// the same nominal R adapt separately, and a source whose nominal R changes every epoch (a sensor-derived R) keeps
// one adapting U instead of restarting at U0 each time.
TEST(ErrorStateFilter, AdaptedNoiseIsKeptPerSource) {
  ErrorMatrix P0 = 1e-6 * ErrorMatrix::Identity();
  FilterConfig cfg = make_config(0.5);
  cfg.noise.warmup_updates = 0;
  cfg.noise.u_max_factor = 1e6;
  cfg.gate_probability = 1.0;
  ErrorStateFilter f = make_filter(cfg, P0);
  Linearization lin;
  lin.dim = 1;
  lin.H(0, 0) = 1.0;
  ErrorVector dx;
  // Source 0: innovations of 1 with a nominal R that changes every epoch; U must approach eps^2 - HPH ~ 1.
  for (int k = 0; k < 30; ++k) {
    lin.source = 0;
    lin.R(0, 0) = 1e-4 * (1.0 + 0.01 * k);
    lin.z(0) = (k % 2 == 0) ? 1.0 : -1.0;
    f.update(lin, dx);
  }
  const MeasMatrix* U0 = f.adapted_noise(0, 1);
  ASSERT_NE(U0, nullptr);
  EXPECT_GT((*U0)(0, 0), 0.9);
  // Source 1, same nominal R, zero innovations: its own U falls to the floor, source 0's is untouched.
  const double u_source0 = (*U0)(0, 0);
  for (int k = 0; k < 30; ++k) {
    lin.source = 1;
    lin.R(0, 0) = 1e-4;
    lin.z(0) = 0.0;
    f.update(lin, dx);
  }
  const MeasMatrix* U1 = f.adapted_noise(1, 1);
  ASSERT_NE(U1, nullptr);
  EXPECT_NEAR((*U1)(0, 0), cfg.noise.u_min_factor * 1e-4, 1e-12);
  EXPECT_EQ((*f.adapted_noise(0, 1))(0, 0), u_source0);
  EXPECT_EQ(f.adapted_noise(2, 1), nullptr);
  EXPECT_EQ(f.adapted_noise(0, 2), nullptr);
  // A negative source is refused without touching anything.
  lin.source = -1;
  EXPECT_EQ(f.update(lin, dx).outcome, Outcome::kBadSource);
}

}  // namespace
}  // namespace slvnav::filters
