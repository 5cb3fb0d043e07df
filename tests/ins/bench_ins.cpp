// Benchmarks of the ins_error_model hot path: one mechanization step with its share of the transition, the
// transition taken after five 50 Hz steps, and a dense 18-state covariance time update for comparison.
// BM_AccumulateStructured / BM_AccumulateDenseReference: the accumulator's per-step Phi and Qd work against its
// dense oracle (dense_transition_reference.hpp) on the same recorded linearisations; report the ratio of medians.
// Run: bench_ins --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include "dense_transition_reference.hpp"

#include <slvnav_ins/ins_propagator.hpp>

#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

namespace {

using slvnav::ErrorMatrix;
using slvnav::ErrorTransition;
using slvnav::ImuSample;
using slvnav::NavState;
using slvnav::Vec3;
using slvnav::ins::InsConfig;
using slvnav::ins::InsErrorModel;
using slvnav::ins::QdMethod;

std::vector<ImuSample> readings(int n, double dt) {
  std::vector<ImuSample> out(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) {
    const double t = k * dt;
    ImuSample& s = out[static_cast<std::size_t>(k)];
    s.t = slvnav::from_seconds(t);
    s.gyro = Vec3(0.3 * std::sin(1.1 * t), 0.2 * std::cos(0.7 * t), 0.1 + 0.5 * std::sin(0.3 * t));
    s.accel = Vec3(0.8 * std::sin(0.9 * t), -0.5 + 0.3 * std::cos(1.3 * t), 9.8 + 0.4 * std::sin(0.5 * t));
  }
  return out;
}

/// `transitions_used` = false: a method without a filter (RunContext::transitions_used), no Q_d accumulated.
InsErrorModel make(QdMethod method, bool transitions_used = true, double linearization_interval = 0.0) {
  InsConfig c;
  c.qd_method = method;
  c.linearization_interval = linearization_interval;
  InsErrorModel ins;
  if (!ins.configure(c).is_ok()) std::abort();
  slvnav::RunContext ctx;
  ctx.transitions_used = transitions_used;
  if (!ins.start(ctx).is_ok()) std::abort();
  NavState x0;
  x0.v_w = Vec3(1.0, -0.5, 0.2);
  if (!ins.initialize(x0).is_ok()) std::abort();
  return ins;
}

// A long stream so that timestamps keep increasing; the propagator is re-initialised when it runs out.
constexpr int kStream = 1 << 16;

// Arg 0: the Q_d method; arg 1: 1 = transitions used (a filter is attached), 0 = INS only.
void BM_Propagate(benchmark::State& state) {
  const auto imu = readings(kStream, 0.02);
  const bool used = state.range(1) != 0;
  InsErrorModel ins = make(static_cast<QdMethod>(state.range(0)), used);
  std::size_t k = 0;
  for (auto _ : state) {
    if (k + 1 >= imu.size()) {
      state.PauseTiming();
      ins = make(static_cast<QdMethod>(state.range(0)), used);
      k = 0;
      state.ResumeTiming();
    }
    ins.propagate(imu[k], imu[k + 1]);
    ++k;
    benchmark::DoNotOptimize(ins.state());
  }
}
BENCHMARK(BM_Propagate)
    ->Args({static_cast<int>(QdMethod::kVanLoan), 1})
    ->Args({static_cast<int>(QdMethod::kPaper), 1})
    ->Args({static_cast<int>(QdMethod::kVanLoan), 0});

// One filter interval at 50 Hz / 10 Hz: five propagate() calls and the take_transition() that ends it.
void BM_FiveStepsAndTakeTransition(benchmark::State& state) {
  const auto imu = readings(kStream, 0.02);
  InsErrorModel ins = make(static_cast<QdMethod>(state.range(0)));
  std::size_t k = 0;
  for (auto _ : state) {
    if (k + 6 >= imu.size()) {
      state.PauseTiming();
      ins = make(static_cast<QdMethod>(state.range(0)));
      k = 0;
      state.ResumeTiming();
    }
    for (int i = 0; i < 5; ++i, ++k) ins.propagate(imu[k], imu[k + 1]);
    ErrorTransition tr = ins.take_transition();
    benchmark::DoNotOptimize(tr);
  }
}
BENCHMARK(BM_FiveStepsAndTakeTransition)
    ->Arg(static_cast<int>(QdMethod::kVanLoan))
    ->Arg(static_cast<int>(QdMethod::kPaper));

// One 20 Hz filter interval of a 200 Hz IMU (EuRoC's rate): ten steps and the take. Arg: linearization_interval
// in ms (0: every step; 20: groups of four, transition_accumulator.hpp "Groups").
void BM_TenSteps200HzAndTakeTransition(benchmark::State& state) {
  const auto imu = readings(kStream, 0.005);
  const double interval = 1e-3 * static_cast<double>(state.range(0));
  InsErrorModel ins = make(QdMethod::kVanLoan, true, interval);
  std::size_t k = 0;
  for (auto _ : state) {
    if (k + 11 >= imu.size()) {
      state.PauseTiming();
      ins = make(QdMethod::kVanLoan, true, interval);
      k = 0;
      state.ResumeTiming();
    }
    for (int i = 0; i < 10; ++i, ++k) ins.propagate(imu[k], imu[k + 1]);
    ErrorTransition tr = ins.take_transition();
    benchmark::DoNotOptimize(tr);
  }
}
BENCHMARK(BM_TenSteps200HzAndTakeTransition)->Arg(0)->Arg(20);

// take_transition() alone after five steps: the five steps run on a copy made outside the timed region.
void BM_TakeTransitionAfterFiveSteps(benchmark::State& state) {
  const auto imu = readings(16, 0.02);
  InsErrorModel prepared = make(static_cast<QdMethod>(state.range(0)));
  for (int i = 0; i < 5; ++i) prepared.propagate(imu[static_cast<std::size_t>(i)], imu[static_cast<std::size_t>(i + 1)]);
  InsErrorModel ins = prepared;
  for (auto _ : state) {
    ErrorTransition tr = ins.take_transition();
    benchmark::DoNotOptimize(tr);
    state.PauseTiming();
    ins = prepared;
    state.ResumeTiming();
  }
}
BENCHMARK(BM_TakeTransitionAfterFiveSteps)
    ->Arg(static_cast<int>(QdMethod::kVanLoan))
    ->Arg(static_cast<int>(QdMethod::kPaper));

// Reference: the filter's dense 18-state time update P = Phi P Phi^T + Qd (eq 42).
void BM_DenseCovarianceTimeUpdate(benchmark::State& state) {
  const auto imu = readings(16, 0.02);
  InsErrorModel ins = make(QdMethod::kVanLoan);
  for (int i = 0; i < 5; ++i) ins.propagate(imu[static_cast<std::size_t>(i)], imu[static_cast<std::size_t>(i + 1)]);
  const ErrorTransition tr = ins.take_transition();
  const ErrorMatrix P0 = ins.initial_covariance();
  ErrorMatrix P = P0;
  for (auto _ : state) {
    P = tr.Phi * P * tr.Phi.transpose() + tr.Qd;
    benchmark::DoNotOptimize(P);
    P = 0.5 * (P + P0);  // keep the values bounded across iterations
  }
}
BENCHMARK(BM_DenseCovarianceTimeUpdate);

// The linearisations of 1000 consecutive 50 Hz steps, recorded once, so that both accumulations see the same
// inputs and the mechanization is not timed. One iteration = one step; a take every five steps (10 Hz filter).
std::vector<slvnav::ins::StepLinearization> recorded_steps() {
  const auto imu = readings(1001, 0.02);
  const InsConfig c;
  const slvnav::ins::MechanizationConfig mech = c.mechanization();
  NavState x;
  x.v_w = Vec3(1.0, -0.5, 0.2);
  std::vector<slvnav::ins::StepLinearization> out(1000);
  for (std::size_t k = 0; k < out.size(); ++k) slvnav::ins::strapdown_step(mech, imu[k], imu[k + 1], x, out[k]);
  return out;
}

void BM_AccumulateStructured(benchmark::State& state) {
  const auto steps = recorded_steps();
  slvnav::ins::TransitionAccumulator acc;
  acc.configure(InsConfig{}.error_model(), QdMethod::kVanLoan);
  std::size_t k = 0;
  for (auto _ : state) {
    acc.add_step(steps[k], 0);
    if (++k % 5 == 0) benchmark::DoNotOptimize(acc.take());
    if (k == steps.size()) k = 0;
  }
}
BENCHMARK(BM_AccumulateStructured);

void BM_AccumulateDenseReference(benchmark::State& state) {
  const auto steps = recorded_steps();
  slvnav::ins::test::DenseTransitionReference ref(InsConfig{}.error_model());
  std::size_t k = 0;
  for (auto _ : state) {
    ref.add_step(steps[k]);
    if (++k % 5 == 0) {
      benchmark::DoNotOptimize(ref.Qd().data());
      ref.reset();
    }
    if (k == steps.size()) k = 0;
  }
}
BENCHMARK(BM_AccumulateDenseReference);

}  // namespace

BENCHMARK_MAIN();
