// The supervisor (supervisor.hpp) through the `slvnav` program: a plugin that crashes, ends the process or hangs in
// configure or generate, or whose static initialiser crashes, is named with its library, type, node and call, and
// the command exits 4; `validate` without --dry-run runs no plugin code beyond loading what the file names.
// Fixtures: tests/engine/plugins/misbehaving.cpp and static_init.cpp.
#include "test_support.hpp"

#include "cli_support.hpp"

#include <boost/filesystem.hpp>
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <sstream>
#include <string>

namespace slvnav::engine {
namespace {

namespace fs = boost::filesystem;
using testing::Outcome;

// Under AddressSanitizer a SIGSEGV is caught and reported by ASan, which then aborts (CI: abort_on_error=1) or
// exits, and LeakSanitizer may turn an exit status into its own: the tests then check the naming, not the signal.
#if defined(__SANITIZE_ADDRESS__)
constexpr bool kSanitized = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr bool kSanitized = true;
#else
constexpr bool kSanitized = false;
#endif
#else
constexpr bool kSanitized = false;
#endif

std::string paths() {
  return " --plugin-path " + testing::plugin_dir("good") + " --plugin-path " + testing::plugin_dir("misbehaving");
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p.string(), std::ios::binary);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

class Supervisor : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / fs::unique_path("slvnav-supervisor-%%%%%%");
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  /// A graph whose reference is the misbehaving source, with `fault` in `call`.
  std::string config(const std::string& fault, const std::string& call) {
    const fs::path file = dir_ / (fault + "_" + call + ".yaml");
    std::ofstream(file.string()) << "schema_version: 1\nseed: 1\nscenario:\n"
                                 << "  truth: {type: misbehaving_truth, params: {fault: " << fault << ", in: " << call
                                 << "}}\n  imu: {type: test_imu, inputs: {truth: truth}}\nreference: truth\n"
                                 << "methods:\n  dead_reckoning: {propagator: {type: test_propagator}, imu: imu}\n";
    return file.string();
  }

  fs::path dir_;
};

/// The first line of the verdict: "slvnav: plugin <library> (type <type>, node '<node>') ...".
const std::string kNamed = "slvnav: plugin slvnav_test_misbehaving (type misbehaving_truth, node 'truth') ";

TEST_F(Supervisor, ValidateConfiguresAndRunsNothing) {
  // The node would crash in configure and in generate: plain validate must not reach either.
  for (const char* call : {"configure", "generate"}) {
    const Outcome o = testing::run_slvnav("", "validate " + config("segfault", call) + paths() + " --out " +
                                                  (dir_ / "out").string());
    EXPECT_EQ(o.code, 0) << o.output;
    EXPECT_NE(o.output.find("ok (2 scenario nodes, 1 methods, checked against the manifests of 2 plugin libraries"),
              std::string::npos)
        << o.output;
    EXPECT_NE(o.output.find("no plugin was configured or run: --dry-run does that"), std::string::npos) << o.output;
  }
  // The same file without the fault passes the dry run too: the fixture itself is a valid source.
  const Outcome dry = testing::run_slvnav("", "validate --dry-run " + config("none", "configure") + paths() +
                                                  " --out " + (dir_ / "out").string());
  EXPECT_EQ(dry.code, 0) << dry.output;
  EXPECT_NE(dry.output.find("ok (2 scenario nodes producing"), std::string::npos) << dry.output;
}

TEST_F(Supervisor, CrashOrExitInAPluginCallIsNamedAndExitsFour) {
  struct Case {
    const char* fault;
    const char* verdict;            ///< without a sanitizer
    const char* sanitized_verdict;  ///< what stays true under ASan/LSan
  };
  const Case cases[] = {
      {"segfault", "crashed with SIGSEGV (Segmentation fault)", "crashed with SIG"},
      {"abort", "crashed with SIGABRT (Aborted)", "crashed with SIG"},
      {"stack_overflow", "crashed with SIGSEGV (Segmentation fault)", "crashed with SIG"},
      {"exit_zero", "ended the process with exit status 0 ", "ended the process with exit status "},
  };
  for (const Case& c : cases) {
    for (const char* call : {"configure", "generate"}) {
      for (const char* command : {"validate --dry-run", "run"}) {
        const std::string what = std::string(c.fault) + " in " + call + ", " + command;
        const Outcome o = testing::run_slvnav("", std::string(command) + " " + config(c.fault, call) + paths() +
                                                      " --quiet --out " + (dir_ / "out").string());
        EXPECT_EQ(o.code, 4) << what << ": " << o.output;
        const std::string expected = kNamed + (kSanitized ? c.sanitized_verdict : c.verdict);
        EXPECT_NE(o.output.find(expected), std::string::npos) << what << ": " << o.output;
        EXPECT_NE(o.output.find(std::string(" in ") + call), std::string::npos) << what << ": " << o.output;
        EXPECT_NE(o.output.find("(library " + testing::plugin_dir("misbehaving") + "/"), std::string::npos)
            << what << ": " << o.output;
        EXPECT_FALSE(fs::exists(dir_ / "out")) << what;
      }
    }
  }
}

TEST_F(Supervisor, CrashOrHangOnAMethodThreadIsNamed) {
  // Two methods on two threads; the fused one's measurement model misbehaves in linearize() while the other thread
  // may be inside one of its own calls (a stack overflow there needs the alternate signal stack the supervisor
  // gives each thread).
  for (const char* fault : {"segfault", "abort", "stack_overflow", "hang"}) {
    const fs::path file = dir_ / (std::string("model_") + fault + ".yaml");
    std::ofstream(file.string())
        << "schema_version: 1\nseed: 1\nscenario:\n"
        << "  truth: {type: test_truth, params: {rate_hz: 100, duration_s: 5}}\n"
        << "  imu: {type: test_imu, inputs: {truth: truth}}\n"
        << "  fixes: {type: test_fix, inputs: {truth: truth.truth}, params: {every: 10}}\nreference: truth\n"
        << "methods:\n  dead_reckoning: {propagator: {type: test_propagator}, imu: imu}\n"
        << "  fused:\n    propagator: {type: test_propagator}\n    imu: imu\n    filter: {type: test_kf}\n"
        << "    score_against_aiding_source: true\n"
        << "    aiding: [{channel: fixes, model: {type: misbehaving_model, params: {fault: " << fault << "}}}]\n";
    const Outcome o = testing::run_slvnav("", "compare " + file.string() + paths() +
                                                  " --threads 2 --quiet --plugin-timeout 1 --out " +
                                                  (dir_ / "out").string());
    EXPECT_EQ(o.code, 4) << fault << ": " << o.output;
    const std::string named = "plugin slvnav_test_misbehaving (type misbehaving_model, node 'fused aiding[0] (fixes)') ";
    const std::string f = fault;
    const std::string verdict = f == "hang"     ? "hung in linearize: no return within 1 s"
                                : kSanitized    ? "crashed with SIG"
                                : f == "abort" ? "crashed with SIGABRT (Aborted) in linearize"
                                                : "crashed with SIGSEGV (Segmentation fault) in linearize";
    EXPECT_NE(o.output.find("slvnav: " + named + verdict), std::string::npos) << fault << ": " << o.output;
    // The fault handler knows the crashing thread: the other method's call, if one was in progress, is not named.
    if (f != "hang") {
      EXPECT_EQ(o.output.find("type test_propagator"), std::string::npos) << fault << ": " << o.output;
    }
    EXPECT_FALSE(fs::exists(dir_ / "out")) << fault;
  }
}

TEST_F(Supervisor, WhatWasPrintedBeforeACrashReachesAPipe) {
  // stdout into a pipe is block-buffered by default: a worker killed by a plugin's fault took what it had printed
  // with it. The line that `--run` prints before the runs must reach the pipe (cli_support.hpp reads one) before
  // the supervisor's verdict, with and without the supervisor.
  const fs::path file = dir_ / "print_then_crash.yaml";
  std::ofstream(file.string())
      << "schema_version: 1\nseed: 1\nscenario:\n"
      << "  truth: {type: test_truth, params: {rate_hz: 100, duration_s: 2}}\n"
      << "  imu: {type: test_imu, inputs: {truth: truth}}\n"
      << "  fixes: {type: test_fix, inputs: {truth: truth.truth}, params: {every: 10}}\nreference: truth\n"
      << "methods:\n  fused:\n    propagator: {type: test_propagator}\n    imu: imu\n    filter: {type: test_kf}\n"
      << "    score_against_aiding_source: true\n"
      << "    aiding: [{channel: fixes, model: {type: misbehaving_model, params: {fault: segfault}}}]\n";
  for (const char* supervisor : {"", " --no-supervisor"}) {
    const Outcome o = testing::run_slvnav("", "compare " + file.string() + paths() + " --seeds 3 --run 1" +
                                                  supervisor + " --out " + (dir_ / "out").string());
    EXPECT_NE(o.code, 0) << supervisor << ": " << o.output;
    EXPECT_NE(o.output.find("Monte Carlo run 1 of 3 alone: seed "), std::string::npos) << supervisor << ": " << o.output;
  }
}

TEST_F(Supervisor, AReaderThatStopsEarlyDoesNotKillTheCommand) {
  // Line-buffered, a listing meets a closed pipe while it still writes; SIGPIPE is ignored, so the command ends
  // normally (exit 0 under pipefail), with and without the supervisor.
  for (const char* supervisor : {"", " --no-supervisor"}) {
    const std::string cmd = std::string("bash -o pipefail -c '") + SLVNAV_EXE + " plugins --all" + supervisor +
                            " | head -c 1 >/dev/null'";
    const int status = std::system(cmd.c_str());
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << cmd << ": status " << status;
  }
}

TEST_F(Supervisor, WithoutTheSupervisorACrashIsUnnamed) {
  // What the supervisor is for: the same crash in one process ends slvnav by the signal (or a sanitizer's abort),
  // with no word of the plugin.
  const Outcome o = testing::run_slvnav("", "run " + config("segfault", "configure") + paths() +
                                                " --quiet --no-supervisor --out " + (dir_ / "out").string());
  EXPECT_NE(o.code, 0) << o.output;
  EXPECT_NE(o.code, 4) << o.output;
  EXPECT_EQ(o.output.find("slvnav: plugin"), std::string::npos) << o.output;
  EXPECT_FALSE(fs::exists(dir_ / "out"));
}

TEST_F(Supervisor, HangIsKilledAfterThePluginTimeout) {
  // close_fds_hang: the plugin closes the supervisor's pipe first, so that only the polled status and the call
  // slots tell the supervisor what goes on.
  for (const char* fault : {"hang", "close_fds_hang"}) {
    for (const char* call : {"configure", "generate"}) {
      const std::string what = std::string(fault) + " in " + call;
      const auto start = std::chrono::steady_clock::now();
      const Outcome o = testing::run_slvnav("", "run " + config(fault, call) + paths() +
                                                    " --quiet --plugin-timeout 1 --out " + (dir_ / "out").string());
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      EXPECT_EQ(o.code, 4) << what << ": " << o.output;
      EXPECT_NE(o.output.find(kNamed + "hung in " + call +
                              ": no return within 1 s (--plugin-timeout), so it was killed"),
                std::string::npos)
          << what << ": " << o.output;
      EXPECT_LT(seconds, 30.0) << what;
    }
  }
  EXPECT_EQ(testing::run_slvnav("", "run x.yaml --plugin-timeout soon").code, 2);
  EXPECT_EQ(testing::run_slvnav("", "run x.yaml --dry-run").code, 2);  // --dry-run goes with validate
  EXPECT_EQ(testing::run_slvnav("", "run x.yaml --plugin-timeout 5 --no-supervisor").code, 2);
}

TEST_F(Supervisor, CrashLeavesThePreviousOutputAsItWas) {
  const fs::path out = dir_ / "out";
  const Outcome good = testing::run_slvnav("", "run " + config("none", "generate") + paths() + " --quiet --out " +
                                                   out.string());
  ASSERT_EQ(good.code, 0) << good.output;
  const std::string before = read_text(out / "summary.json");
  ASSERT_FALSE(before.empty());
  const Outcome bad = testing::run_slvnav("", "run " + config("segfault", "generate") + paths() + " --quiet --out " +
                                                  out.string());
  EXPECT_EQ(bad.code, 4) << bad.output;
  EXPECT_NE(bad.output.find("an existing output folder keeps its previous result"), std::string::npos) << bad.output;
  EXPECT_EQ(read_text(out / "summary.json"), before);
}

TEST_F(Supervisor, CrashInAStaticInitialiserIsNamed) {
  // The folder has no plugin index, so every library in it is loaded (plugin_registry.hpp), this one too.
  const Outcome o = testing::run_slvnav("SLVNAV_TEST_STATIC_INIT_CRASH=1",
                                        "validate " + testing::data_file("valid/basic.yaml") + " --plugin-path " +
                                            testing::plugin_dir("good") + " --plugin-path " +
                                            testing::plugin_dir("static_init"));
  EXPECT_EQ(o.code, 4) << o.output;
  EXPECT_NE(o.output.find("slvnav: plugin library " + testing::plugin_dir("static_init") + "/"), std::string::npos)
      << o.output;
  EXPECT_NE(o.output.find(kSanitized ? "crashed with SIG" : "crashed with SIGSEGV (Segmentation fault)"), std::string::npos)
      << o.output;
  EXPECT_NE(o.output.find(" while loading (its static initialisers or its manifest functions)"), std::string::npos)
      << o.output;
}

TEST_F(Supervisor, HangInAStaticInitialiserIsKilledAfterThePluginTimeout) {
  const Outcome o = testing::run_slvnav("SLVNAV_TEST_STATIC_INIT_HANG=1",
                                        "validate " + testing::data_file("valid/basic.yaml") + " --plugin-path " +
                                            testing::plugin_dir("good") + " --plugin-path " +
                                            testing::plugin_dir("static_init") + " --plugin-timeout 1");
  EXPECT_EQ(o.code, 4) << o.output;
  EXPECT_NE(o.output.find("slvnav: plugin library " + testing::plugin_dir("static_init") + "/"), std::string::npos)
      << o.output;
  EXPECT_NE(o.output.find(" hung while loading (its static initialisers or its manifest functions): no return "
                          "within 1 s (--plugin-timeout), so it was killed"),
            std::string::npos)
      << o.output;
}

TEST_F(Supervisor, CrashInAStaticDestructorIsNamed) {
  // `plugins` loads every library and unloads them when its registry ends, before the command completes.
  const Outcome o = testing::run_slvnav("SLVNAV_TEST_STATIC_FINI_CRASH=1",
                                        "plugins --plugin-path " + testing::plugin_dir("static_init"));
  EXPECT_EQ(o.code, 4) << o.output;
  EXPECT_NE(o.output.find("slvnav: plugin library " + testing::plugin_dir("static_init") + "/"), std::string::npos)
      << o.output;
  EXPECT_NE(o.output.find(" while unloading (its static destructors)"), std::string::npos) << o.output;
}

TEST_F(Supervisor, ValidateLoadsNoLibraryTheFileDoesNotName) {
  // An indexed copy of the static_init folder: its library offers a type that basic.yaml does not use.
  const fs::path folder = dir_ / "plugins";
  fs::create_directories(folder);
  for (fs::directory_iterator it(testing::plugin_dir("static_init")), end; it != end; ++it)
    if (it->path().extension() == ".so") fs::copy_file(it->path(), folder / it->path().filename());
  const Outcome index = testing::run_slvnav("", "plugins --write-index " + folder.string());
  ASSERT_EQ(index.code, 0) << index.output;
  const fs::path marker = dir_ / "static_init_ran";
  const std::string env = "SLVNAV_TEST_STATIC_INIT_FILE=" + marker.string() + " SLVNAV_TEST_STATIC_INIT_CRASH=1";
  const std::string args = testing::data_file("valid/basic.yaml") + " --plugin-path " + testing::plugin_dir("good") +
                           " --plugin-path " + folder.string() + " --out " + (dir_ / "out").string();
  for (const char* command : {"validate ", "validate --dry-run "}) {
    const Outcome o = testing::run_slvnav(env, command + args);
    EXPECT_EQ(o.code, 0) << command << o.output;
    EXPECT_FALSE(fs::exists(marker)) << command << ": the library's static initialiser ran";
  }
  // The marker works: `plugins` loads every library, this one's initialiser writes it (and, told to, crashes).
  const Outcome all = testing::run_slvnav("SLVNAV_TEST_STATIC_INIT_FILE=" + marker.string(), "plugins --plugin-path " + folder.string());
  EXPECT_EQ(all.code, 0) << all.output;
  EXPECT_TRUE(fs::exists(marker));
}

}  // namespace
}  // namespace slvnav::engine
