// Plugins that crash, end the process or hang on purpose, for the supervisor's tests (test_supervisor.cpp): a pose
// source that does it in configure() or generate) (`fault` says how, `in` says where; with `fault: none` it is a
// level body at rest at 1 m height, 50 Hz for 2 s, so the same file runs once the fault is removed), and a
// measurement model that does it in linearize(), on a method's thread.
#include <slvnav/slvnav.hpp>

#include <chrono>
#include <climits>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <sys/resource.h>
#include <unistd.h>
#include <thread>

namespace {

using namespace slvnav;

volatile int g_depth_limit = INT_MAX;  // never reached: keeps the recursion from being proven infinite

int dive(int depth) {
  volatile char frame[1024];  // a real frame per level, so the stack runs out after a few thousand
  frame[0] = static_cast<char>(depth);
  if (depth >= g_depth_limit) return frame[0];
  return dive(depth + 1) + frame[0];
}

void misbehave(const std::string& fault) {
  if (fault == "none") return;
  // A crash of a fixture must not leave core files in the build tree.
  const rlimit no_core{0, 0};
  ::setrlimit(RLIMIT_CORE, &no_core);
  if (fault == "segfault") {
    volatile std::uintptr_t address = 16;  // not null: UBSan's null check would end the process first
    *reinterpret_cast<volatile int*>(address) = 1;
  } else if (fault == "abort") {
    std::abort();
  } else if (fault == "stack_overflow") {
    dive(0);
  } else if (fault == "exit_zero") {
    std::exit(0);
  } else if (fault == "hang") {
    for (;;) std::this_thread::sleep_for(std::chrono::seconds(1));
  } else if (fault == "close_fds_hang") {
    // Closes every descriptor but the standard three (the supervisor's pipe among them: it must then watch the
    // process by its status alone), then hangs.
    for (int fd = 3; fd < 1024; ++fd) ::close(fd);
    for (;;) std::this_thread::sleep_for(std::chrono::seconds(1));
  }
}

class MisbehavingTruth final : public MeasurementSource {
 public:
  Status configure(const Params& p) override {
    fault_ = p.text("fault");
    in_generate_ = p.text("in") == "generate";
    if (!in_generate_) misbehave(fault_);
    return Status::ok();
  }
  Status generate(Emitter& out) override {
    if (in_generate_) misbehave(fault_);
    for (int i = 0; i <= 100; ++i) {
      PoseSample s;
      s.t = from_seconds(i / 50.0);
      s.p_w = Vec3(0, 0, 1);
      s.v_w = Vec3::Zero();
      s.f_b = Vec3(0, 0, 9.8);
      s.flags = PoseSample::kHasVelocity | PoseSample::kHasRates;
      out.emit(0, s);
    }
    return Status::ok();
  }

 private:
  std::string fault_;
  bool in_generate_ = false;
};
/// A measurement model that misbehaves in linearize(), which runs on a method's thread. Without a fault it forms
/// nothing (kTooFar), so its method is dead reckoning.
class MisbehavingModel final : public MeasurementModel {
 public:
  Status configure(const Params& p) override {
    fault_ = p.text("fault");
    return Status::ok();
  }
  Outcome linearize(const Sample&, const NavState&, Linearization&) override {
    misbehave(fault_);
    return Outcome::kTooFar;
  }

 private:
  std::string fault_;
};
const ParamSpec kModelParams[] = {{"fault", ParamType::kChoice, "", "none", 0, 0, 0,
                                   "none|segfault|abort|stack_overflow|exit_zero|hang|close_fds_hang", "how to misbehave"}};
const PortDecl kModelIn[] = {{"fix", SampleKind::kPose}};

const ParamSpec kParams[] = {
    {"fault", ParamType::kChoice, "", "none", 0, 0, 0, "none|segfault|abort|stack_overflow|exit_zero|hang|close_fds_hang",
     "how to misbehave"},
    {"in", ParamType::kChoice, "", "configure", 0, 0, 0, "configure|generate", "in which call"}};
const PortDecl kOut[] = {{"truth", SampleKind::kPose}};

}  // namespace

SLVNAV_PLUGIN_LIBRARY("slvnav_test_misbehaving", "0.0.1",
                      slvnav::make_entry<MisbehavingTruth>("misbehaving_truth", "crashes, exits or hangs on purpose")
                          .with_params(kParams).with_outputs(kOut),
                      slvnav::make_entry<MisbehavingModel>("misbehaving_model", "misbehaves in linearize()")
                          .with_params(kModelParams).with_inputs(kModelIn))
