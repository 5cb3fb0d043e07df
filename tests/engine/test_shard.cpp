// Sharded Monte Carlo (shard.hpp, slurm.hpp): `compare --seeds N --shard i/M` then `slvnav merge` gives the folder
// of `compare --seeds N` byte for byte; merge refuses shards that do not make one Monte Carlo, naming the file and
// key; the options are checked; the scripts `slvnav slurm --print` writes, run by hand as Slurm would run them,
// give the same folder. The Slurm cluster itself is tests/slurm.
#include "cli_support.hpp"

#include <slvnav/engine/shard.hpp>

#include <boost/filesystem.hpp>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <string>

namespace slvnav::engine {
namespace {

namespace fs = boost::filesystem;
using testing::Outcome;
using testing::run_slvnav;

std::string read(const fs::path& p) {
  std::ifstream in(p.string(), std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void write(const fs::path& p, const std::string& text) {
  std::ofstream out(p.string(), std::ios::binary | std::ios::trunc);
  out << text;
}

/// Every regular file under `dir` (relative path -> bytes).
std::map<std::string, std::string> files(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (fs::recursive_directory_iterator it(dir), end; it != end; ++it)
    if (fs::is_regular_file(it->status())) out[fs::relative(it->path(), dir).string()] = read(it->path());
  return out;
}

void expect_same_folders(const fs::path& a, const fs::path& b) {
  const auto fa = files(a), fb = files(b);
  ASSERT_GT(fa.size(), 10u) << a;  // run 0's outputs and the Monte Carlo files, not an empty folder
  for (const auto& [name, bytes] : fa) {
    const auto it = fb.find(name);
    ASSERT_NE(it, fb.end()) << name << " is in " << a << " but not in " << b;
    EXPECT_TRUE(it->second == bytes) << name << " differs between " << a << " and " << b;
  }
  for (const auto& [name, bytes] : fb) EXPECT_EQ(fa.count(name), 1u) << name << " is only in " << b;
}

class ShardTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fs::temp_directory_path() / fs::unique_path("slvnav-shard-%%%%%%%%"));
    fs::create_directories(*dir_);
    // The paper's five methods on the first 20 s of its flight: every kind of method, a short run.
    write(*dir_ / "short.yaml",
          "include: " + std::string(SLVNAV_SOURCE_DIR) + "/config/paper/compare.yaml\nduration_s: 20\n");
    const Outcome single = run_slvnav("", "compare " + config() + " --seeds 5 --quiet --out " + path("single"));
    ASSERT_EQ(single.code, 0) << single.output;
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
  }
  static std::string config() { return (*dir_ / "short.yaml").string(); }
  static std::string path(const std::string& name) { return (*dir_ / name).string(); }
  static Outcome shard(int i, int m, const std::string& out, const std::string& extra = "") {
    return run_slvnav("", "compare " + config() + " --seeds 5 --shard " + std::to_string(i) + "/" +
                              std::to_string(m) + " --quiet --out " + out + " " + extra);
  }
  static fs::path* dir_;
};
fs::path* ShardTest::dir_ = nullptr;

TEST_F(ShardTest, ShardsMergeIntoTheSingleRunsFolderByteForByte) {
  for (int m : {1, 2, 5}) {
    std::string dirs;
    for (int i = m - 1; i >= 0; --i) {  // given to merge in any order
      const std::string out = path("m" + std::to_string(m) + "_s" + std::to_string(i));
      // The threads do not change a byte: one shard on two.
      const Outcome o = shard(i, m, out, i == 0 ? "--threads 2" : "--threads 1");
      ASSERT_EQ(o.code, 0) << o.output;
      EXPECT_TRUE(fs::exists(fs::path(out) / kShardFileName));
      // Only shard 0 holds run 0's outputs.
      EXPECT_EQ(fs::exists(fs::path(out) / "summary.json"), i == 0) << out;
      dirs += " " + out;
    }
    const std::string merged = path("merged_" + std::to_string(m));
    const Outcome o = run_slvnav("", "merge" + dirs + " --out " + merged);
    ASSERT_EQ(o.code, 0) << o.output;
    EXPECT_NE(o.output.find("RMSE, median [p25, p75] of 5 runs"), std::string::npos) << o.output;
    EXPECT_FALSE(fs::exists(fs::path(merged) / kShardFileName));
    expect_same_folders(path("single"), merged);
  }
}

TEST_F(ShardTest, MergeRefusesWhatIsNotOneMonteCarloNamingFileAndKey) {
  for (int i = 0; i < 3; ++i) ASSERT_EQ(shard(i, 3, path("r_s" + std::to_string(i))).code, 0);
  const std::string s0 = path("r_s0"), s1 = path("r_s1"), s2 = path("r_s2");
  const auto refused = [&](const std::string& args, const std::string& message) {
    const Outcome o = run_slvnav("", "merge " + args + " --out " + path("refused"));
    EXPECT_EQ(o.code, 1) << args << "\n" << o.output;
    EXPECT_NE(o.output.find(message), std::string::npos) << args << "\n" << o.output;
    EXPECT_FALSE(fs::exists(path("refused"))) << "nothing is written when merge refuses";
  };
  refused(s0 + " " + s2, "shard(s) 1 of 3");
  refused(s0 + " " + s1 + " " + s1 + " " + s2, "is given twice");
  refused(s0 + " " + s1 + " " + path("nowhere"), "not a folder");
  fs::create_directories(path("empty"));
  refused(s0 + " " + s1 + " " + path("empty"), "cannot be read");

  // A shard of another Monte Carlo (another N): same file, other runs.
  const Outcome other = run_slvnav("", "compare " + config() + " --seeds 4 --shard 2/3 --quiet --out " + path("other"));
  ASSERT_EQ(other.code, 0) << other.output;
  refused(s0 + " " + s1 + " " + path("other"), "shards of one Monte Carlo only");

  // A damaged file: the key is named.
  fs::create_directories(path("damaged"));
  std::string text = read(fs::path(s2) / kShardFileName);
  const std::size_t at = text.find("\"accepted\":");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, std::strlen("\"accepted\":"), "\"accepted\":\"many\",\"was\":");
  write(fs::path(path("damaged")) / kShardFileName, text);
  refused(s0 + " " + s1 + " " + path("damaged"), "key 'run_results[0].methods[0].accepted': not a non-negative whole number");
  write(fs::path(path("damaged")) / kShardFileName, "{\"format\": ");
  refused(s0 + " " + s1 + " " + path("damaged"), "not valid JSON");
}

TEST_F(ShardTest, ShardAndSlurmOptionsAreChecked) {
  const auto usage = [&](const std::string& args, const std::string& message) {
    const Outcome o = run_slvnav("", args);
    EXPECT_EQ(o.code, 2) << args << "\n" << o.output;
    EXPECT_NE(o.output.find(message), std::string::npos) << args << "\n" << o.output;
  };
  const std::string c = config();
  for (const char* bad : {"3/3", "1/0", "x/2", "-1/2", "1/", "1/2/3", "1/100001"})
    usage("compare " + c + " --seeds 5 --shard " + bad, "--shard needs i/M");
  usage("compare " + c + " --shard 0/2", "--shard i/M goes with compare --seeds N");
  usage("run " + c + " --seeds 5 --shard 0/2", "goes with compare");
  usage("compare " + c + " --seeds 5 --shard 0/6", "a shard would have no run");
  usage("compare " + c + " --seeds 5 --run 1 --shard 0/2", "--shard does not go with --run");
  usage("slurm " + c + " --seeds 5", "slurm needs --seeds N and --shards M");
  usage("slurm " + c + " --seeds 5 --shards 6", "a shard would have no run");
  usage("compare " + c + " --partition x", "--partition goes with slurm");
  usage("merge", "merge needs the output folders of the shards");
  usage("compare " + c + " --slurm", "--slurm goes with tune");
  usage("tune " + c + " --slurm --print", "--print goes with slurm");
  usage("tune " + c + " --shards 2", "--shards goes with slurm (or tune --slurm)");
  usage("validate " + c + " --method kf", "--method goes with run or compare");
}

TEST_F(ShardTest, SlurmScriptsRunAsSlurmWouldRunThemGiveTheMergedFolder) {
  // `slvnav slurm --print` writes the two scripts and submits nothing; run here with bash as the array's tasks
  // and the dependent job (SLURM_ARRAY_TASK_ID set, #SBATCH lines being comments to bash).
  const std::string out = path("slurm_out");
  const Outcome o = run_slvnav("", "slurm " + config() + " --seeds 5 --shards 2 --out " + out +
                                       " --print --partition debug --time 0:10:00 --sbatch-option --mem=1G");
  ASSERT_EQ(o.code, 0) << o.output;
  const fs::path work = out + "_slurm";
  const std::string array = read(work / "shard_array.sbatch"), merge = read(work / "merge.sbatch");
  for (const char* line : {"#SBATCH --array=0-1\n", "#SBATCH --partition=debug\n", "#SBATCH --time=0:10:00\n",
                           "#SBATCH --mem=1G\n", "--shard \"${SLURM_ARRAY_TASK_ID}/2\""})
    EXPECT_NE(array.find(line), std::string::npos) << line << "\n" << array;
  EXPECT_NE(merge.find(" merge "), std::string::npos) << merge;
  EXPECT_NE(o.output.find("--dependency=afterok:"), std::string::npos) << o.output;
  for (int i = 0; i < 2; ++i) {
    const std::string cmd = "cd / && SLURM_ARRAY_TASK_ID=" + std::to_string(i) + " bash " + (work / "shard_array.sbatch").string();
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  }
  const std::string cmd = "cd / && bash " + (work / "merge.sbatch").string() + " > /dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  expect_same_folders(path("single"), out);
}

TEST(ShardFile, NonFiniteStatisticsReadBackAsTheyWereWritten) {
  // A diverged method's RMSE can be infinite or NaN, which JSON cannot hold as numbers; every double, finite or
  // not, must come back with the same bits, or the merged files would differ from the single run's.
  RunPlan plan;
  plan.config_hash = "0123456789abcdef";
  plan.seed = 42;
  plan.methods.resize(2);
  plan.methods[0].name = "a";
  plan.methods[1].name = "b";
  MonteCarloResult mc;
  const double values[] = {0.1 + 0.2, 1e-300, std::numeric_limits<double>::infinity(),
                           -std::numeric_limits<double>::infinity(), std::numeric_limits<double>::quiet_NaN(),
                           std::nextafter(1.0, 2.0), -0.0, 123456789.123456789};
  int v = 0;
  for (int k = 0; k < 2; ++k) {
    mc.run_numbers.push_back(k);
    mc.seeds.push_back(static_cast<std::uint64_t>(1000 + k));
    mc.runs.emplace_back();
    mc.accepted.push_back({3, 4});
    mc.formed.push_back({5, 6});
    for (int m = 0; m < 2; ++m) {
      Evaluation ev;
      for (auto& c : ev.stats) {
        c.rmse = values[v++ % 8];
        c.mean = values[v++ % 8];
        c.max_abs = values[v++ % 8];
      }
      ev.mean_nees_att = m == 0 ? -1.0 : values[v++ % 8];
      ev.mean_nees_pos = values[v++ % 8];
      mc.runs.back().push_back(ev);
    }
  }
  const fs::path dir = fs::temp_directory_path() / fs::unique_path("slvnav-shardfile-%%%%%%%%");
  fs::create_directories(dir);
  write(dir / kShardFileName, shard_file(plan, "x.yaml", {}, 2, ShardSpec{0, 1}, mc));
  const MergedShards back = read_shards({dir.string()});
  fs::remove_all(dir);
  const auto same_bits = [](double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; };
  ASSERT_EQ(back.mc.runs.size(), 2u);
  EXPECT_EQ(back.methods, (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(back.mc.seeds, mc.seeds);
  for (int k = 0; k < 2; ++k)
    for (int m = 0; m < 2; ++m) {
      const Evaluation &a = mc.runs[k][m], &b = back.mc.runs[k][m];
      for (std::size_t c = 0; c < a.stats.size(); ++c) {
        EXPECT_TRUE(same_bits(a.stats[c].rmse, b.stats[c].rmse) || (std::isnan(a.stats[c].rmse) && std::isnan(b.stats[c].rmse)));
        EXPECT_TRUE(same_bits(a.stats[c].mean, b.stats[c].mean) || (std::isnan(a.stats[c].mean) && std::isnan(b.stats[c].mean)));
        EXPECT_TRUE(same_bits(a.stats[c].max_abs, b.stats[c].max_abs) ||
                    (std::isnan(a.stats[c].max_abs) && std::isnan(b.stats[c].max_abs)));
      }
      EXPECT_TRUE(same_bits(a.mean_nees_att, b.mean_nees_att) || (std::isnan(a.mean_nees_att) && std::isnan(b.mean_nees_att)));
      EXPECT_EQ(back.mc.accepted[k][m], mc.accepted[k][m]);
      EXPECT_EQ(back.mc.formed[k][m], mc.formed[k][m]);
    }
}

}  // namespace
}  // namespace slvnav::engine
