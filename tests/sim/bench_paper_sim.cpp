// Benchmark: generating the paper's 300 s truth flight at 50 Hz and its IMU readings (default errors).
#include <slvnav_paper_sim/imu_simulator.hpp>
#include <slvnav_paper_sim/paper_trajectory.hpp>

#include <slvnav/testing.hpp>

#include <benchmark/benchmark.h>

namespace {

using namespace slvnav;
using namespace slvnav::paper_sim;

// Feeds each truth sample straight into the IMU simulator, as the engine's scheduler would, and counts the output.
class ChainEmitter final : public Emitter {
 public:
  ChainEmitter(ImuSimulator& imu, Emitter& sink) : imu_(imu), sink_(sink) {}
  void emit(int, Sample sample) override { (void)imu_.consume(0, sample, sink_); }

 private:
  ImuSimulator& imu_;
  Emitter& sink_;
};
class CountingEmitter final : public Emitter {
 public:
  void emit(int, Sample sample) override {
    ++count;
    checksum += std::get<ImuSample>(sample).gyro.x();
  }
  long count = 0;
  double checksum = 0.0;
};

void BM_PaperFlightAndImu300s(benchmark::State& state) {
  const Params trajectory_params = slvnav::testing::params_from_yaml(PaperTrajectory::kParams);
  const Params imu_params = slvnav::testing::params_from_yaml(ImuSimulator::kParams);
  for (auto _ : state) {
    PaperTrajectory trajectory;
    ImuSimulator imu;
    if (!trajectory.configure(trajectory_params) || !imu.configure(imu_params)) state.SkipWithError("configure");
    RunContext context;
    context.t_end = 300 * kNanosPerSecond;
    context.seed = 1;
    (void)trajectory.start(context);
    (void)imu.start(context);
    CountingEmitter sink;
    ChainEmitter chain(imu, sink);
    (void)trajectory.generate(chain);
    (void)imu.finish(sink);
    benchmark::DoNotOptimize(sink.checksum);
    if (sink.count != 15001) state.SkipWithError("wrong sample count");
  }
  state.SetItemsProcessed(state.iterations() * 15001);
}
BENCHMARK(BM_PaperFlightAndImu300s)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
