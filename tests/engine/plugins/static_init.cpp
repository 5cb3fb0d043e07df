// A library whose static initialiser does what its environment says, for the supervisor's tests
// (test_supervisor.cpp): SLVNAV_TEST_STATIC_INIT_FILE names a file it appends a line to (proof that its code ran),
// SLVNAV_TEST_STATIC_INIT_CRASH makes it crash with SIGSEGV, SLVNAV_TEST_STATIC_INIT_HANG makes it never return,
// SLVNAV_TEST_STATIC_FINI_CRASH makes its static destructor crash when it is unloaded. Without any it is a valid, inert plugin, so that the
// build and `slvnav plugins --write-index` can load it.
#include <slvnav/slvnav.hpp>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <sys/resource.h>
#include <thread>

namespace {

using namespace slvnav;

const int kInitialised = [] {
  if (const char* path = std::getenv("SLVNAV_TEST_STATIC_INIT_FILE")) {
    if (std::FILE* f = std::fopen(path, "a")) {
      std::fputs("static initialiser ran\n", f);
      std::fclose(f);
    }
  }
  if (std::getenv("SLVNAV_TEST_STATIC_INIT_CRASH") != nullptr) {
    const rlimit no_core{0, 0};  // no core files in the build tree
    ::setrlimit(RLIMIT_CORE, &no_core);
    volatile std::uintptr_t address = 16;
    *reinterpret_cast<volatile int*>(address) = 1;
  }
  if (std::getenv("SLVNAV_TEST_STATIC_INIT_HANG") != nullptr)
    for (;;) std::this_thread::sleep_for(std::chrono::seconds(1));
  return 1;
}();

/// Crashes when the library is unloaded (its static destructors run in dlclose()) if SLVNAV_TEST_STATIC_FINI_CRASH
/// was set when it was loaded.
struct CrashOnUnload {
  bool armed = std::getenv("SLVNAV_TEST_STATIC_FINI_CRASH") != nullptr;
  ~CrashOnUnload() {
    if (!armed) return;
    const rlimit no_core{0, 0};
    ::setrlimit(RLIMIT_CORE, &no_core);
    volatile std::uintptr_t address = 16;
    *reinterpret_cast<volatile int*>(address) = 1;
  }
} g_crash_on_unload;

class StaticInitSource final : public MeasurementSource {
 public:
  Status configure(const Params&) override { return kInitialised == 1 ? Status::ok() : Status::error("not initialised"); }
};
const PortDecl kOut[] = {{"imu", SampleKind::kImu}};

}  // namespace

SLVNAV_PLUGIN_LIBRARY("slvnav_test_static_init", "0.0.1",
                      slvnav::make_entry<StaticInitSource>("static_init_source", "runs code when loaded")
                          .with_outputs(kOut))
