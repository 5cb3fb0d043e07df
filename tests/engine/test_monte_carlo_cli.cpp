// `slvnav compare --seeds N`: every seed's comparison runs exactly once (run 0, the file's own seed, is the output
// folder's comparison too, not a second run of the same seed). The test plugin test_truth appends a line to
// $SLVNAV_TEST_START_LOG each time a scenario starts it.
#include "test_support.hpp"

#include "cli_support.hpp"

#include <boost/filesystem.hpp>
#include <gtest/gtest.h>

#include <fstream>
#include <string>

namespace slvnav::engine {
namespace {

namespace fs = boost::filesystem;

struct Counted {
  testing::Outcome outcome;
  int scenario_runs = 0;
  fs::path out;
};

Counted compare_counting_scenarios(const std::string& args) {
  const fs::path tmp = fs::temp_directory_path() / fs::unique_path("slvnav-mc-%%%%%%%%");
  fs::create_directories(tmp);
  Counted c;
  c.out = tmp / "out";
  const fs::path log = tmp / "starts.log";
  c.outcome = testing::run_slvnav("SLVNAV_TEST_START_LOG=" + log.string(),
                                  "compare " + testing::data_file("valid/basic.yaml") + " --plugin-path " +
                                      testing::plugin_dir("good") + " --quiet --out " + c.out.string() + " " + args);
  std::ifstream in(log.string());
  std::string line;
  while (std::getline(in, line)) c.scenario_runs += line == "test_truth start" ? 1 : 0;
  return c;
}

TEST(MonteCarloCli, EverySeedRunsOnce) {
  for (int n : {1, 3}) {
    for (const char* threads : {"1", "2"}) {
      const Counted c = compare_counting_scenarios("--seeds " + std::to_string(n) + " --threads " + threads);
      EXPECT_EQ(c.outcome.code, 0) << c.outcome.output;
      EXPECT_EQ(c.scenario_runs, n) << "--seeds " << n << " --threads " << threads;
      EXPECT_TRUE(fs::exists(c.out / "montecarlo_runs.csv"));
      EXPECT_TRUE(fs::exists(c.out / "summary.json"));
      fs::remove_all(c.out.parent_path());
    }
  }
}

TEST(MonteCarloCli, APlainCompareAndARunAloneRunOneScenario) {
  for (const char* args : {"", "--seeds 3 --run 2"}) {
    const Counted c = compare_counting_scenarios(args);
    EXPECT_EQ(c.outcome.code, 0) << c.outcome.output;
    EXPECT_EQ(c.scenario_runs, 1) << args;
    fs::remove_all(c.out.parent_path());
  }
}

/// Run 0 of a Monte Carlo is the plain compare: the same output folder, byte for byte, beside the montecarlo files.
TEST(MonteCarloCli, RunZeroWritesThePlainComparison) {
  const Counted plain = compare_counting_scenarios("");
  const Counted mc = compare_counting_scenarios("--seeds 2");
  ASSERT_EQ(plain.outcome.code, 0) << plain.outcome.output;
  ASSERT_EQ(mc.outcome.code, 0) << mc.outcome.output;
  auto read = [](const fs::path& p) {
    std::ifstream in(p.string(), std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  };
  int compared = 0;
  for (fs::recursive_directory_iterator it(plain.out), end; it != end; ++it) {
    if (!fs::is_regular_file(it->path())) continue;
    const fs::path rel = it->path().lexically_relative(plain.out);
    EXPECT_EQ(read(it->path()), read(mc.out / rel)) << rel;
    ++compared;
  }
  EXPECT_GT(compared, 4);
  fs::remove_all(plain.out.parent_path());
  fs::remove_all(mc.out.parent_path());
}

}  // namespace
}  // namespace slvnav::engine
