// The `slvnav` program as a user runs it: exit codes and messages.
#include "test_support.hpp"

#include <boost/filesystem.hpp>
#include "cli_support.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <sys/wait.h>
#include <unistd.h>

namespace slvnav::engine {
namespace {

namespace fs = boost::filesystem;

using testing::Outcome;

Outcome slvnav_env(const std::string& env, const std::string& args) { return testing::run_slvnav(env, args); }

Outcome slvnav(const std::string& args) { return slvnav_env("", args); }

std::string good() { return " --plugin-path " + testing::plugin_dir("good"); }

TEST(Cli, HelpAndVersion) {
  EXPECT_EQ(slvnav("--help").code, 0);
  EXPECT_NE(slvnav("--help").output.find("slvnav compare FILE"), std::string::npos);
  const Outcome v = slvnav("--version");
  EXPECT_EQ(v.code, 0);
  EXPECT_NE(v.output.find("SDK ABI"), std::string::npos);
}

TEST(Cli, UsageErrorsExitTwo) {
  EXPECT_EQ(slvnav("frobnicate").code, 2);
  EXPECT_EQ(slvnav("run").code, 2);
  EXPECT_EQ(slvnav("compare x.yaml --threads zero").code, 2);
  EXPECT_EQ(slvnav("compare x.yaml --bogus").code, 2);
}

TEST(Cli, ValidateReportsAllProblemsAndExitsTwo) {
  const Outcome o = slvnav("validate " + testing::data_file("invalid/many_problems.yaml") + good());
  EXPECT_EQ(o.code, 2) << o.output;
  EXPECT_NE(o.output.find("many_problems.yaml:8:1: error: unknown key 'sed'"), std::string::npos) << o.output;
  EXPECT_NE(o.output.find("4 problem(s); nothing was run"), std::string::npos) << o.output;
}

TEST(Cli, ValidateAcceptsAValidFile) {
  const Outcome o = slvnav("validate --dry-run " + testing::data_file("valid/basic.yaml") + good());
  EXPECT_EQ(o.code, 0) << o.output;
  EXPECT_NE(o.output.find("ok (3 scenario nodes producing"), std::string::npos) << o.output;
  EXPECT_NE(o.output.find("4 methods; output folder"), std::string::npos) << o.output;
  const Outcome plain = slvnav("validate " + testing::data_file("valid/basic.yaml") + good());
  EXPECT_EQ(plain.code, 0) << plain.output;
  EXPECT_NE(plain.output.find("ok (3 scenario nodes, 4 methods, checked against the manifests of 1 plugin libraries"),
            std::string::npos)
      << plain.output;
}

TEST(Cli, MissingConfigFileExitsTwo) {
  const Outcome o = slvnav("validate /nonexistent/config.yaml" + good());
  EXPECT_EQ(o.code, 2);
  EXPECT_NE(o.output.find("/nonexistent/config.yaml: error: cannot read the configuration file"), std::string::npos) << o.output;
}

TEST(Cli, PluginLoadFailuresExitThree) {
  for (const char* broken : {"wrong_abi", "bad_fingerprint", "struct_size", "not_a_plugin", "garbage", "duplicate_type",
                             "twice_in_library", "null_param_name"}) {
    const Outcome o = slvnav("validate " + testing::data_file("valid/basic.yaml") + good() + " --plugin-path " +
                             testing::plugin_dir(broken));
    EXPECT_EQ(o.code, 3) << broken << ": " << o.output;
    EXPECT_NE(o.output.find("plugin error: "), std::string::npos) << broken << ": " << o.output;
  }
}

TEST(Cli, PluginPathFromEnvironment) {
  const Outcome o = slvnav_env("SLVNAV_PLUGIN_PATH=" + testing::plugin_dir("good"), "plugins test_truth");
  EXPECT_EQ(o.code, 0) << o.output;
  EXPECT_NE(o.output.find("test_truth (source, slvnav_test_plugins 0.0.1)"), std::string::npos) << o.output;
}

TEST(Cli, PluginsListsParametersWithUnitsAndDefaults) {
  const Outcome o = slvnav("plugins test_truth" + good());
  EXPECT_EQ(o.code, 0) << o.output;
  EXPECT_NE(o.output.find("rate_hz (number) default 100, 1 <= value <= 1000: sample rate"), std::string::npos) << o.output;
  EXPECT_NE(o.output.find("output truth: pose"), std::string::npos) << o.output;
  EXPECT_EQ(slvnav("plugins test_truht" + good()).code, 2);
}

TEST(Cli, CompareWritesTheFolderAndPrintsTheTable) {
  const fs::path out = fs::temp_directory_path() / fs::unique_path("slvnav-cli-%%%%%%");
  const Outcome o = slvnav("compare " + testing::data_file("valid/basic.yaml") + good() + " --out " + out.string());
  EXPECT_EQ(o.code, 0) << o.output;
  EXPECT_NE(o.output.find("RMSE"), std::string::npos);
  EXPECT_NE(o.output.find("Height/m"), std::string::npos);
  EXPECT_NE(o.output.find("dead_reckoning"), std::string::npos);
  EXPECT_TRUE(fs::exists(out / "summary.json"));
  EXPECT_TRUE(fs::exists(out / "fused" / "trajectory.tum"));
  // run needs --method when there are several
  EXPECT_EQ(slvnav("run " + testing::data_file("valid/basic.yaml") + good() + " --out " + out.string()).code, 2);
  EXPECT_EQ(slvnav("run " + testing::data_file("valid/basic.yaml") + good() + " --method fused --out " + out.string()).code, 0);
  fs::remove_all(out);
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p.string(), std::ios::binary);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

void write_text(const fs::path& p, const std::string& text) {
  std::ofstream out(p.string(), std::ios::binary);
  out << text;
}

/// summary.json without the lines that name the configuration file (path and hash), which differ between copies.
std::string summary_without_file(const fs::path& p) {
  std::istringstream in(read_text(p));
  std::string out;
  for (std::string line; std::getline(in, line);)
    if (line.find("\"config_file\"") == std::string::npos && line.find("\"config_hash\"") == std::string::npos)
      out += line + "\n";
  return out;
}

TEST(Cli, RunMisuseExitsTwo) {
  const std::string file = testing::data_file("valid/basic.yaml") + good();
  const Outcome no_seeds = slvnav("compare " + file + " --run 1");
  EXPECT_EQ(no_seeds.code, 2) << no_seeds.output;
  EXPECT_NE(no_seeds.output.find("--run K goes with --seeds N"), std::string::npos) << no_seeds.output;
  const Outcome too_far = slvnav("compare " + file + " --seeds 3 --run 3");
  EXPECT_EQ(too_far.code, 2) << too_far.output;
  EXPECT_NE(too_far.output.find("--run 3 is out of range: with --seeds 3 the runs are 0 to 2"), std::string::npos)
      << too_far.output;
  EXPECT_EQ(slvnav("compare " + file + " --seeds 3 --run -1").code, 2);
  EXPECT_EQ(slvnav("compare " + file + " --seeds 3 --run two").code, 2);
  EXPECT_EQ(slvnav("validate " + file + " --run 0").code, 2);
  EXPECT_NE(slvnav("--help").output.find("--run K"), std::string::npos);
}

/// `--seeds 3 --run 2` is Monte Carlo run 2 alone: its seed is the one montecarlo_runs.csv gives run 2, and its
/// outputs are those of a plain compare of a copy of the file with that seed. The real simulator and INS plugins
/// (from the build's plugin folder) are used so that the seed changes the numbers.
TEST(Cli, RunAloneReproducesOneMonteCarloRun) {
  for (const char* lib : {"slvnav_paper_sim.so", "slvnav_ins.so"})
    if (!fs::exists(std::string(SLVNAV_BINARY_DIR) + "/plugins/" + lib)) GTEST_SKIP() << lib << " not built";
  const fs::path dir = fs::temp_directory_path() / fs::unique_path("slvnav-run-%%%%%%");
  fs::create_directories(dir);
  auto config = [](const std::string& seed) {
    return "schema_version: 1\nseed: " + seed +
           "\nduration_s: 20\noutput: {rate_hz: 10}\nscenario:\n"
           "  truth: {type: paper_trajectory, params: {rate_hz: 50}}\n"
           "  imu: {type: imu_simulator, inputs: {truth: truth}}\n"
           "reference: truth\nmethods:\n"
           "  ins_only:\n    propagator: {type: ins_error_model}\n    imu: imu\n"
           "    initial_state: {attitude_error_deg: [0.1, -0.1, 0.5], position_error_m: [0.1, -0.1, 0.05]}\n";
  };
  write_text(dir / "mc.yaml", config("2019"));
  const Outcome mc = slvnav("compare " + (dir / "mc.yaml").string() + " --seeds 3 --quiet --out " + (dir / "mc").string());
  ASSERT_EQ(mc.code, 0) << mc.output;
  std::string seed2;
  {
    std::istringstream csv(read_text(dir / "mc" / "montecarlo_runs.csv"));
    for (std::string line; std::getline(csv, line);)
      if (line.rfind("2,", 0) == 0) {
        seed2 = line.substr(2, line.find(',', 2) - 2);
        break;
      }
  }
  ASSERT_FALSE(seed2.empty()) << read_text(dir / "mc" / "montecarlo_runs.csv");
  EXPECT_EQ(seed2.find_first_not_of("0123456789"), std::string::npos) << seed2;  // unsigned, never negative

  const Outcome alone = slvnav("compare " + (dir / "mc.yaml").string() + " --seeds 3 --run 2 --out " + (dir / "run2").string());
  ASSERT_EQ(alone.code, 0) << alone.output;
  EXPECT_NE(alone.output.find("Monte Carlo run 2 of 3 alone: seed " + seed2), std::string::npos) << alone.output;
  EXPECT_NE(read_text(dir / "run2" / "summary.json").find("\"seed\": " + seed2 + ","), std::string::npos);
  EXPECT_FALSE(fs::exists(dir / "run2" / "montecarlo_runs.csv"));

  write_text(dir / "copy.yaml", config(seed2));
  const Outcome copy = slvnav("compare " + (dir / "copy.yaml").string() + " --quiet --out " + (dir / "copy").string());
  ASSERT_EQ(copy.code, 0) << copy.output;
  EXPECT_EQ(read_text(dir / "run2" / "table.txt"), read_text(dir / "copy" / "table.txt"));
  EXPECT_EQ(summary_without_file(dir / "run2" / "summary.json"), summary_without_file(dir / "copy" / "summary.json"));
  for (const char* f : {"trajectory.csv", "trajectory.tum", "errors.csv", "updates.csv"})
    EXPECT_EQ(read_text(dir / "run2" / "ins_only" / f), read_text(dir / "copy" / "ins_only" / f)) << f;
  // The seed matters: run 0 (the file's own seed) gives another table.
  const Outcome run0 = slvnav("compare " + (dir / "mc.yaml").string() + " --quiet --out " + (dir / "run0").string());
  ASSERT_EQ(run0.code, 0) << run0.output;
  EXPECT_NE(read_text(dir / "run0" / "table.txt"), read_text(dir / "run2" / "table.txt"));
  fs::remove_all(dir);
}

TEST(Cli, UnwritableOutputExitsOne) {
  const Outcome o = slvnav("compare " + testing::data_file("valid/basic.yaml") + good() + " --out /proc/slvnav-out");
  EXPECT_EQ(o.code, 1) << o.output;
  EXPECT_NE(o.output.find("slvnav: error: cannot"), std::string::npos) << o.output;
}

TEST(Cli, ValidateChecksTheOutputFolder) {
  const Outcome o = slvnav("validate " + testing::data_file("valid/basic.yaml") + good() + " --out /proc/slvnav-out");
  EXPECT_EQ(o.code, 1) << o.output;
  EXPECT_NE(o.output.find("cannot write the output folder '/proc/slvnav-out'"), std::string::npos) << o.output;
}

/// A replay of one of the CSV fixtures with the real csv_io plugin (from the build's plugin folder).
Outcome validate_csv(const std::string& imu_file, const std::string& policy) {
  const fs::path dir = fs::temp_directory_path() / fs::unique_path("slvnav-csv-%%%%%%");
  fs::create_directories(dir);
  const fs::path cfg = dir / "replay.yaml";
  FILE* f = std::fopen(cfg.string().c_str(), "w");
  std::fprintf(f,
               "schema_version: 1\nscenario:\n  imu: {type: imu_csv, params: {path: %s, on_bad_row: %s}}\n"
               "  mocap: {type: mocap_csv, params: {path: %s, format: vicon2gt}}\nreference: mocap\nmethods:\n"
               "  m: {pose_channel: mocap}\n",
               testing::data_file("csv/" + imu_file).c_str(), policy.c_str(), testing::data_file("csv/gt.csv").c_str());
  std::fclose(f);
  const Outcome o = slvnav("validate --dry-run " + cfg.string() + " --out " + (dir / "out").string());
  fs::remove_all(dir);
  return o;
}

TEST(Cli, ValidateCatchesBadCsvData) {
  if (!fs::exists(std::string(SLVNAV_BINARY_DIR) + "/plugins/slvnav_csv_io.so")) GTEST_SKIP() << "csv_io not built";
  struct Case {
    const char* file;
    const char* policy;
    int code;
    const char* message;
  };
  const Case cases[] = {
      {"imu_missing_column.csv", "skip", 1, "imu_missing_column.csv:4: expected 7 columns, found 5"},
      {"imu_non_numeric.csv", "skip", 1, "imu_non_numeric.csv:3: column w_RS_S_y (index 2): 'zero' is not a number"},
      {"imu_empty.csv", "skip", 1, "imu_empty.csv"},
      {"imu_nan.csv", "skip", 0, "imu_nan.csv:3"},
      {"imu_nan.csv", "error", 1, "imu_nan.csv:3"},
      {"imu_backwards.csv", "skip", 0, "imu_backwards.csv:4"},
      {"imu_backwards.csv", "error", 1, "imu_backwards.csv:4"},
      {"imu_repeated.csv", "skip", 0, "imu_repeated.csv:4"},
      {"imu_repeated.csv", "error", 1, "imu_repeated.csv:4"},
  };
  for (const Case& c : cases) {
    const Outcome o = validate_csv(c.file, c.policy);
    EXPECT_EQ(o.code, c.code) << c.file << " " << c.policy << ": " << o.output;
    EXPECT_NE(o.output.find(c.message), std::string::npos) << c.file << " " << c.policy << ": " << o.output;
  }
}

TEST(Cli, RuntimeFailureExitsOneNamingTheNode) {
  const fs::path dir = fs::temp_directory_path() / fs::unique_path("slvnav-fail-%%%%%%");
  fs::create_directories(dir);
  const fs::path cfg = dir / "fail.yaml";
  {
    FILE* f = std::fopen(cfg.string().c_str(), "w");
    std::fputs("schema_version: 1\nscenario:\n  truth: {type: test_truth}\n  bad: {type: test_failing, params: {mode: "
               "generate_throws}}\nreference: truth\nmethods:\n  m: {pose_channel: truth}\n",
               f);
    std::fclose(f);
  }
  const Outcome o = slvnav("compare " + cfg.string() + good() + " --out " + (dir / "out").string());
  EXPECT_EQ(o.code, 1) << o.output;
  EXPECT_NE(o.output.find("bad: generate threw: boom in generate"), std::string::npos) << o.output;
  EXPECT_FALSE(fs::exists(dir / "out"));
  fs::remove_all(dir);
}

// The YAML limits through the program: exit 2 (a configuration error) with file:line:col, nothing run.
TEST(Cli, YamlAliasProblemsAndLimitsExitTwo) {
  const fs::path dir = fs::temp_directory_path() / fs::unique_path("slvnav-yaml-%%%%%%");
  fs::create_directories(dir);
  write_text(dir / "self.yaml", "definitions: &x [*x]\n");
  const Outcome self = slvnav("validate " + (dir / "self.yaml").string() + good());
  EXPECT_EQ(self.code, 2) << self.output;
  EXPECT_NE(self.output.find("self.yaml:1:18: error: the alias '*x' is inside the anchor '&x'"), std::string::npos)
      << self.output;
  write_text(dir / "big.yaml", "schema_version: 1\n");
  const Outcome big = slvnav_env("SLVNAV_MAX_YAML_BYTES=17", "validate " + (dir / "big.yaml").string() + good());
  EXPECT_EQ(big.code, 2) << big.output;
  EXPECT_NE(big.output.find("big.yaml: error: the file is larger than 17 bytes"), std::string::npos) << big.output;
  const Outcome many = slvnav_env("SLVNAV_MAX_YAML_NODES=2", "validate " + (dir / "big.yaml").string() + good());
  EXPECT_EQ(many.code, 2) << many.output;
  EXPECT_NE(many.output.find("big.yaml:1:17: error: the configuration expands to more than 2 values"),
            std::string::npos)
      << many.output;
  const Outcome bad = slvnav_env("SLVNAV_MAX_YAML_NODES=lots", "validate " + (dir / "big.yaml").string() + good());
  EXPECT_EQ(bad.code, 2) << bad.output;
  EXPECT_NE(bad.output.find("SLVNAV_MAX_YAML_NODES: error: 'lots' is not a whole number"), std::string::npos)
      << bad.output;
  fs::remove_all(dir);
}

// `--out ..` removed the parent with the working directory in it; a folder of notes was replaced. Both refused
// before anything runs (exit 1), both left as they were.
TEST(Cli, OutputFoldersNotWrittenBySlvnavAreRefused) {
  const fs::path dir = fs::temp_directory_path() / fs::unique_path("slvnav-refuse-%%%%%%");
  fs::create_directories(dir / "work");
  write_text(dir / "keep.txt", "keep");
  const std::string cd = "cd " + (dir / "work").string() + " &&";
  const Outcome parent = testing::run_slvnav(cd, "compare " + testing::data_file("valid/basic.yaml") + good() +
                                                     " --out ..");
  EXPECT_EQ(parent.code, 1) << parent.output;
  EXPECT_NE(parent.output.find("contains the working directory"), std::string::npos) << parent.output;
  EXPECT_EQ(read_text(dir / "keep.txt"), "keep");
  EXPECT_TRUE(fs::is_directory(dir / "work"));
  const Outcome validate = testing::run_slvnav(cd, "validate " + testing::data_file("valid/basic.yaml") + good() +
                                                       " --out .");
  EXPECT_EQ(validate.code, 1) << validate.output;
  EXPECT_NE(validate.output.find("is the working directory"), std::string::npos) << validate.output;
  fs::create_directories(dir / "notes");
  write_text(dir / "notes" / "todo.txt", "mine");
  const Outcome notes = slvnav("compare " + testing::data_file("valid/basic.yaml") + good() + " --out " +
                               (dir / "notes").string());
  EXPECT_EQ(notes.code, 1) << notes.output;
  EXPECT_NE(notes.output.find("exists and was not written by slvnav"), std::string::npos) << notes.output;
  EXPECT_EQ(notes.output.find("RMSE"), std::string::npos) << "ran before refusing: " << notes.output;
  EXPECT_EQ(read_text(dir / "notes" / "todo.txt"), "mine");
  EXPECT_FALSE(fs::exists(dir / "notes" / "summary.json"));
  fs::remove_all(dir);
}

/// A stand-in for the plot script (python3-matplotlib need not be installed): `body` runs after it has written
/// its arguments to <dir>/figures/args.txt, one per line.
fs::path fake_plot_script(const fs::path& dir, const std::string& body) {
  const fs::path script = dir / "fake_plot.py";
  write_text(script, "import os, sys\nos.makedirs(os.path.join(sys.argv[1], 'figures'))\n"
                     "open(os.path.join(sys.argv[1], 'figures', 'args.txt'), 'w').write('\\n'.join(sys.argv[1:]))\n"
                     "print('written to stdout, which goes to /dev/null')\n" + body + "\n");
  return script;
}

// The plot script was started through the shell with single-quoted paths: an output folder named
// x';touch INJECTED;'y ran `touch INJECTED`. Now it gets the name as one argument and no shell sees it.
TEST(Cli, FiguresRunNoShellCommandFromAFolderName) {
  if (!fs::exists("/usr/bin/python3")) GTEST_SKIP() << "no /usr/bin/python3";
  const fs::path dir = fs::temp_directory_path() / fs::unique_path("slvnav-inject-%%%%%%");
  fs::create_directories(dir);
  const fs::path script = fake_plot_script(dir, "");
  const std::string name = "x';touch INJECTED;'y";
  const Outcome o = testing::run_slvnav("cd " + dir.string() + " && SLVNAV_PLOT_SCRIPT=" + script.string(),
                                        "compare " + testing::data_file("valid/basic.yaml") + good() +
                                            " --figures --quiet --out \"" + name + "\"");
  EXPECT_EQ(o.code, 0) << o.output;
  EXPECT_FALSE(fs::exists(dir / "INJECTED"));
  std::vector<std::string> names;
  for (fs::directory_iterator it(dir), end; it != end; ++it) names.push_back(it->path().filename().string());
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"fake_plot.py", name})) << "a file was created by a command";
  const std::string args = read_text(dir / name / "figures" / "args.txt");
  EXPECT_EQ(args.find('\n'), std::string::npos) << "more than one argument: " << args;
  EXPECT_NE(args.find("/." + name + ".tmp-"), std::string::npos) << args;  // the staged folder, name intact
  EXPECT_EQ(o.output.find("written to stdout"), std::string::npos) << o.output;
  fs::remove_all(dir);
}

// A failing script: its exit status or signal is reported, and the output folder is not written.
TEST(Cli, FiguresFailureReportsTheExitStatusOrSignal) {
  if (!fs::exists("/usr/bin/python3")) GTEST_SKIP() << "no /usr/bin/python3";
  const fs::path dir = fs::temp_directory_path() / fs::unique_path("slvnav-plotfail-%%%%%%");
  fs::create_directories(dir);
  const struct {
    const char* body;
    const char* message;
  } cases[] = {{"sys.exit(3)", "exited with status 3); the output folder was not written"},
               {"os.kill(os.getpid(), 9)", "was killed by signal 9 (Killed)); the output folder was not written"}};
  for (const auto& c : cases) {
    const fs::path script = fake_plot_script(dir, c.body);
    const Outcome o = slvnav_env("SLVNAV_PLOT_SCRIPT=" + script.string(),
                                 "compare " + testing::data_file("valid/basic.yaml") + good() +
                                     " --figures --quiet --out " + (dir / "out").string());
    EXPECT_EQ(o.code, 1) << o.output;
    EXPECT_NE(o.output.find(c.message), std::string::npos) << o.output;
    EXPECT_NE(o.output.find(script.string()), std::string::npos) << o.output;
    EXPECT_FALSE(fs::exists(dir / "out"));
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace slvnav::engine
