// `slvnav evaluate ESTIMATE REFERENCE` through the built program with the real csv_io reader: the formats it reads
// (tum, slvnav_csv, vicon2gt with a body rotation), the outputs it writes (summary.json, table.txt, evaluate.yaml,
// which `slvnav compare` re-runs to the same numbers), and its refusals with their exit codes. The numbers
// themselves are cross-checked by metrics_numpy_crosscheck (check_trajectory_metrics.py).
#include "cli_support.hpp"

#include <boost/filesystem.hpp>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

namespace slvnav::engine {
namespace {

namespace fs = boost::filesystem;
using testing::run_slvnav;

const std::string kData = SLVNAV_TEST_DATA_DIR;
const std::string kTum = kData + "/v1_01_mocap_aided_2hz.tum";
const std::string kCsv = kData + "/v1_01_mocap_aided_2hz.csv";
const std::string kGroundTruth = std::string(SLVNAV_SOURCE_DIR) + "/config/euroc/V1_01_easy/groundtruth_vicon2gt.csv";
// v1_01_mocap_aided.yaml's imu_to_body: the ground truth's sensor frame to the estimate's body frame.
const std::string kGroundTruthFlags =
    " --reference-format vicon2gt --reference-sensor-to-body 0,0,1,0,-1,0,1,0,0";

struct TempDir {
  fs::path path = fs::temp_directory_path() / fs::unique_path("slvnav-evaluate-%%%%-%%%%");
  ~TempDir() {
    boost::system::error_code ec;
    fs::remove_all(path, ec);
  }
  std::string operator/(const std::string& name) const { return (path / name).string(); }
};

nlohmann::json metrics_of(const std::string& dir) {
  std::ifstream in(dir + "/summary.json");
  return nlohmann::json::parse(in)["methods"]["estimate"]["trajectory_metrics"];
}

TEST(EvaluateCli, OneTrajectoryInBothFormatsHasNoError) {
  TempDir tmp;
  // trajectory.csv and trajectory.tum of the same rows: both formats guessed, the same poses read.
  const auto o = run_slvnav("", "evaluate " + kCsv + " " + kTum + " --out " + (tmp / "out"));
  ASSERT_EQ(o.code, 0) << o.output;
  EXPECT_NE(o.output.find("ATE RMSE"), std::string::npos) << o.output;
  const nlohmann::json m = metrics_of(tmp / "out");
  EXPECT_GT(m["pairs"].get<int>(), 200);
  EXPECT_EQ(m["ate"]["none"]["translation_m"]["max"].get<double>(), 0.0);
  EXPECT_LT(m["ate"]["none"]["rotation_deg"]["max"].get<double>(), 1e-9);
  for (const auto& l : m["rpe"]["lengths"]) EXPECT_LT(l["translation_m"]["max"].get<double>(), 1e-9) << l;
  for (const char* f : {"summary.json", "table.txt", "evaluate.yaml", "estimate/errors.csv"})
    EXPECT_TRUE(fs::exists(tmp / ("out/" + std::string(f)))) << f;
}

TEST(EvaluateCli, TimesBeforeTheEpochAreWrittenWithTheirSign) {
  // A TUM file from -1.5 s to 1.5 s (a clock offset can put a log before its epoch): the TUM outputs give each time
  // as printf's "%.9f" does, "-0.300000000", never "0.-300000000".
  TempDir tmp;
  fs::create_directories(tmp.path);
  const std::string in = tmp / "negative.tum";
  {
    std::ofstream f(in);
    for (int i = -15; i <= 15; ++i)
      f << i / 10.0 << " " << 0.1 * i << " " << 0.05 * i << " 1 0 0 " << 0.01 * i << " 1\n";
  }
  const auto o = run_slvnav("", "evaluate " + in + " " + in + " --alignment none --out " + (tmp / "out"));
  ASSERT_EQ(o.code, 0) << o.output;
  for (const char* file : {"out/reference.tum", "out/estimate/trajectory.tum"}) {
    std::ifstream f(tmp / file);
    std::vector<std::string> times;
    for (std::string line; std::getline(f, line);)
      if (!line.empty() && line[0] != '#') times.push_back(line.substr(0, line.find(' ')));
    ASSERT_EQ(times.size(), 31u) << file;
    for (int i = -15; i <= 15; ++i) {
      char expected[32];
      std::snprintf(expected, sizeof expected, "%.9f", i / 10.0);
      EXPECT_EQ(times[static_cast<std::size_t>(i + 15)], expected) << file;
    }
  }
}

TEST(EvaluateCli, AgainstGroundTruthEachWiderAlignmentLeavesLessError) {
  TempDir tmp;
  const auto o = run_slvnav("", "evaluate " + kTum + " " + kGroundTruth + kGroundTruthFlags +
                                    " --alignment none,posyaw,se3,sim3 --quiet --out " + (tmp / "out"));
  ASSERT_EQ(o.code, 0) << o.output;
  EXPECT_EQ(o.output, "");  // --quiet
  const nlohmann::json m = metrics_of(tmp / "out");
  // Over the same pairs each alignment minimises the squared position error over a larger family containing the
  // previous one (identity within posyaw within se3 within sim3).
  double previous = 1e300;
  for (const char* a : {"none", "posyaw", "se3", "sim3"}) {
    const double rmse = m["ate"][a]["translation_m"]["rmse"].get<double>();
    EXPECT_LE(rmse, previous * (1.0 + 1e-12)) << a;
    previous = rmse;
  }
  // The filter fuses the motion capture: its error is millimetres, not the metres of a wrong body frame.
  EXPECT_LT(m["ate"]["none"]["translation_m"]["rmse"].get<double>(), 0.05);
  EXPECT_LT(m["ate"]["none"]["rotation_deg"]["rmse"].get<double>(), 1.0);
  // Re-run from the evaluate.yaml it wrote: the same numbers.
  const auto again = run_slvnav("", "compare " + (tmp / "out/evaluate.yaml") + " --quiet --out " + (tmp / "again"));
  ASSERT_EQ(again.code, 0) << again.output;
  EXPECT_EQ(metrics_of(tmp / "again"), m);
}

TEST(EvaluateCli, BadFlagsAndFilesAreRefusedNamingThem) {
  TempDir tmp;
  const std::string out = " --out " + (tmp / "out");
  auto o = run_slvnav("", "evaluate " + kTum + " " + kGroundTruth + kGroundTruthFlags + " --alignment none,se4" + out);
  EXPECT_EQ(o.code, 2) << o.output;
  EXPECT_NE(o.output.find("metrics.alignment: unknown alignment 'se4'; did you mean 'se3'?"), std::string::npos)
      << o.output;
  o = run_slvnav("", "evaluate " + kTum + " " + kGroundTruth + kGroundTruthFlags + " --rpe-lengths-m '1;2'" + out);
  EXPECT_EQ(o.code, 2) << o.output;
  EXPECT_NE(o.output.find("--rpe-lengths-m '1;2': expected words or numbers separated by commas"), std::string::npos)
      << o.output;
  o = run_slvnav("", "evaluate " + kTum + " " + kGroundTruth + " --reference-format vicon3" + out);
  EXPECT_EQ(o.code, 2) << o.output;
  EXPECT_NE(o.output.find("--reference-format 'vicon3': expected one of tum|slvnav_csv|euroc_gt|vicon0|vicon2gt"),
            std::string::npos) << o.output;
  // A CSV that is not slvnav's trajectory.csv does not say its layout.
  o = run_slvnav("", "evaluate " + kTum + " " + kGroundTruth + out);
  EXPECT_EQ(o.code, 2) << o.output;
  EXPECT_NE(o.output.find("give it with --estimate-format / --reference-format"), std::string::npos) << o.output;
  // A missing file is the reader's path parameter: a configuration error at the generated file's line.
  o = run_slvnav("", "evaluate " + kTum + " " + (tmp / "missing.tum") + out);
  EXPECT_EQ(o.code, 2) << o.output;
  EXPECT_NE(o.output.find("slvnav evaluate (generated evaluate.yaml):7:"), std::string::npos) << o.output;
  EXPECT_NE(o.output.find("missing.tum' does not exist"), std::string::npos) << o.output;
  EXPECT_NE(o.output.find("slvnav: evaluate: 1 problem(s); nothing was run"), std::string::npos) << o.output;
  o = run_slvnav("", "evaluate " + kTum + out);
  EXPECT_EQ(o.code, 2) << o.output;
  EXPECT_NE(o.output.find("evaluate needs an ESTIMATE file and a REFERENCE file"), std::string::npos) << o.output;
  o = run_slvnav("", "compare x.yaml --alignment se3");
  EXPECT_EQ(o.code, 2) << o.output;
  EXPECT_NE(o.output.find("--alignment goes with evaluate"), std::string::npos) << o.output;
  EXPECT_FALSE(fs::exists(tmp / "out"));
}

}  // namespace
}  // namespace slvnav::engine
